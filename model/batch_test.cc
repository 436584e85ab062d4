#include "model/batch.h"

#include <gtest/gtest.h>

#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

// A batch with only what FlowShapePairs reads: the centres' frames and neighbour flags.
Batch PairsBatch(const std::vector<int64_t>& frames, const std::vector<bool>& before,
                 const std::vector<bool>& after) {
  Batch b;
  b.frames = frames;
  auto flags = [](const std::vector<bool>& v) {
    torch::Tensor t = torch::zeros({static_cast<int64_t>(v.size())}, torch::kBool);
    for (size_t i = 0; i < v.size(); ++i) t[static_cast<int64_t>(i)] = static_cast<bool>(v[i]);
    return t;
  };
  b.nb_valid = {flags(before), flags(after)};
  return b;
}

// Row i of the batch sits on neighbour 0, 1 or none (-1).
std::vector<int> Sides(const std::array<std::vector<int64_t>, 2>& pairs, size_t n) {
  std::vector<int> side(n, -1);
  for (int k = 0; k < 2; ++k) {
    for (int64_t row : pairs[k]) {
      EXPECT_EQ(side[row], -1) << "row " << row << " has both neighbours in 'one'";
      side[row] = k;
    }
  }
  return side;
}

TEST(BatchTest, FlowShapePairsTakesBothNeighboursOrOneSeededPerSample) {
  // Frames 0 (no t-1), 1..38 (both), 39 (no t+1), 40 (none).
  std::vector<int64_t> frames;
  std::vector<bool> before, after;
  for (int64_t f = 0; f <= 40; ++f) {
    frames.push_back(f);
    before.push_back(f > 0 && f < 40);
    after.push_back(f < 39);
  }
  const Batch all = PairsBatch(frames, before, after);
  const std::array<std::vector<int64_t>, 2> both = FlowShapePairs(all, true, 0, 0);
  EXPECT_EQ(both[0].size(), 39u);  // frames 1..39
  EXPECT_EQ(both[1].size(), 39u);  // frames 0..38
  EXPECT_EQ(both[0].front(), 1);
  EXPECT_EQ(both[1].back(), 38);

  const std::vector<int> side = Sides(FlowShapePairs(all, false, 0, 5), frames.size());
  EXPECT_EQ(side[0], 1);
  EXPECT_EQ(side[39], 0);
  EXPECT_EQ(side[40], -1);
  int after_count = 0;
  for (int64_t f = 1; f <= 38; ++f) after_count += side[f] == 1 ? 1 : 0;
  // A fair coin over 38 samples (both sides drawn; P(all one side) = 2^-37).
  EXPECT_GT(after_count, 0);
  EXPECT_LT(after_count, 38);

  // The same sample in another batch, order or process draws the same side at the same step.
  const Batch part = PairsBatch({30, 7, 12}, {true, true, true}, {true, true, true});
  const std::vector<int> part_side = Sides(FlowShapePairs(part, false, 0, 5), 3);
  EXPECT_EQ(part_side[0], side[30]);
  EXPECT_EQ(part_side[1], side[7]);
  EXPECT_EQ(part_side[2], side[12]);
  // Other steps or run seeds draw again: some sample changes side.
  const std::vector<int> later = Sides(FlowShapePairs(all, false, 0, 6), frames.size());
  const std::vector<int> reseeded = Sides(FlowShapePairs(all, false, 1, 5), frames.size());
  EXPECT_NE(later, side);
  EXPECT_NE(reseeded, side);

  Batch bad = all;
  bad.frames.pop_back();
  EXPECT_THROW(FlowShapePairs(bad, true, 0, 0), Error);
}

}  // namespace
}  // namespace dnd
