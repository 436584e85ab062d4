// The DnD losses, each its own function. Conventions for every function:
//   images       float (B, 3, H, W) in [0, 1]
//   depth        float (B, 1, H, W) z-depth in metres; inv_depth = 1 / depth
//   intrinsics   float (B, 4): fx, fy, cx, cy in pixels at the tensor's resolution, COLMAP
//                convention (pixel (row i, column j) has its centre at (j + 0.5, i + 0.5))
//   tp_from_t    float (B, 4, 4): maps points of camera t into the neighbour t'
//   flow         float (B, 2, H, W): (dx, dy) in pixels from t to t', I_t(p) ~ I_t'(p + flow)
//   masks        bool (B, 1, H, W)
// Sampling at a pixel position (x, y) uses grid_sample(align_corners = false) at
// x_n = 2x / W - 1, y_n = 2y / H - 1.
//
// Each loss returns a LossTerm (sum and count of its per-pixel values); Reduce() turns it into
// the mean (the default) or the paper's reduction: for L_d, L_s and L_n the sum scaled to
// 1024x768 (sum * 1024 * 768 / (W * H), the sum at the paper's resolution, so that its weights
// carry over to other sizes), for L_f and L_ph the mean.
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <string>
#include <vector>

namespace dnd {

// How a LossTerm becomes a scalar.
enum class LossReduction { kMean, kPaper };

// Parses "mean" or "paper"; throws dnd::Error otherwise.
LossReduction LossReductionFromName(const std::string& name);

// A loss as the sum of its per-pixel values and their (possibly weighted) count.
struct LossTerm {
  torch::Tensor sum;
  torch::Tensor count;

