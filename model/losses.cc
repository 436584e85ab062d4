#include "model/losses.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "util/error.h"

namespace dnd {
namespace F = torch::nn::functional;
using torch::indexing::None;
using torch::indexing::Slice;

namespace {

// Returns (x, y) pixel-centre coordinates, each (H, W), of `like`'s dtype and device.
std::pair<torch::Tensor, torch::Tensor> PixelCentres(int64_t height, int64_t width,
                                                     const torch::TensorOptions& options) {
  const torch::Tensor ys = torch::arange(height, options) + 0.5;
  const torch::Tensor xs = torch::arange(width, options) + 0.5;
  std::vector<torch::Tensor> grids = torch::meshgrid({ys, xs}, "ij");
  return {grids[1], grids[0]};
}

// Back-projects every pixel centre with its depth: (B, 3, H, W) points in camera t.
torch::Tensor BackProject(const torch::Tensor& depth, const torch::Tensor& intrinsics) {
  const int64_t b = depth.size(0);
  const auto [x, y] = PixelCentres(depth.size(2), depth.size(3), depth.options());
  const torch::Tensor k = intrinsics.to(depth.scalar_type()).view({b, 4, 1, 1});
  const torch::Tensor d = depth.select(1, 0);
  const torch::Tensor fx = k.select(1, 0);
  const torch::Tensor fy = k.select(1, 1);
  const torch::Tensor cx = k.select(1, 2);
  const torch::Tensor cy = k.select(1, 3);
  return torch::stack({(x - cx) / fx * d, (y - cy) / fy * d, d}, 1);
}

torch::Tensor ZeroLike(const torch::Tensor& t) { return (t.sum() * 0.0).reshape({}); }

}  // namespace

LossReduction LossReductionFromName(const std::string& name) {
  if (name == "mean") return LossReduction::kMean;
  if (name == "paper") return LossReduction::kPaper;
  Fail("--loss-reduction must be mean or paper, got '", name, "'");
}

torch::Tensor LossTerm::Mean() const {
  return sum / torch::clamp_min(count.to(sum.scalar_type()), 1e-12) *
         (count.to(sum.scalar_type()) > 0).to(sum.scalar_type());
}

torch::Tensor LossTerm::Reduce(LossReduction reduction, int64_t width, int64_t height,
                              bool paper_mean) const {
  if (reduction == LossReduction::kMean || paper_mean) return Mean();
  return sum * (1024.0 * 768.0 / (static_cast<double>(width) * static_cast<double>(height)));
}

DepthLossKind DepthLossKindFromName(const std::string& name) {
  if (name == "l1") return DepthLossKind::kL1;
  if (name == "log") return DepthLossKind::kLog;
  Fail("--depth-loss must be l1 or log, got '", name, "'");
}

LossTerm SparseDepthLoss(const torch::Tensor& depth, const torch::Tensor& sparse,
                         DepthLossKind kind) {
  const torch::Tensor valid = (sparse > 0).detach();
  const torch::Tensor mask = valid.to(depth.scalar_type());
  torch::Tensor diff;
  if (kind == DepthLossKind::kLog) {
    // The clamp keeps the logarithm finite where there is no point (masked out anyway).
    diff = torch::abs(torch::log(torch::clamp_min(depth, 1e-6)) -
                      torch::log(torch::clamp_min(sparse, 1e-6))) *
           mask;
  } else {
    diff = torch::abs(depth - sparse) * mask;
  }
  return {diff.sum(), valid.sum()};
}

Reprojection Reproject(const torch::Tensor& depth, const torch::Tensor& intrinsics,
                       const torch::Tensor& tp_from_t) {
  const int64_t b = depth.size(0);
  const int64_t h = depth.size(2);
  const int64_t w = depth.size(3);
  const torch::Tensor points = BackProject(depth, intrinsics).view({b, 3, h * w});
  const torch::Tensor pose = tp_from_t.to(depth.scalar_type());
  const torch::Tensor rotation = pose.index({Slice(), Slice(0, 3), Slice(0, 3)});
  const torch::Tensor translation = pose.index({Slice(), Slice(0, 3), Slice(3, 4)});
  const torch::Tensor moved = torch::bmm(rotation, points) + translation;
  const torch::Tensor z = moved.select(1, 2);
  const torch::Tensor z_safe = torch::clamp_min(z, 1e-6);
  const torch::Tensor k = intrinsics.to(depth.scalar_type());
  const torch::Tensor u =
      k.select(1, 0).view({b, 1}) * moved.select(1, 0) / z_safe + k.select(1, 2).view({b, 1});
  const torch::Tensor v =
      k.select(1, 1).view({b, 1}) * moved.select(1, 1) / z_safe + k.select(1, 3).view({b, 1});
  Reprojection result;
  result.in_view = ((z > 1e-6) & (u >= 0) & (u <= w) & (v >= 0) & (v <= h)).view({b, 1, h, w});
  result.grid = torch::stack({2.0 * u / w - 1.0, 2.0 * v / h - 1.0}, -1).view({b, h, w, 2});
  return result;
}

torch::Tensor FlowGrid(const torch::Tensor& flow) {
  const int64_t h = flow.size(2);
  const int64_t w = flow.size(3);
  const auto [x, y] = PixelCentres(h, w, flow.options());
  const torch::Tensor u = x + flow.select(1, 0);
  const torch::Tensor v = y + flow.select(1, 1);
  return torch::stack({2.0 * u / w - 1.0, 2.0 * v / h - 1.0}, -1);
}

torch::Tensor SampleBilinear(const torch::Tensor& image, const torch::Tensor& grid) {
  return F::grid_sample(image, grid.to(image.scalar_type()),
                        F::GridSampleFuncOptions()
                            .mode(torch::kBilinear)
                            .padding_mode(torch::kBorder)
                            .align_corners(false));
}

torch::Tensor SsimDissimilarity(const torch::Tensor& x, const torch::Tensor& y) {
  constexpr double kC1 = 0.01 * 0.01;
  constexpr double kC2 = 0.03 * 0.03;
  auto pool = [](const torch::Tensor& t) {
    return torch::avg_pool2d(torch::reflection_pad2d(t, {1, 1, 1, 1}), 3, 1);
  };
  const torch::Tensor mu_x = pool(x);
  const torch::Tensor mu_y = pool(y);
  const torch::Tensor sigma_x = pool(x * x) - mu_x * mu_x;
  const torch::Tensor sigma_y = pool(y * y) - mu_y * mu_y;
  const torch::Tensor sigma_xy = pool(x * y) - mu_x * mu_y;
  const torch::Tensor numerator = (2 * mu_x * mu_y + kC1) * (2 * sigma_xy + kC2);
  const torch::Tensor denominator = (mu_x * mu_x + mu_y * mu_y + kC1) * (sigma_x + sigma_y + kC2);
  return torch::clamp((1 - numerator / denominator) / 2, 0, 1);
}

torch::Tensor PhotometricError(const torch::Tensor& predicted, const torch::Tensor& target) {
  const torch::Tensor l1 = torch::abs(predicted - target).mean(1, true);
  const torch::Tensor ssim = SsimDissimilarity(predicted, target).mean(1, true);
  return 0.85 * ssim + 0.15 * l1;
}

LossTerm PhotometricLoss(const std::vector<torch::Tensor>& inv_depths, const torch::Tensor& target,
                         const std::vector<torch::Tensor>& sources,
                         const std::vector<torch::Tensor>& tp_from_t,
                         const std::vector<torch::Tensor>& source_valid,
                         const torch::Tensor& intrinsics) {
  Check(!sources.empty() && sources.size() == tp_from_t.size() &&
            sources.size() == source_valid.size(),
        "PhotometricLoss: need as many poses and validity flags as sources");
  constexpr double kOut = 1.0e3;  // above any photometric error (at most 1)
  const int64_t b = target.size(0);
  const int64_t h = target.size(2);
  const int64_t w = target.size(3);
  std::vector<torch::Tensor> identity;
  for (size_t k = 0; k < sources.size(); ++k) {
    const torch::Tensor valid = source_valid[k].to(torch::kBool).view({b, 1, 1, 1});
    identity.push_back(torch::where(valid, PhotometricError(sources[k], target),
                                    torch::full_like(target.narrow(1, 0, 1), kOut)));
  }
  const torch::Tensor min_identity = std::get<0>(torch::cat(identity, 1).min(1, true)).detach();
  torch::Tensor sum = ZeroLike(inv_depths[0]);
  torch::Tensor count = torch::zeros({}, target.options());
  for (const torch::Tensor& inv : inv_depths) {
    const torch::Tensor depth = 1.0 / UpsampleTo(inv, h, w);
    std::vector<torch::Tensor> errors;
    for (size_t k = 0; k < sources.size(); ++k) {
      const Reprojection reprojection = Reproject(depth, intrinsics, tp_from_t[k]);
      const torch::Tensor warped = SampleBilinear(sources[k], reprojection.grid);
      const torch::Tensor ok =
          reprojection.in_view & source_valid[k].to(torch::kBool).view({b, 1, 1, 1});
      errors.push_back(
          torch::where(ok, PhotometricError(warped, target), torch::full_like(depth, kOut)));
    }
    const torch::Tensor min_error = std::get<0>(torch::cat(errors, 1).min(1, true));
    const torch::Tensor keep = ((min_error < min_identity) & (min_error < 0.5 * kOut)).detach();
    sum = sum + (min_error * keep.to(min_error.scalar_type())).sum();
    count = count + keep.sum().to(count.scalar_type());
  }
  return {sum, count};
}

LossTerm SmoothnessLoss(const std::vector<torch::Tensor>& inv_depths, const torch::Tensor& image,
                        const torch::Tensor& person) {
  torch::Tensor sum = ZeroLike(inv_depths[0]);
  torch::Tensor count = torch::zeros({}, image.options());
  for (size_t s = 0; s < inv_depths.size(); ++s) {
    const torch::Tensor& inv = inv_depths[s];
    const int64_t h = inv.size(2);
    const int64_t w = inv.size(3);
    torch::Tensor img = image;
    torch::Tensor free = (~person.to(torch::kBool)).to(image.scalar_type());
    if (h != image.size(2) || w != image.size(3)) {
      img = F::adaptive_avg_pool2d(image, F::AdaptiveAvgPool2dFuncOptions({h, w}));
      free = F::interpolate(
          free, F::InterpolateFuncOptions().size(std::vector<int64_t>{h, w}).mode(torch::kNearest));
    }
    const double weight = 1.0 / std::pow(2.0, static_cast<double>(s));
    const torch::Tensor u = inv / inv.mean({2, 3}, true);
    const torch::Tensor dx =
        torch::abs(u.index({"...", Slice(1, None)}) - u.index({"...", Slice(None, -1)}));
    const torch::Tensor dy = torch::abs(u.index({"...", Slice(1, None), Slice()}) -
                                        u.index({"...", Slice(None, -1), Slice()}));
    const torch::Tensor ix =
        torch::abs(img.index({"...", Slice(1, None)}) - img.index({"...", Slice(None, -1)}))
            .mean(1, true);
    const torch::Tensor iy = torch::abs(img.index({"...", Slice(1, None), Slice()}) -
                                        img.index({"...", Slice(None, -1), Slice()}))
                                 .mean(1, true);
    const torch::Tensor okx =
        free.index({"...", Slice(1, None)}) * free.index({"...", Slice(None, -1)});
    const torch::Tensor oky = free.index({"...", Slice(1, None), Slice()}) *
                              free.index({"...", Slice(None, -1), Slice()});
    sum = sum + weight * ((dx * torch::exp(-ix) * okx).sum() + (dy * torch::exp(-iy) * oky).sum());
    count = count + weight * (okx.sum() + oky.sum());
  }
  return {sum, count};
}

torch::Tensor ScaleInvariantGradient(const torch::Tensor& inv_depth) {
  const torch::Tensor u = inv_depth / inv_depth.mean({2, 3}, true);
  const torch::Tensor right = u.index({"...", Slice(1, None)});
  const torch::Tensor left = u.index({"...", Slice(None, -1)});
  const torch::Tensor below = u.index({"...", Slice(1, None), Slice()});
  const torch::Tensor above = u.index({"...", Slice(None, -1), Slice()});
  const torch::Tensor gx = F::pad((right - left) / (torch::abs(right) + torch::abs(left) + 1e-12),
                                  F::PadFuncOptions({0, 1, 0, 0}));
  const torch::Tensor gy = F::pad((below - above) / (torch::abs(below) + torch::abs(above) + 1e-12),
                                  F::PadFuncOptions({0, 0, 0, 1}));
  return torch::cat({gx, gy}, 1);
}

FlowGradient FlowGradientFromName(const std::string& name) {
  if (name == "after-warp") return FlowGradient::kAfterWarp;
  if (name == "before-warp") return FlowGradient::kBeforeWarp;
  Fail("--fsc-gradient must be after-warp or before-warp, got '", name, "'");
}

uint64_t SampleSeed(uint64_t run_seed, int64_t step, int64_t frame, uint64_t stream) {
  auto mix = [](uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  };
  uint64_t h = mix(run_seed);
  for (uint64_t v : {static_cast<uint64_t>(step), static_cast<uint64_t>(frame), stream}) {
    h = mix(h ^ v);
  }
  return h;
}

LossTerm FlowShapeLoss(const torch::Tensor& inv_depth_t, const torch::Tensor& inv_depth_tp,
                       const torch::Tensor& flow, const torch::Tensor& person_t,
                       const torch::Tensor& person_tp, const torch::Tensor& valid,
                       FlowGradient gradient) {
  const int64_t b = inv_depth_t.size(0);
  const int64_t h = inv_depth_t.size(2);
  const int64_t w = inv_depth_t.size(3);
  const torch::Tensor grid = FlowGrid(flow.to(inv_depth_t.scalar_type()));
  const torch::Tensor g_t = ScaleInvariantGradient(inv_depth_t);
  // The scale-invariant gradient does not change with a map's scale, so warping d_t' or
  // d*_t' = d_t' / mean(d_t') gives the same g_tp.
  const torch::Tensor g_tp =
      gradient == FlowGradient::kAfterWarp
          ? ScaleInvariantGradient(SampleBilinear(inv_depth_tp, grid))
          : SampleBilinear(ScaleInvariantGradient(inv_depth_tp), grid);
  const torch::Tensor person_tp_sampled =
      F::grid_sample(person_tp.to(inv_depth_t.scalar_type()), grid,
                     F::GridSampleFuncOptions()
                         .mode(torch::kNearest)
                         .padding_mode(torch::kZeros)
                         .align_corners(false)) > 0.5;
  const torch::Tensor in_view =
      ((grid.select(3, 0).abs() <= 1) & (grid.select(3, 1).abs() <= 1)).view({b, 1, h, w});
  const torch::Tensor m = (person_t.to(torch::kBool) & person_tp_sampled & in_view &
                           valid.to(torch::kBool).view({b, 1, 1, 1}))
                              .detach();
  const torch::Tensor col =
      torch::arange(w, inv_depth_t.options().dtype(torch::kLong)).view({1, 1, 1, w});
  const torch::Tensor row =
      torch::arange(h, inv_depth_t.options().dtype(torch::kLong)).view({1, 1, h, 1});
  const torch::Tensor mx = (m & (col < w - 1)).to(inv_depth_t.scalar_type());
  const torch::Tensor my = (m & (row < h - 1)).to(inv_depth_t.scalar_type());
  const torch::Tensor diff = torch::abs(g_t - g_tp);
  const torch::Tensor sum = (diff.narrow(1, 0, 1) * mx).sum() + (diff.narrow(1, 1, 1) * my).sum();
  return {sum, mx.sum() + my.sum()};
}

torch::Tensor SurfaceNormals(const torch::Tensor& depth, const torch::Tensor& intrinsics) {
  const int64_t h = depth.size(2);
  const int64_t w = depth.size(3);
  const torch::Tensor points = BackProject(depth, intrinsics);
  const torch::Tensor padded = torch::replication_pad2d(points, {1, 1, 1, 1});
  auto shift = [&](int64_t dy, int64_t dx) {
    return padded.index({Slice(), Slice(), Slice(1 + dy, 1 + dy + h), Slice(1 + dx, 1 + dx + w)}) -
           points;
  };
  const torch::Tensor e = shift(0, 1), n = shift(-1, 0), wv = shift(0, -1), s = shift(1, 0);
  const torch::Tensor ne = shift(-1, 1), nw = shift(-1, -1), sw = shift(1, -1), se = shift(1, 1);
  // The mean of the four normalised cross products (the paper's N_t), then unit length.
  auto unit = [](const torch::Tensor& v) { return v / (v.norm(2, 1, true) + 1e-12); };
  torch::Tensor normal = unit(torch::cross(e, n, 1)) + unit(torch::cross(wv, s, 1)) +
                         unit(torch::cross(ne, nw, 1)) + unit(torch::cross(sw, se, 1));
  normal = unit(normal / 4);
  const torch::Tensor away = (normal * points).sum(1, true) > 0;
  return torch::where(away, -normal, normal);
}

torch::Tensor GroundMask(const torch::Tensor& normals, const torch::Tensor& up,
                         double threshold_deg) {
  const int64_t b = normals.size(0);
  const torch::Tensor cosine =
      (normals * up.to(normals.scalar_type()).view({b, 3, 1, 1})).sum(1, true);
  return cosine > std::cos(threshold_deg * M_PI / 180.0);
}

bool NormalScaleRequiresGround(const std::string& name) {
  if (name == "normals") return true;
  if (name == "patch") return false;
  Fail("--nsc-ground must be normals or patch, got '", name, "'");
}

bool NormalScaleBoundsCutPeople(const std::string& name) {
  if (name == "bound") return true;
  if (name == "skip") return false;
  Fail("--nsc-cut must be skip or bound, got '", name, "'");
}

int NormalScalePatchSize(int64_t width) {
  return std::max(kMinNormalScalePatchSize,
                  static_cast<int>(std::lround(20.0 * static_cast<double>(width) / 1024.0)));
}

LossTerm NormalScaleLoss(const torch::Tensor& depth, const torch::Tensor& ground,
                         const torch::Tensor& instances, const NormalScaleOptions& options,
                         NormalScaleStats* stats) {
  const int64_t b = depth.size(0);
  const int64_t h = depth.size(2);
  const int64_t w = depth.size(3);
  const torch::Tensor depth_cpu = depth.detach().to(torch::kCPU, torch::kFloat).contiguous();
  const torch::Tensor ground_cpu = ground.to(torch::kCPU).to(torch::kBool).contiguous();
  const torch::Tensor inst_cpu = instances.to(torch::kCPU).to(torch::kUInt8).contiguous();
  const float* d = depth_cpu.data_ptr<float>();
  const bool* g = ground_cpu.data_ptr<bool>();
  const uint8_t* inst = inst_cpu.data_ptr<uint8_t>();
  Check(options.sample_seeds.empty() || static_cast<int64_t>(options.sample_seeds.size()) == b,
        "NormalScaleLoss: need one sample seed per sample, got ", options.sample_seeds.size(),
        " for ", b);
  std::mt19937_64 rng(options.seed);
  std::vector<int64_t> indices;
  std::vector<float> medians;
  std::vector<float> is_bound;  // 1: hinge (cut person), 0: |D - m| (contact point in view)
  const int s = options.patch_size;
  auto candidate = [&](int64_t p) { return inst[p] == 0 && (g[p] || !options.require_ground); };
  for (int64_t bi = 0; bi < b; ++bi) {
    const int64_t base = bi * h * w;
    if (!options.sample_seeds.empty()) rng.seed(options.sample_seeds[bi]);
    std::vector<std::vector<int64_t>> pixels(256);
    for (int64_t p = 0; p < h * w; ++p) {
      if (inst[base + p] != 0) pixels[inst[base + p]].push_back(p);
    }
    for (int k = 1; k < 256; ++k) {
      const std::vector<int64_t>& own = pixels[k];
      if (own.empty()) continue;
      if (stats != nullptr) ++stats->people;
      int64_t bottom = 0;
      for (int64_t p : own) bottom = std::max(bottom, p / w);
      const bool cut = bottom >= h - 1;  // touches the bottom edge
      if (cut && !options.bound_cut_people) continue;
      double col_sum = 0;
      int64_t col_count = 0, col_min = w, col_max = -1;
      for (int64_t p : own) {
        if (p / w == bottom) {
          col_sum += static_cast<double>(p % w);
          ++col_count;
          col_min = std::min(col_min, p % w);
          col_max = std::max(col_max, p % w);
        }
      }
      std::vector<float> patch;
      if (cut) {
        for (int64_t y = std::max<int64_t>(0, h - s); y < h; ++y) {
          for (int64_t x = std::max<int64_t>(0, col_min - 2 * s);
               x <= std::min<int64_t>(w - 1, col_max + 2 * s); ++x) {
            if (candidate(base + y * w + x)) patch.push_back(d[base + y * w + x]);
          }
        }
      } else {
        const int64_t centre = std::lround(col_sum / static_cast<double>(col_count));
        const int64_t x0 = centre - s / 2;
        const int64_t y0 = bottom - s / 2;
        for (int64_t y = std::max<int64_t>(0, y0); y < std::min(h, y0 + s); ++y) {
          for (int64_t x = std::max<int64_t>(0, x0); x < std::min(w, x0 + s); ++x) {
            if (candidate(base + y * w + x)) patch.push_back(d[base + y * w + x]);
          }
        }
      }
      if (patch.empty()) continue;
      if (stats != nullptr) ++(cut ? stats->bounded_people : stats->active_people);
      std::nth_element(patch.begin(), patch.begin() + patch.size() / 2, patch.end());
      const float median = patch[patch.size() / 2];
      const size_t want =
          std::max<size_t>(1, static_cast<size_t>(std::lround(options.sample_fraction *
                                                              static_cast<double>(own.size()))));
      std::vector<int64_t> sampled;
      std::sample(own.begin(), own.end(), std::back_inserter(sampled), std::min(want, own.size()),
                  rng);
      for (int64_t p : sampled) {
        indices.push_back(base + p);
        medians.push_back(median);
        is_bound.push_back(cut ? 1.0f : 0.0f);
      }
    }
  }
  if (indices.empty()) return {ZeroLike(depth), torch::zeros({}, depth.options())};
  const torch::Tensor index =
      torch::from_blob(indices.data(), {static_cast<int64_t>(indices.size())}, torch::kLong)
          .clone()
          .to(depth.device());
  const torch::Tensor target =
      torch::from_blob(medians.data(), {static_cast<int64_t>(medians.size())}, torch::kFloat)
          .clone()
          .to(depth.device(), depth.scalar_type());
  const torch::Tensor bound =
      torch::from_blob(is_bound.data(), {static_cast<int64_t>(is_bound.size())}, torch::kFloat)
          .clone()
          .to(depth.device(), depth.scalar_type());
  const torch::Tensor values = depth.reshape({-1}).index_select(0, index);
  const torch::Tensor two_sided = torch::abs(values - target);
  const torch::Tensor hinge = torch::relu(values - target);
  return {((bound * hinge + (1 - bound) * two_sided) / values).sum(),
          torch::full({}, static_cast<double>(indices.size()), depth.options())};
}

torch::Tensor UpsampleTo(const torch::Tensor& map, int64_t height, int64_t width) {
  if (map.size(2) == height && map.size(3) == width) return map;
  return F::interpolate(map, F::InterpolateFuncOptions()
                                 .size(std::vector<int64_t>{height, width})
                                 .mode(torch::kBilinear)
                                 .align_corners(false));
}

}  // namespace dnd
