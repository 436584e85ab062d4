#include "reports/frame_views.h"

#include <gtest/gtest.h>

#include "reports/svg_plot.h"

namespace dnd {
namespace {

TEST(FrameViews, ShrinkDepthAveragesValidValuesAndKeepsSparsePoints) {
  DepthMap depth(40, 20, 1, 0.0f);
  depth.at(3, 4) = 2.0f;  // one sparse point in the first 10x10 block
  for (int y = 0; y < 10; ++y) {
    for (int x = 10; x < 20; ++x) depth.at(x, y) = (x < 15) ? 1.0f : 3.0f;
  }
  const DepthMap small = ShrinkDepth(depth, 4, 2);
  EXPECT_FLOAT_EQ(small.at(0, 0), 2.0f);
  EXPECT_FLOAT_EQ(small.at(1, 0), 2.0f);
  EXPECT_FLOAT_EQ(small.at(2, 0), 0.0f);
  EXPECT_FLOAT_EQ(small.at(0, 1), 0.0f);
  // Growing repeats pixels instead of leaving holes.
  const DepthMap big = ShrinkDepth(small, 8, 4);
  EXPECT_FLOAT_EQ(big.at(1, 1), 2.0f);
  EXPECT_FLOAT_EQ(big.at(3, 0), 2.0f);
}

TEST(FrameViews, FitSizeAndSafeNames) {
  EXPECT_EQ(FitSize(1024, 768, 128, 96), (std::array<int, 2>{128, 96}));
  EXPECT_EQ(FitSize(640, 480, 128, 128), (std::array<int, 2>{128, 96}));
  EXPECT_EQ(FitSize(100, 400, 128, 96), (std::array<int, 2>{24, 96}));
  const auto names = SafeFileNames({"a/b", "a_b", "..", "x y<z>", "ok-1.2"});
  EXPECT_EQ(names[0], "a_b");
  EXPECT_EQ(names[1], "a_b_1");
  EXPECT_EQ(names[2], "_..");
  EXPECT_EQ(names[3], "x_y_z_");
  EXPECT_EQ(names[4], "ok-1.2");
}

TEST(FrameViews, ColorBarsTickTheirRange) {
  const std::string depth = DepthColorBarSvg(1.5, 7.5);
  EXPECT_NE(depth.find(">2</text>"), std::string::npos);
  EXPECT_NE(depth.find(">6</text>"), std::string::npos);
  EXPECT_EQ(depth.find(">8</text>"), std::string::npos);               // outside the range
  EXPECT_NE(depth.find("stop-color=\"#800000\""), std::string::npos);  // near end: dark red
  EXPECT_NE(depth.find("no value"), std::string::npos);
  const std::string error = ErrorColorBarSvg(0.3);
  EXPECT_NE(error.find("stop-color=\"#000000\""), std::string::npos);
  EXPECT_NE(error.find(">0.3</text>"), std::string::npos);
}

}  // namespace
}  // namespace dnd
