#include "benchmark/baselines/sparse_anchor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "util/error.h"

namespace dnd {
namespace {

constexpr int kW = 40, kH = 30;

std::vector<float> Constant(float value) { return std::vector<float>(kW * kH, value); }

TEST(SparseAnchor, NoneAndNoPointsLeaveThePredictionAlone) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  std::vector<float> depth = Constant(2.0f);
  SparseAnchorOptions options;
  SparseAnchorStats stats = AnchorDepthToSparse(sparse, options, depth.data());
  EXPECT_EQ(stats.points, 0);
  EXPECT_EQ(depth, Constant(2.0f));
  sparse.at(5, 5) = 3.0f;
  options.mode = "none";
  stats = AnchorDepthToSparse(sparse, options, depth.data());
  EXPECT_EQ(depth, Constant(2.0f));
}

TEST(SparseAnchor, GlobalIsTheMedianRatio) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  sparse.at(1, 1) = 3.0f;    // ratio 1.5
  sparse.at(20, 10) = 2.0f;  // ratio 1
  sparse.at(30, 20) = 8.0f;  // ratio 4: the median of {1, 1.5, 4} is 1.5
  std::vector<float> depth = Constant(2.0f);
  depth[0] = 0.0f;  // invalid: stays 0
  SparseAnchorOptions options;
  options.mode = "global";
  const SparseAnchorStats stats = AnchorDepthToSparse(sparse, options, depth.data());
  EXPECT_EQ(stats.points, 3);
  EXPECT_NEAR(stats.global_factor, 1.5, 1e-12);
  EXPECT_EQ(depth[0], 0.0f);
  EXPECT_FLOAT_EQ(depth[kW * 15 + 7], 3.0f);
}

TEST(SparseAnchor, LocalWithOnePointScalesEveryPixelByItsRatio) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  sparse.at(10, 10) = 5.0f;
  std::vector<float> depth = Constant(4.0f);
  SparseAnchorOptions options;  // local, sigma width / 32
  AnchorDepthToSparse(sparse, options, depth.data());
  for (float d : depth) ASSERT_NEAR(d, 5.0f, 1e-5f);
}

// Two points 30 px apart with sigma 1 px: ratios 2 and 1/2, so the global median log ratio is
// 0. At a point, the normalised convolution weighs the point by the kernel's centre value
// G(0) = 1 / (2 pi) and the prior by 0.5 / (2 pi): log factor (2/3) ln 2 and -(2/3) ln 2. More
// than 4 sigma from both points the kernel is 0 and the factor is the global one, 1.
TEST(SparseAnchor, LocalFollowsEachPointNearItAndTheGlobalFactorFarAway) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  sparse.at(5, 15) = 4.0f;
  sparse.at(35, 15) = 1.0f;
  std::vector<float> depth = Constant(2.0f);
  SparseAnchorOptions options;
  options.sigma_px = 1.0;
  AnchorDepthToSparse(sparse, options, depth.data());
  EXPECT_NEAR(depth[15 * kW + 5], 2.0 * std::pow(2.0, 2.0 / 3.0), 1e-4);
  EXPECT_NEAR(depth[15 * kW + 35], 2.0 * std::pow(2.0, -2.0 / 3.0), 1e-4);
  EXPECT_NEAR(depth[15 * kW + 20], 2.0, 1e-6);
  EXPECT_NEAR(depth[2 * kW + 5], 2.0, 1e-6);
  // One pixel from the first point, its weight is G(0) exp(-1/2).
  const double w = std::exp(-0.5), prior = 0.5;
  EXPECT_NEAR(depth[15 * kW + 6], 2.0 * std::exp(w * std::log(2.0) / (w + prior)), 1e-4);
}

