#include "model/losses.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "util/error.h"

namespace dnd {
namespace {

using torch::indexing::Slice;

torch::Tensor Intrinsics(double fx, double fy, double cx, double cy, int64_t batch = 1) {
  return torch::tensor({fx, fy, cx, cy}, torch::kFloat).view({1, 4}).repeat({batch, 1});
}

// Pixel-centre ray directions (x/z, y/z) of an H x W image.
std::pair<torch::Tensor, torch::Tensor> Rays(int64_t h, int64_t w, double f, double cx, double cy) {
  const torch::Tensor ys = (torch::arange(h, torch::kDouble) + 0.5 - cy) / f;
  const torch::Tensor xs = (torch::arange(w, torch::kDouble) + 0.5 - cx) / f;
  auto grids = torch::meshgrid({ys, xs}, "ij");
  return {grids[1], grids[0]};
}

// Analytic texture of the slanted plane Z = 4 + 0.3 X at world point (X, Y), 3 channels.
torch::Tensor Texture(const torch::Tensor& x, const torch::Tensor& y) {
  return torch::stack({0.5 + 0.25 * torch::sin(5.0 * x) * torch::cos(4.0 * y),
                       0.5 + 0.2 * torch::sin(3.0 * x + 4.5 * y),
                       0.5 + 0.2 * torch::cos(6.0 * y - 2.0 * x)})
      .unsqueeze(0)
      .to(torch::kFloat);
}

// Renders the plane from a camera centred at (cx_m, 0, 0) looking along +Z; returns the image
// and the z-depth (B = 1).
std::pair<torch::Tensor, torch::Tensor> RenderPlane(double centre_x_m, int64_t h, int64_t w,
                                                    double f) {
  auto [xn, yn] = Rays(h, w, f, w / 2.0, h / 2.0);
  // Point = c + s (xn, yn, 1) with s (1 - 0.3 xn) = 4 + 0.3 c.
  const torch::Tensor s = (4.0 + 0.3 * centre_x_m) / (1.0 - 0.3 * xn);
  const torch::Tensor x = centre_x_m + xn * s;
  const torch::Tensor y = yn * s;
  return {Texture(x, y), s.view({1, 1, h, w}).to(torch::kFloat)};
}

torch::Tensor Translation(double tx) {
  torch::Tensor pose = torch::eye(4).unsqueeze(0);
  pose[0][0][3] = tx;
  return pose;
}

TEST(LossesTest, IdentityPoseReproducesTheImage) {
  torch::manual_seed(1);
  const torch::Tensor identity = torch::eye(4, torch::kDouble).unsqueeze(0).repeat({2, 1, 1});
  const torch::Tensor k = Intrinsics(50, 52, 31.0, 25.0, 2).to(torch::kDouble);
  // In double precision the warp is exact to 1e-6 (the bound) ...
  const torch::Tensor image = torch::rand({2, 3, 48, 64}, torch::kDouble);
  const torch::Tensor depth = 1.0 + 4.0 * torch::rand({2, 1, 48, 64}, torch::kDouble);
  const Reprojection r = Reproject(depth, k, identity);
  EXPECT_TRUE(r.in_view.all().item<bool>());
  EXPECT_LT((SampleBilinear(image, r.grid) - image).abs().max().item<double>(), 1e-6);
  // ... and in float32 (training) to float rounding of the grid coordinates.
  const Reprojection rf =
      Reproject(depth.to(torch::kFloat), k.to(torch::kFloat), identity.to(torch::kFloat));
  const torch::Tensor image_f = image.to(torch::kFloat);
  EXPECT_LT((SampleBilinear(image_f, rf.grid) - image_f).abs().max().item<double>(), 2e-5);
}

TEST(LossesTest, PhotometricLossIsNearZeroWithTheTrueDepthAndLargerWithAWrongOne) {
  const int64_t h = 96, w = 128;
  const double f = 100;
  const auto [target, depth] = RenderPlane(0.0, h, w, f);
  const auto [prev, unused_prev] = RenderPlane(-0.15, h, w, f);
  const auto [next, unused_next] = RenderPlane(0.15, h, w, f);
  // tp_from_t: a point X of t is X - c' in the camera centred at c'.
  const std::vector<torch::Tensor> poses = {Translation(0.15), Translation(-0.15)};
  const std::vector<torch::Tensor> valid = {torch::ones({1}, torch::kBool),
                                            torch::ones({1}, torch::kBool)};
  const torch::Tensor k = Intrinsics(f, f, w / 2.0, h / 2.0);
  auto loss = [&](const torch::Tensor& d) {
    return PhotometricLoss({1.0 / d}, target, {prev, next}, poses, valid, k).Mean().item<double>();
  };
  const double true_loss = loss(depth);
  const double wrong_loss = loss(depth * 1.3);
  const double far_wrong_loss = loss(depth * 2.0);
  std::printf("photometric loss: true depth %.6g, depth x1.3 %.6g, depth x2 %.6g\n", true_loss,
              wrong_loss, far_wrong_loss);
  EXPECT_LT(true_loss, 0.005);
  EXPECT_GT(wrong_loss, 4 * true_loss);
  EXPECT_GT(far_wrong_loss, true_loss);
  // The rendering itself moves: the identity reprojection is far worse than the true depth.
  EXPECT_GT(PhotometricError(next, target).mean().item<double>(), 10 * true_loss);
}

TEST(LossesTest, PhotometricLossIgnoresMissingSources) {
  const auto [target, depth] = RenderPlane(0.0, 64, 96, 80);
  const auto [next, unused] = RenderPlane(0.15, 64, 96, 80);
  const torch::Tensor k = Intrinsics(80, 80, 48, 32);
  // Source 0 is garbage but marked missing: the loss equals the one-source loss.
  const LossTerm both =
      PhotometricLoss({1.0 / depth}, target, {torch::rand_like(target), next},
                      {Translation(0.15), Translation(-0.15)},
                      {torch::zeros({1}, torch::kBool), torch::ones({1}, torch::kBool)}, k);
  const LossTerm one = PhotometricLoss({1.0 / depth}, target, {next}, {Translation(-0.15)},
                                       {torch::ones({1}, torch::kBool)}, k);
  EXPECT_NEAR(both.Mean().item<double>(), one.Mean().item<double>(), 1e-7);
  EXPECT_EQ(both.count.item<double>(), one.count.item<double>());
}

TEST(LossesTest, SsimOfIdenticalImagesIsZero) {
  const torch::Tensor x = torch::rand({1, 3, 16, 16});
  EXPECT_LT(SsimDissimilarity(x, x).max().item<double>(), 1e-5);
  EXPECT_GT(SsimDissimilarity(x, torch::rand({1, 3, 16, 16})).mean().item<double>(), 0.1);
}

TEST(LossesTest, SparseDepthLossIsTheMeanOverValidPixels) {
  const torch::Tensor depth = torch::full({1, 1, 4, 4}, 2.0);
  torch::Tensor sparse = torch::zeros({1, 1, 4, 4});
  sparse[0][0][0][0] = 1.0;
  sparse[0][0][1][2] = 2.0;
  sparse[0][0][3][3] = 4.0;
  const LossTerm term = SparseDepthLoss(depth, sparse);
  EXPECT_DOUBLE_EQ(term.count.item<double>(), 3.0);
  EXPECT_NEAR(term.Mean().item<double>(), 1.0, 1e-6);
  EXPECT_NEAR(term.Reduce(LossReduction::kPaper, 4, 4).item<double>(), 3.0 * 1024 * 768 / 16, 1e-2);
  // L_f and L_ph keep the mean under the paper's reduction; the default reduction is the mean.
  EXPECT_NEAR(term.Reduce(LossReduction::kPaper, 4, 4, /*paper_mean=*/true).item<double>(), 1.0,
              1e-6);
  EXPECT_NEAR(term.Reduce(LossReduction::kMean, 4, 4).item<double>(), 1.0, 1e-6);
}

// The log form by hand: |ln 2 - ln 1| = ln 2, |ln 2 - ln 2| = 0, |ln 2 - ln 4| = ln 2.
TEST(LossesTest, LogSparseDepthLossIsTheRelativeError) {
  const torch::Tensor depth = torch::full({1, 1, 4, 4}, 2.0);
  torch::Tensor sparse = torch::zeros({1, 1, 4, 4});
  sparse[0][0][0][0] = 1.0;
  sparse[0][0][1][2] = 2.0;
  sparse[0][0][3][3] = 4.0;
  const LossTerm term = SparseDepthLoss(depth, sparse, DepthLossKind::kLog);
  EXPECT_DOUBLE_EQ(term.count.item<double>(), 3.0);
  EXPECT_NEAR(term.Mean().item<double>(), 2.0 * std::log(2.0) / 3.0, 1e-6);
  EXPECT_EQ(DepthLossKindFromName("log"), DepthLossKind::kLog);
  EXPECT_THROW(DepthLossKindFromName("l2"), Error);
}

TEST(LossesTest, SmoothnessIgnoresPersonPixels) {
  torch::Tensor inv = torch::full({1, 1, 8, 8}, 0.5);
  inv.index_put_({0, 0, Slice(), Slice(4, 8)}, 1.0);  // a step between columns 3 and 4
  const torch::Tensor image = torch::full({1, 3, 8, 8}, 0.5);
  torch::Tensor person = torch::zeros({1, 1, 8, 8}, torch::kBool);
  EXPECT_GT(SmoothnessLoss({inv}, image, person).Mean().item<double>(), 0.01);
  person.index_put_({0, 0, Slice(), Slice(3, 5)}, true);
  EXPECT_LT(SmoothnessLoss({inv}, image, person).Mean().item<double>(), 1e-7);
  EXPECT_LT(
      SmoothnessLoss({torch::full({1, 1, 8, 8}, 0.3)}, image, person * false).Mean().item<double>(),
      1e-7);
}

TEST(LossesTest, FlowShapeLossIsZeroOnIdenticalMapsAndPositiveOtherwise) {
  torch::manual_seed(2);
  const torch::Tensor inv = 0.2 + torch::rand({2, 1, 24, 32});
  const torch::Tensor person = torch::ones({2, 1, 24, 32}, torch::kBool);
  const torch::Tensor valid = torch::ones({2}, torch::kBool);
  const torch::Tensor zero_flow = torch::zeros({2, 2, 24, 32});
  const LossTerm same = FlowShapeLoss(inv, inv, zero_flow, person, person, valid);
  EXPECT_GT(same.count.item<double>(), 0);
  EXPECT_LT(same.Mean().item<double>(), 1e-6);
  // A scaled copy has the same scale-invariant gradients.
  EXPECT_LT(FlowShapeLoss(inv, 3.0 * inv, zero_flow, person, person, valid).Mean().item<double>(),
            1e-6);
  const torch::Tensor other = 0.2 + torch::rand({2, 1, 24, 32});
  EXPECT_GT(FlowShapeLoss(inv, other, zero_flow, person, person, valid).Mean().item<double>(),
            0.05);
  // A copy shifted by 3 columns, with the flow that says so, matches on the interior.
  torch::Tensor shifted = torch::zeros_like(inv) + 0.5;
  shifted.index_put_({Slice(), Slice(), Slice(), Slice(3, 32)},
                     inv.index({Slice(), Slice(), Slice(), Slice(0, 29)}));
  torch::Tensor flow = torch::zeros({2, 2, 24, 32});
  flow.index_put_({Slice(), 0}, 3.0);
  torch::Tensor person_t = torch::zeros({2, 1, 24, 32}, torch::kBool);
  person_t.index_put_({Slice(), Slice(), Slice(), Slice(2, 26)}, true);
  EXPECT_LT(FlowShapeLoss(inv, shifted, flow, person_t, person, valid).Mean().item<double>(), 1e-5);
  // No neighbour: nothing counted.
  EXPECT_EQ(FlowShapeLoss(inv, other, zero_flow, person, person, torch::zeros({2}, torch::kBool))
                .count.item<double>(),
            0);
}

// A 32 x 32 scene at 3 m with person 1 at 5 m on rows 5..20, columns 10..15 (its patch below,
// rows 21..25, is floor at 3 m): depth and instances, (1, 1, 32, 32).
std::pair<torch::Tensor, torch::Tensor> StandingPerson() {
  torch::Tensor depth = torch::full({1, 1, 32, 32}, 3.0);
  torch::Tensor instances = torch::zeros({1, 1, 32, 32}, torch::kUInt8);
  instances.index_put_({0, 0, Slice(5, 21), Slice(10, 16)}, 1);
  depth.index_put_({0, 0, Slice(5, 21), Slice(10, 16)}, 5.0);
  return {depth, instances};
}

// One row of t' with inverse depths 1, 2, 4, 8 seen through a flow of half a pixel; t is flat
// (zero gradient), so L_f is the mean of |g_t'| over columns 0..2 (column 3 has no right
// neighbour). Warping first samples 1.5, 3, 6, 8, whose scale-invariant gradients are 1.5 / 4.5,
// 3 / 9, 2 / 14: mean 17 / 63. Taking the gradient first gives 1/3, 1/3, 1/3, 0, sampled
// halfway: 1/3, 1/3, 1/6: mean 5 / 18.
TEST(LossesTest, FlowShapeLossTakesTheGradientAfterOrBeforeTheWarp) {
  const torch::Tensor inv_t = torch::ones({1, 1, 1, 4});
  const torch::Tensor inv_tp = torch::tensor({1.0f, 2.0f, 4.0f, 8.0f}).view({1, 1, 1, 4});
  torch::Tensor flow = torch::zeros({1, 2, 1, 4});
  flow.index_put_({0, 0}, 0.5);
  const torch::Tensor person = torch::ones({1, 1, 1, 4}, torch::kBool);
  const torch::Tensor valid = torch::ones({1}, torch::kBool);
  const LossTerm after =
      FlowShapeLoss(inv_t, inv_tp, flow, person, person, valid, FlowGradient::kAfterWarp);
  const LossTerm before =
      FlowShapeLoss(inv_t, inv_tp, flow, person, person, valid, FlowGradient::kBeforeWarp);
  EXPECT_DOUBLE_EQ(after.count.item<double>(), 3);
  EXPECT_NEAR(after.Mean().item<double>(), 17.0 / 63.0, 1e-6);
  EXPECT_NEAR(before.Mean().item<double>(), 5.0 / 18.0, 1e-6);
  EXPECT_EQ(FlowGradientFromName("after-warp"), FlowGradient::kAfterWarp);
  EXPECT_EQ(FlowGradientFromName("before-warp"), FlowGradient::kBeforeWarp);
  EXPECT_THROW(FlowGradientFromName("warp"), Error);
}

// SampleSeed differs with each of its inputs and is a pure function of them.
TEST(LossesTest, SampleSeedDependsOnSeedStepFrameAndStream) {
  const uint64_t base = SampleSeed(7, 3, 11, 1);
  EXPECT_EQ(SampleSeed(7, 3, 11, 1), base);
  EXPECT_NE(SampleSeed(8, 3, 11, 1), base);
  EXPECT_NE(SampleSeed(7, 4, 11, 1), base);
  EXPECT_NE(SampleSeed(7, 3, 12, 1), base);
  EXPECT_NE(SampleSeed(7, 3, 11, 2), base);
  // Swapping step and frame gives another seed.
  EXPECT_NE(SampleSeed(7, 11, 3, 1), base);
}

// With per-sample seeds, a sample's NSC pixels are the same alone or behind another sample in
// the batch; one generator for the batch (the old way) draws them differently there.
TEST(LossesTest, NormalScaleSampleSeedsMakeEachSampleIndependentOfTheBatch) {
  const auto [depth, instances] = StandingPerson();
  const torch::Tensor ground = torch::ones({2, 1, 32, 32}, torch::kBool);
  // Which person pixels of sample `row` of a batch got a gradient.
  auto sampled = [&](const torch::Tensor& batch_depth, const torch::Tensor& batch_instances,
                     const NormalScaleOptions& options, int64_t row) {
    const torch::Tensor d = batch_depth.clone().set_requires_grad(true);
    const int64_t b = d.size(0);
    NormalScaleLoss(d, ground.narrow(0, 0, b), batch_instances, options).sum.backward();
    return d.grad()[row] != 0;
  };
  const torch::Tensor pair_depth = torch::cat({depth, depth});
  const torch::Tensor pair_instances = torch::cat({instances, instances});
  NormalScaleOptions alone;
  alone.sample_seeds = {SampleSeed(0, 5, 42, 2)};
  NormalScaleOptions behind;
  behind.sample_seeds = {SampleSeed(0, 5, 17, 2), SampleSeed(0, 5, 42, 2)};
  const torch::Tensor a = sampled(depth, instances, alone, 0);
  EXPECT_EQ(a.sum().item<int64_t>(), std::lround(0.3 * 16 * 6));
  EXPECT_TRUE(torch::equal(a, sampled(pair_depth, pair_instances, behind, 1)));
  NormalScaleOptions shared;
  EXPECT_FALSE(torch::equal(sampled(depth, instances, shared, 0),
                            sampled(pair_depth, pair_instances, shared, 1)));
  NormalScaleOptions wrong;
  wrong.sample_seeds = {1, 2, 3};
  EXPECT_THROW(NormalScaleLoss(depth, ground.narrow(0, 0, 1), instances, wrong), Error);
}

TEST(LossesTest, NormalsOfATiltedPlanePointTowardsTheCamera) {
  const int64_t h = 32, w = 40;
  const double f = 30;
  // Plane n . X = -3 with n towards the camera (n_z < 0).
  const double nx = 0.3, ny = -0.5, nz = -1.0;
  const double norm = std::sqrt(nx * nx + ny * ny + nz * nz);
  auto [xn, yn] = Rays(h, w, f, w / 2.0, h / 2.0);
  const torch::Tensor s = -3.0 * norm / (nx * xn + ny * yn + nz);
  const torch::Tensor normals =
      SurfaceNormals(s.view({1, 1, h, w}).to(torch::kFloat), Intrinsics(f, f, w / 2.0, h / 2.0));
  const torch::Tensor interior = normals.index({0, Slice(), Slice(1, h - 1), Slice(1, w - 1)});
  const torch::Tensor expected =
      torch::tensor({nx / norm, ny / norm, nz / norm}, torch::kFloat).view({3, 1, 1});
  const double min_dot = (interior * expected).sum(0).min().item<double>();
  EXPECT_GT(min_dot, 0.9999);
}

// A camera 1.5 m above the floor (world y down), a wall 6 m ahead, pitched 10 degrees up.
TEST(LossesTest, APitchedCameraLabelsTheFloorAsGroundAndTheWallNot) {
  const int64_t h = 48, w = 64;
  const double f = 40;
  const double pitch = -10.0 * M_PI / 180.0;  // rotation about x; the optical axis tilts up
  const double c = std::cos(pitch), sn = std::sin(pitch);
  auto [xn, yn] = Rays(h, w, f, w / 2.0, h / 2.0);
  // world ray = R^T * camera ray, R = Rx(pitch) = cam_from_world.
  const torch::Tensor wy = c * yn + sn * 1.0;
  const torch::Tensor wz = -sn * yn + c * 1.0;
  const torch::Tensor t_floor = torch::where(wy > 1e-6, 1.5 / wy, torch::full_like(wy, 1e9));
  const torch::Tensor t_wall = torch::where(wz > 1e-6, 6.0 / wz, torch::full_like(wz, 1e9));
  const torch::Tensor floor = t_floor < t_wall;
  const torch::Tensor depth = torch::minimum(t_floor, t_wall).view({1, 1, h, w}).to(torch::kFloat);
  const torch::Tensor normals = SurfaceNormals(depth, Intrinsics(f, f, w / 2.0, h / 2.0));
  // Pixels whose 3x3 neighbourhood lies on one surface, away from the border.
  const torch::Tensor floor_f = floor.to(torch::kFloat).view({1, 1, h, w});
  const torch::Tensor pooled = torch::avg_pool2d(floor_f, 3, 1, 1);
  torch::Tensor interior = torch::zeros({1, 1, h, w}, torch::kBool);
  interior.index_put_({Slice(), Slice(), Slice(1, h - 1), Slice(1, w - 1)}, true);
  const torch::Tensor pure_floor = interior & (pooled > 0.999);
  const torch::Tensor pure_wall = interior & (pooled < 0.001);
  ASSERT_GT(pure_floor.sum().item<int64_t>(), 100);
  ASSERT_GT(pure_wall.sum().item<int64_t>(), 100);
  // paper mode: up = (0, -1, 0) in the camera, 15 degrees.
  const torch::Tensor paper =
      GroundMask(normals, torch::tensor({0.0f, -1.0f, 0.0f}).view({1, 3}), 15.0);
  EXPECT_TRUE(paper.index({pure_floor}).all().item<bool>());
  EXPECT_FALSE(paper.index({pure_wall}).any().item<bool>());
  // gravity mode: up = R * (0, -1, 0) with a tight threshold.
  const torch::Tensor up =
      torch::tensor({0.0f, static_cast<float>(-c), static_cast<float>(-sn)}).view({1, 3});
  const torch::Tensor gravity = GroundMask(normals, up, 3.0);
  EXPECT_TRUE(gravity.index({pure_floor}).all().item<bool>());
  EXPECT_FALSE(gravity.index({pure_wall}).any().item<bool>());
  // Without the tilt allowance (threshold 5 deg), paper mode misses the floor.
  EXPECT_FALSE(GroundMask(normals, torch::tensor({0.0f, -1.0f, 0.0f}).view({1, 3}), 5.0)
                   .index({pure_floor})
                   .any()
                   .item<bool>());
}

TEST(LossesTest, NormalScaleLossPullsPersonsTowardTheDetachedPatchMedian) {
  const int64_t h = 32, w = 32;
  auto [init, instances] = StandingPerson();
  // Person 2 touches the bottom edge: skipped.
  instances.index_put_({0, 0, Slice(26, 32), Slice(20, 24)}, 2);
  init.index_put_({0, 0, Slice(26, 32), Slice(20, 24)}, 9.0);
  const torch::Tensor depth = init.clone().set_requires_grad(true);
  const torch::Tensor ground = torch::ones({1, 1, h, w}, torch::kBool);
  NormalScaleOptions options;
  options.patch_size = 5;
  const LossTerm term = NormalScaleLoss(depth, ground, instances, options);
  EXPECT_DOUBLE_EQ(term.count.item<double>(), std::round(0.3 * 16 * 6));
  EXPECT_NEAR(term.Mean().item<double>(), 2.0 / 5.0, 1e-6);
  term.Mean().backward();
  const torch::Tensor grad = depth.grad();
  // Sampled person pixels get a positive gradient (descent lowers them toward 3 m) ...
  const torch::Tensor person1 = grad.index({0, 0, Slice(5, 21), Slice(10, 16)});
  EXPECT_EQ((person1 > 0).sum().item<int64_t>(), static_cast<int64_t>(term.count.item<double>()));
  EXPECT_EQ((person1 < 0).sum().item<int64_t>(), 0);
  // ... the median's patch gets none (detached), nor does the skipped person.
  EXPECT_EQ(grad.index({0, 0, Slice(21, 26), Slice()}).abs().sum().item<double>(), 0.0);
  EXPECT_EQ(grad.index({0, 0, Slice(26, 32), Slice(20, 24)}).abs().sum().item<double>(), 0.0);
  // A few descent steps bring the person to the floor's depth.
  torch::Tensor param = init.clone().set_requires_grad(true);
  torch::optim::SGD sgd({param}, torch::optim::SGDOptions(20.0));
  for (int i = 0; i < 200; ++i) {
    sgd.zero_grad();
    options.seed = static_cast<uint64_t>(i);
    NormalScaleLoss(param, ground, instances, options).Mean().backward();
    sgd.step();
  }
  const double person_mean = param.index({0, 0, Slice(5, 21), Slice(10, 16)}).mean().item<double>();
  EXPECT_NEAR(person_mean, 3.0, 0.3);
  // No ground in the patch: nothing counted.
  EXPECT_EQ(
      NormalScaleLoss(depth, torch::zeros_like(ground), instances, options).count.item<double>(),
      0);
}

// --nsc-ground patch: with no pixel labelled ground, every non-person pixel of B is a
// candidate (rows 18..22 of the 5 x 5 patch outside the person: rows 21, 22 at 3 m), so the
// person is pulled to 3 m, where the normals form gives no target at all.
TEST(LossesTest, NormalScalePatchModeNeedsNoGround) {
  const int64_t h = 32, w = 32;
  torch::Tensor depth = torch::full({1, 1, h, w}, 8.0);
  depth.index_put_({0, 0, Slice(21, 23), Slice()}, 3.0);
  torch::Tensor instances = torch::zeros({1, 1, h, w}, torch::kUInt8);
  instances.index_put_({0, 0, Slice(5, 21), Slice(10, 16)}, 1);
  depth.index_put_({0, 0, Slice(5, 21), Slice(10, 16)}, 5.0);
  const torch::Tensor no_ground = torch::zeros({1, 1, h, w}, torch::kBool);
  NormalScaleOptions options;
  options.patch_size = 5;
  NormalScaleStats stats;
  EXPECT_EQ(NormalScaleLoss(depth, no_ground, instances, options, &stats).count.item<double>(), 0);
  EXPECT_EQ(stats.active_people, 0);
  options.require_ground = false;
  const LossTerm term = NormalScaleLoss(depth, no_ground, instances, options, &stats);
  EXPECT_NEAR(term.Mean().item<double>(), 2.0 / 5.0, 1e-6);  // |5 - 3| / 5
  EXPECT_EQ(stats.active_people, 1);
  EXPECT_TRUE(NormalScaleRequiresGround("normals"));
  EXPECT_FALSE(NormalScaleRequiresGround("patch"));
  EXPECT_THROW(NormalScaleRequiresGround("floor"), Error);
}

// A person cut by the bottom edge has no contact point in view. With bound_cut_people, the
// floor in the bottom 5 rows beside it (columns 10 - 10 .. 15 + 10, here at 4 m) bounds it from
// above: at 6 m it is pulled in by (6 - 4) / 6; at 3 m (nearer than the bound) it costs
// nothing. Without the option (the paper) it is skipped.
TEST(LossesTest, NormalScaleBoundsPeopleCutByTheBottomEdge) {
  const int64_t h = 32, w = 32;
  torch::Tensor depth = torch::full({1, 1, h, w}, 9.0);
  depth.index_put_({0, 0, Slice(27, 32), Slice()}, 4.0);    // the floor in the bottom rows
  depth.index_put_({0, 0, Slice(27, 32), Slice(27, 32)}, 20.0);  // beyond the column window
  torch::Tensor instances = torch::zeros({1, 1, h, w}, torch::kUInt8);
  instances.index_put_({0, 0, Slice(10, 32), Slice(10, 16)}, 1);
  depth.index_put_({0, 0, Slice(10, 32), Slice(10, 16)}, 6.0);
  const torch::Tensor ground = torch::ones({1, 1, h, w}, torch::kBool);
  NormalScaleOptions options;
  options.patch_size = 5;
  NormalScaleStats stats;
  EXPECT_EQ(NormalScaleLoss(depth, ground, instances, options, &stats).count.item<double>(), 0);
  EXPECT_EQ(stats.people, 1);
  EXPECT_EQ(stats.bounded_people, 0);
  options.bound_cut_people = true;
  const LossTerm far = NormalScaleLoss(depth, ground, instances, options, &stats);
  EXPECT_GT(far.count.item<double>(), 0);
  EXPECT_NEAR(far.Mean().item<double>(), 2.0 / 6.0, 1e-6);
  EXPECT_EQ(stats.bounded_people, 1);
  EXPECT_EQ(stats.active_people, 0);
  // The gradient only pulls in: d/dD of (D - 4) / D = 4 / D^2 > 0 at every sampled pixel.
  torch::Tensor param = depth.clone().requires_grad_(true);
  NormalScaleLoss(param, ground, instances, options).sum.backward();
  EXPECT_GT(param.grad().sum().item<double>(), 0);
  EXPECT_GE(param.grad().min().item<double>(), 0);
  depth.index_put_({0, 0, Slice(10, 32), Slice(10, 16)}, 3.0);
  EXPECT_NEAR(NormalScaleLoss(depth, ground, instances, options).sum.item<double>(), 0, 1e-9);
  EXPECT_TRUE(NormalScaleBoundsCutPeople("bound"));
  EXPECT_FALSE(NormalScaleBoundsCutPeople("skip"));
  EXPECT_THROW(NormalScaleBoundsCutPeople("clip"), Error);
}

TEST(LossesTest, PatchSizeScalesWithTheWidthWithAFloorOf5) {
  EXPECT_EQ(NormalScalePatchSize(1024), 20);
  EXPECT_EQ(NormalScalePatchSize(512), 10);
  EXPECT_EQ(NormalScalePatchSize(256), 5);
  EXPECT_EQ(NormalScalePatchSize(128), 5);  // 2.5 px scaled: the floor
}

// B is centred on the person's lowest row, as the paper places it: a 5 x 5 patch under a
// person whose lowest row is 20 spans rows 18..22, so only rows 21 and 22 (floor at 3 m) are
// ground outside the person; rows 23..25 (at 8 m, still labelled ground) would outvote them
// under a patch placed entirely below (rows 21..25: median 8 m, loss 3 / 5).
TEST(LossesTest, NormalScalePatchIsCentredOnTheLowestPersonRow) {
  const int64_t h = 32, w = 32;
  torch::Tensor depth = torch::full({1, 1, h, w}, 8.0);
  depth.index_put_({0, 0, Slice(21, 23), Slice()}, 3.0);
  torch::Tensor instances = torch::zeros({1, 1, h, w}, torch::kUInt8);
  instances.index_put_({0, 0, Slice(5, 21), Slice(10, 16)}, 1);
  depth.index_put_({0, 0, Slice(5, 21), Slice(10, 16)}, 5.0);
  // Person 2 touches the bottom edge: seen, never active.
  instances.index_put_({0, 0, Slice(26, 32), Slice(20, 24)}, 2);
  const torch::Tensor ground = instances == 0;
  NormalScaleOptions options;
  options.patch_size = 5;
  NormalScaleStats stats;
  const LossTerm term = NormalScaleLoss(depth, ground, instances, options, &stats);
  EXPECT_NEAR(term.Mean().item<double>(), 2.0 / 5.0, 1e-6);  // |5 - 3| / 5
  EXPECT_EQ(stats.people, 2);
  EXPECT_EQ(stats.active_people, 1);
}

// The normal is the mean of the four normalised cross products: at a depth step, the large
// cross products of the pairs that span the step no longer outweigh the plane's. On the
// fronto-parallel plane at 2 m left of a step to 20 m, the pixel next to the step has two
// pairs on the plane (normal (0, 0, -1)) and two spanning it: the unit mean gives z = -0.58
// there (worked in PyTorch), the unnormalised sum only -0.29.
TEST(LossesTest, NormalsAverageTheUnitCrossProducts) {
  const int64_t h = 8, w = 8;
  torch::Tensor depth = torch::full({1, 1, h, w}, 2.0f);
  depth.index_put_({0, 0, Slice(), Slice(5, 8)}, 20.0f);
  const torch::Tensor normals = SurfaceNormals(depth, Intrinsics(8, 8, 4, 4));
  EXPECT_NEAR(normals.index({0, 2, 4, 2}).item<float>(), -1.0f, 1e-5f);  // inside the plane
  const torch::Tensor at_step = normals.index({0, Slice(), 4, 4});
  EXPECT_NEAR(at_step.norm().item<float>(), 1.0f, 1e-5f);
  EXPECT_NEAR(at_step[2].item<float>(), -0.577f, 0.01f);
}

}  // namespace
}  // namespace dnd
