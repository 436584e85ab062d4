#include "ingest/subset/crowd_subset.h"

#include <gtest/gtest.h>

#include <filesystem>

#include "core/split.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "util/error.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// A parent split of one sequence of 10 frames at 10 Hz with crowd densities 0.00, 0.02, ... 0.18
// and i / 3 people; frame 0 has no crowd stat.
fs::path WriteParent(const fs::path& root) {
  fs::remove_all(root);
  const fs::path dir = root / "parent";
  fs::create_directories(dir / "rgb");
  SplitInfo info;
  info.dataset = "toy";
  info.max_neighbor_dt_ns = 150'000'000;
  std::vector<FrameRecord> frames;
  for (int i = 0; i < 10; ++i) {
    FrameRecord frame;
    frame.id = "cam0_" + std::to_string(i);
    frame.sensor_id = "cam0";
    frame.sequence = "cam0";
    frame.index = i;
    frame.timestamp_ns = 1'000'000'000LL + i * 100'000'000LL;
    frame.partition = i >= 7 ? Partition::kTest : Partition::kTrain;
    frame.camera = Camera::Pinhole(8, 6, 5, 5, 4, 3);
    frame.rgb = "rgb/" + frame.id + ".png";
    WriteRgb(dir / frame.rgb, RgbImage(8, 6, 3, 100));
    if (i > 0) frame.stats.crowd_density = 0.02 * i;
    frame.stats.num_people = i / 3;
    frames.push_back(frame);
  }
  WriteSplit(dir, info, frames);
  return dir;
}

TEST(CrowdSubset, KeepsCrowdedFramesWithContextAndPointsIntoParent) {
  Progress::SetQuiet(true);
  const fs::path root = fs::path(DND_BINARY_DIR) / "test_tmp" / "crowd_subset";
  const fs::path parent = WriteParent(root);
  CrowdSubsetOptions options;
  options.min_crowd = 0.12;
  const fs::path out = root / "crowded";
  const CrowdSubsetSummary summary = MakeCrowdSubset(parent, out, options, Provenance());
  // Densities >= 0.12: frames 6 (0.12), 7, 8, 9; frame 5 is their context.
  EXPECT_EQ(summary.centre_frames, 4);
  EXPECT_EQ(summary.context_frames, 1);
  EXPECT_EQ(summary.missing_stats, 1);
  const Split subset = ReadSplit(out);
  ASSERT_EQ(subset.frames.size(), 5u);
  EXPECT_EQ(subset.frames[0].id, "cam0_5");
  EXPECT_EQ(subset.frames[0].partition, Partition::kContext);
  ASSERT_TRUE(subset.frames[0].context_of.has_value());
  EXPECT_EQ(*subset.frames[0].context_of, Partition::kTrain);
  EXPECT_EQ(subset.frames[1].partition, Partition::kTrain);
  EXPECT_EQ(subset.frames[2].partition, Partition::kTest);
  EXPECT_EQ(subset.frames[1].rgb, "../parent/rgb/cam0_6.png");
  EXPECT_TRUE(fs::exists(subset.Resolve(subset.frames[1].rgb)));
  EXPECT_FALSE(fs::exists(out / "rgb"));
  EXPECT_EQ(subset.info.extra.at("parent_split").at("path").get<std::string>(), "../parent");
  EXPECT_EQ(subset.info.extra.at("subset").at("min_crowd").get<double>(), 0.12);
  const std::vector<ValidationProblem> problems = ValidateSplit(out, ValidationOptions());
  for (const ValidationProblem& p : problems) ADD_FAILURE() << p.where << ": " << p.message;

  // By number of people, two context steps.
  CrowdSubsetOptions people;
  people.min_people = 3;
  people.context = 2;
  const CrowdSubsetSummary by_people =
      MakeCrowdSubset(parent, root / "people", people, Provenance());
  EXPECT_EQ(by_people.centre_frames, 1);   // frame 9
  EXPECT_EQ(by_people.context_frames, 2);  // frames 7 and 8
  const Split people_split = ReadSplit(root / "people");
  ASSERT_EQ(people_split.frames.size(), 3u);
  EXPECT_EQ(*people_split.frames[0].context_of, Partition::kTest);

  EXPECT_THROW(MakeCrowdSubset(parent, parent, options, Provenance()), Error);
  EXPECT_THROW(MakeCrowdSubset(parent, root / "x", CrowdSubsetOptions(), Provenance()), Error);
}

}  // namespace
}  // namespace dnd