// The same two points, multiscale from sigma 2 px to 1 px with both priors 0.5 points. At a
// point, the first pass takes (2/3) ln 2 of its log ratio ln 2 (as above); the 1 px pass then
// takes 2/3 of the (1/3) ln 2 left: (2/3 + 2/9) ln 2 = (8/9) ln 2 in all, closer to the point
// than one pass. Far from both points nothing changes (global median log ratio 0, then 0).
TEST(SparseAnchor, MultiscaleAnchorsWhatTheCoarserPassLeft) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  sparse.at(5, 15) = 4.0f;
  sparse.at(35, 15) = 1.0f;
  std::vector<float> depth = Constant(2.0f);
  SparseAnchorOptions options;
  options.mode = "multiscale";
  options.sigma_px = 2.0;
  options.finest_sigma_px = 1.0;
  options.fine_prior_points = 0.5;
  AnchorDepthToSparse(sparse, options, depth.data());
  EXPECT_NEAR(depth[15 * kW + 5], 2.0 * std::pow(2.0, 8.0 / 9.0), 1e-4);
  EXPECT_NEAR(depth[15 * kW + 35], 2.0 * std::pow(2.0, -8.0 / 9.0), 1e-4);
  EXPECT_NEAR(depth[15 * kW + 20], 2.0, 1e-6);
  EXPECT_NEAR(depth[2 * kW + 5], 2.0, 1e-6);
  // A finest sigma above the first leaves one pass: local's answer.
  depth = Constant(2.0f);
  options.finest_sigma_px = 3.0;
  AnchorDepthToSparse(sparse, options, depth.data());
  EXPECT_NEAR(depth[15 * kW + 5], 2.0 * std::pow(2.0, 2.0 / 3.0), 1e-4);
  options.sigma_px = 0;
  options.finest_sigma_px = 0;
  options.fine_prior_points = 0.1;
  EXPECT_EQ(SparseAnchorName(options, 256),
            "multiscale(sigma=64 px halving to 2 px, prior=0.5 points, then 0.1 points)");
  options.fine_prior_points = 0;
  EXPECT_THROW(options.Check(), Error);
}

TEST(SparseAnchor, BadOptionsAndNamesAreExplicit) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  std::vector<float> depth = Constant(1.0f);
  SparseAnchorOptions options;
  options.mode = "median";
  EXPECT_THROW(AnchorDepthToSparse(sparse, options, depth.data()), Error);
  options.mode = "local";
  options.prior_points = 0;
  EXPECT_THROW(options.Check(), Error);
  options.prior_points = 0.5;
  EXPECT_EQ(SparseAnchorName(options, 640), "local(sigma=20 px, prior=0.5 points)");
  options.sigma_px = 8;
  EXPECT_EQ(SparseAnchorName(options, 640), "local(sigma=8 px, prior=0.5 points)");
  options.mode = "global";
  EXPECT_EQ(SparseAnchorName(options, 640), "global(median)");
}

// Person 1 (columns 0-9) has points with ratios 2 and 8 (log ratios ln 2 and 3 ln 2, sum 4 ln 2),
// prior 0.25: its pixels are scaled by exp(4 ln 2 / 2.25) = 2^(16/9). Person 2 (columns 10-19)
// has no point and the background none either: both stay. With mode global after it, the
// median over the (rescaled) points multiplies everything.
TEST(SparseAnchor, PeoplePassScalesEachInstanceByItsOwnPoints) {
  DepthMap sparse(kW, kH, 1, 0.0f);
  InstanceMask mask(kW, kH, 1, 0);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < 20; ++x) mask.at(x, y) = x < 10 ? 1 : 2;
  }
  sparse.at(2, 3) = 2.0f;   // person 1, ratio 2
  sparse.at(5, 20) = 8.0f;  // person 1, ratio 8
  std::vector<float> depth = Constant(1.0f);
  SparseAnchorOptions options;
  options.mode = "none";
  options.people = true;
  const SparseAnchorStats stats = AnchorDepthToSparse(sparse, options, depth.data(), &mask);
  EXPECT_EQ(stats.people, 2);
  EXPECT_EQ(stats.people_anchored, 1);
  const float person1 = static_cast<float>(std::pow(2.0, 16.0 / 9.0));
  EXPECT_FLOAT_EQ(depth[kW * 7 + 4], person1);
  EXPECT_FLOAT_EQ(depth[kW * 7 + 14], 1.0f);
  EXPECT_FLOAT_EQ(depth[kW * 7 + 30], 1.0f);
  // Then global: the points' ratios are now 2 / person1 and 8 / person1; their median (of two:
  // the mean of the logs) is (4 ln 2 - 2 ln person1) / 2.
  depth = Constant(1.0f);
  options.mode = "global";
  AnchorDepthToSparse(sparse, options, depth.data(), &mask);
  const double global = std::exp((4 * std::log(2.0) - 2 * std::log(person1)) / 2);
  EXPECT_NEAR(depth[kW * 7 + 30], global, 1e-5);
  EXPECT_NEAR(depth[kW * 7 + 4], person1 * global, 1e-4);
  // The pass needs a mask of the sparse map's size.
  EXPECT_THROW(AnchorDepthToSparse(sparse, options, depth.data()), Error);
  const InstanceMask small(kW - 1, kH, 1, 0);
  EXPECT_THROW(AnchorDepthToSparse(sparse, options, depth.data(), &small), Error);
  options.people_prior_points = -1;
  EXPECT_THROW(options.Check(), Error);
  options.people_prior_points = 0.25;
  options.mode = "local";
  EXPECT_EQ(SparseAnchorName(options, 640),
            "people(prior=0.25 points) + local(sigma=20 px, prior=0.5 points)");
}

}  // namespace
}  // namespace dnd
