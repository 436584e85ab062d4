#include "benchmark/baselines/joint_bilateral_upsample.h"

#include <gtest/gtest.h>

#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

// An 8x6 inverse-depth map with a step between columns 3 and 4 (1/2 m left, 1/8 m right) and an
// RGB image 5 times larger whose edge sits at the same place (x = 20: black left, white right).
struct StepScene {
  std::vector<float> low = std::vector<float>(8 * 6);
  RgbImage rgb = RgbImage(40, 30, 3, 0);
  StepScene() {
    for (int y = 0; y < 6; ++y) {
      for (int x = 0; x < 8; ++x) low[y * 8 + x] = x < 4 ? 0.5f : 0.125f;
    }
    for (int y = 0; y < 30; ++y) {
      for (int x = 20; x < 40; ++x) {
        for (int c = 0; c < 3; ++c) rgb.at(x, y, c) = 255;
      }
    }
  }
};

TEST(JointBilateralUpsample, KeepsAConstantMapAndTheEdgeTheImageShows) {
  StepScene scene;
  std::vector<float> flat(8 * 6, 0.25f), out(40 * 30);
  JointBilateralUpsampleDepth(flat.data(), 8, 6, scene.rgb, {}, out.data());
  for (float d : out) ASSERT_NEAR(d, 4.0f, 1e-4f);
  JointBilateralUpsampleDepth(scene.low.data(), 8, 6, scene.rgb, {}, out.data());
  // Bilinear upsampling would blend the two depths next to the edge (column 19:
  // 1/(0.5 - 0.375 * 0.4) = 2.86 m, column 20: 3.64 m); samples of the other colour get a
  // weight of exp(-3 * 255^2 / (2 * 12^2)), so both sides keep their own depth exactly.
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 40; ++x) ASSERT_NEAR(out[y * 40 + x], x < 20 ? 2.0f : 8.0f, 1e-4f);
  }
  // A uniform image gives no edge to follow: the step is blended by the spatial weights alone,
  // symmetrically about the step.
  const RgbImage grey(40, 30, 3, 128);
  JointBilateralUpsampleDepth(scene.low.data(), 8, 6, grey, {}, out.data());
  EXPECT_GT(out[15 * 40 + 19], 2.1f);
  EXPECT_LT(out[15 * 40 + 20], 7.5f);
  EXPECT_NEAR(1.0f / out[15 * 40 + 19] + 1.0f / out[15 * 40 + 20], 0.625f, 1e-4f);
  EXPECT_EQ(JointBilateralUpsampleName({}), "joint_bilateral(sigma_spatial=1 px low-res, "
                                            "sigma_colour=12)");
}

TEST(JointBilateralUpsample, RejectsBadInput) {
  StepScene scene;
  std::vector<float> out(40 * 30);
  EXPECT_THROW(JointBilateralUpsampleDepth(scene.low.data(), 0, 6, scene.rgb, {}, out.data()),
               Error);
  JointBilateralUpsampleOptions bad;
  bad.sigma_colour = 0;
  EXPECT_THROW(JointBilateralUpsampleDepth(scene.low.data(), 8, 6, scene.rgb, bad, out.data()),
               Error);
  scene.low[3] = 0;  // inverse depth must be > 0
  EXPECT_THROW(JointBilateralUpsampleDepth(scene.low.data(), 8, 6, scene.rgb, {}, out.data()),
               Error);
}

}  // namespace
}  // namespace dnd