  // Returns sum / count (0 when count is 0).
  torch::Tensor Mean() const;
  // Returns the mean, or for kPaper the sum scaled by 1024 * 768 / (width * height), or the
  // mean when `paper_mean` (the paper writes L_f as a mean over M and gives L_ph no reduction,
  // so it follows monodepth2's mean; L_d, L_s and L_n are sums).
  torch::Tensor Reduce(LossReduction reduction, int64_t width, int64_t height,
                       bool paper_mean = false) const;
};

// How L_d compares a prediction with a sparse depth.
enum class DepthLossKind {
  kL1,   // |D - D*| in metres (the paper)
  kLog,  // |ln D - ln D*|: a relative error, so near and far points weigh alike
};

// Parses "l1" or "log"; throws dnd::Error otherwise.
DepthLossKind DepthLossKindFromName(const std::string& name);

// L_d: |depth - sparse| (or |ln depth - ln sparse| for kLog) on the pixels where sparse > 0.
LossTerm SparseDepthLoss(const torch::Tensor& depth, const torch::Tensor& sparse,
                         DepthLossKind kind = DepthLossKind::kL1);

// Where the pixels of t land in t': `grid` (B, H, W, 2) in grid_sample coordinates and
// `in_view` (B, 1, H, W), true when the point is in front of t' and inside its image.
struct Reprojection {
  torch::Tensor grid;
  torch::Tensor in_view;
};

// Back-projects pixel centres with `depth` and `intrinsics`, moves them by `tp_from_t` and
// projects them into t' (same intrinsics and size).
Reprojection Reproject(const torch::Tensor& depth, const torch::Tensor& intrinsics,
                       const torch::Tensor& tp_from_t);

// Returns the pixel-centre positions moved by `flow` as a grid_sample grid (B, H, W, 2).
torch::Tensor FlowGrid(const torch::Tensor& flow);

// Samples `image` at `grid` (bilinear, border padding, align_corners = false).
torch::Tensor SampleBilinear(const torch::Tensor& image, const torch::Tensor& grid);

// Returns (1 - SSIM(x, y)) / 2 per pixel and channel, clamped to [0, 1]: 3x3 windows with
// reflection padding, C1 = 0.01^2, C2 = 0.03^2.
torch::Tensor SsimDissimilarity(const torch::Tensor& x, const torch::Tensor& y);

// Returns 0.85 * (1 - SSIM) / 2 + 0.15 * L1, averaged over channels: (B, 1, H, W).
torch::Tensor PhotometricError(const torch::Tensor& predicted, const torch::Tensor& target);

// L_ph: reprojects each source into t with each scale's inverse depth (upsampled bilinearly to
// the full resolution), takes the per-pixel minimum of the photometric error over the sources,
// and keeps the pixels where that minimum beats the identity reprojection (auto-mask) and at
// least one source is in view. `source_valid[k]` (B) marks which samples have source k.
LossTerm PhotometricLoss(const std::vector<torch::Tensor>& inv_depths, const torch::Tensor& target,
                         const std::vector<torch::Tensor>& sources,
                         const std::vector<torch::Tensor>& tp_from_t,
                         const std::vector<torch::Tensor>& source_valid,
                         const torch::Tensor& intrinsics);

// L_s: edge-aware smoothness |d_x u| exp(-|d_x I|) + |d_y u| exp(-|d_y I|) of the mean-normalised
// inverse depth u = inv / mean(inv), at each scale's own resolution (image area-downsampled,
// person mask nearest), on pixel pairs where neither pixel is a person; scale s weighs 1 / 2^s.
LossTerm SmoothnessLoss(const std::vector<torch::Tensor>& inv_depths, const torch::Tensor& image,
                        const torch::Tensor& person);

// Returns the scale-invariant gradient of u = inv / mean(inv) per image:
// g_x = (u(j+1) - u(j)) / (|u(j+1)| + |u(j)|), g_y likewise: (B, 2, H, W), 0 on the last
// column (g_x) and row (g_y).
torch::Tensor ScaleInvariantGradient(const torch::Tensor& inv_depth);

// Where L_f takes the neighbour's scale-invariant gradient relative to the flow warp.
enum class FlowGradient {
  kAfterWarp,   // the gradient of the warped map, grad(F(d*_t')) (the paper's equation)
  kBeforeWarp,  // the gradient taken in t', then sampled at p + flow
};

// Parses the --fsc-gradient name: "after-warp" (the paper) or "before-warp"; throws
// dnd::Error otherwise.
FlowGradient FlowGradientFromName(const std::string& name);

// L_f, the flow-guided shape constraint: on M = person_t and person_tp sampled at p + flow
// (nearest) and in view, compares the scale-invariant gradient at t with that of t' warped to
// t through the flow (bilinear sampling at p + flow; `gradient` says whether the gradient is
// taken before or after that warp): |g_t - g_t'| summed over M and the two components, counted
// for the mean over M. `valid` (B) marks samples with a neighbour.
LossTerm FlowShapeLoss(const torch::Tensor& inv_depth_t, const torch::Tensor& inv_depth_tp,
                       const torch::Tensor& flow, const torch::Tensor& person_t,
                       const torch::Tensor& person_tp, const torch::Tensor& valid,
                       FlowGradient gradient = FlowGradient::kAfterWarp);

// Returns the seed of one sample's random choices in a training step: a hash (splitmix64) of
// the run's seed, the step, the sample's pack frame index and `stream` (one per kind of
// choice), so that any split of a global batch over processes draws the same for a sample.
uint64_t SampleSeed(uint64_t run_seed, int64_t step, int64_t frame, uint64_t stream);

// Returns unit surface normals (B, 3, H, W) of the back-projected depth, from the 8 neighbours
// in 4 perpendicular pairs (E,N), (W,S), (NE,NW), (SW,SE) with one winding, summed, normalised
// and oriented towards the camera (n . X <= 0). Borders replicate.
torch::Tensor SurfaceNormals(const torch::Tensor& depth, const torch::Tensor& intrinsics);

// Returns the ground pixels (B, 1, H, W): angle between the normal and `up` (B, 3, unit, camera
// frame) under `threshold_deg`.
torch::Tensor GroundMask(const torch::Tensor& normals, const torch::Tensor& up,
                         double threshold_deg);

// Parameters of the normal-guided scale constraint.
struct NormalScaleOptions {
  // Side of the square patch B below each person, in pixels (20 at 1024 wide, scaled).
  int patch_size = 5;
  // Fraction of each person's pixels sampled uniformly.
  double sample_fraction = 0.3;
  // Seed of the sampling (one generator for the batch, in sample order) ...
  uint64_t seed = 0;
  // ... or, when not empty, one seed per sample (B values): sample b draws from its own
  // generator (SampleSeed), whatever else is in the batch.
  std::vector<uint64_t> sample_seeds;
  // True (the paper): only the pixels of B that `ground` marks are contact candidates. False:
  // every non-person pixel of B is (the patch is centred on the feet, so it is mostly floor),
  // which gives a target even while the predicted normals are still too noisy to find ground.
  bool require_ground = true;
  // People cut by the image's bottom edge (their contact point is out of view): false (the
  // paper) skips them; true bounds them from above. Their feet are below the bottom row, where
  // the floor is nearer than anywhere in view in that row band, so depth on the person beyond
  // the median depth m_cut of the bottom rows' non-person (and, with require_ground, ground)
  // pixels next to the person is pulled in by max(0, D - m_cut) / D (the --nsc-cut bound of
  // `dnd train`).
  bool bound_cut_people = false;
};

// Parses the --nsc-cut name: "skip" (the paper) or "bound"; throws dnd::Error otherwise.
bool NormalScaleBoundsCutPeople(const std::string& name);

// Parses the --nsc-ground name: "normals" (require_ground) or "patch"; throws dnd::Error
// otherwise.
bool NormalScaleRequiresGround(const std::string& name);

// Returns the patch side for an image `width` pixels wide: round(20 * width / 1024) (the
// paper's 20 x 20 px at 1024 wide), at least kMinNormalScalePatchSize.
int NormalScalePatchSize(int64_t width);

// The smallest patch side NormalScalePatchSize returns (3 px at 128 wide rarely met ground).
inline constexpr int kMinNormalScalePatchSize = 5;

// How often L_n had a target: person instances seen, and those whose patch met the ground.
struct NormalScaleStats {
  int64_t people = 0;
  int64_t active_people = 0;
  // Instances cut by the bottom edge that got an upper bound (bound_cut_people).
  int64_t bounded_people = 0;
};

// L_n, the normal-guided scale constraint: for each person instance k of `instances` (uint8
// (B, 1, H, W), 0 = background), the patch B of patch_size x patch_size pixels centred on the
// instance's lowest row (rows lowest - s/2 .. lowest - s/2 + s - 1) and on that row's mean
// column, as the paper places it ("centered at the bottom of the pixel in the human
// instances"), minus person pixels; instances touching the bottom edge or with B and `ground`
// disjoint (with require_ground; without it, B holding no non-person pixel) are skipped; a
// `sample_fraction` of the instance's pixels are pulled towards m = median(depth on B and
// ground), detached, by |D - m| / D. With bound_cut_people, an instance touching the bottom
// edge instead takes the band of the last patch_size rows, columns from its bottom row's
// leftmost - 2 patch_size to rightmost + 2 patch_size, and its sampled pixels get
// max(0, D - m_cut) / D with m_cut the detached median there. Returns the sum and count over
// the sampled pixels, and adds to `stats` when given.
LossTerm NormalScaleLoss(const torch::Tensor& depth, const torch::Tensor& ground,
                         const torch::Tensor& instances, const NormalScaleOptions& options,
                         NormalScaleStats* stats = nullptr);

// Returns `(B, 1, h, w)` inverse depth upsampled bilinearly (align_corners = false) to
// height x width.
torch::Tensor UpsampleTo(const torch::Tensor& map, int64_t height, int64_t width);

}  // namespace dnd
