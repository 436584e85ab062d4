// Anchoring a dense depth prediction to the sparse input it was made from: the log ratio
// sparse / prediction at the sparse pixels, either as one median factor per image (`global`) or
// interpolated over the image by normalised Gaussian convolution (`local`), or by a coarse-to-
// fine series of such passes, each at half the sigma of the last and anchoring what the coarser
// ones left (`multiscale`), multiplies the prediction. `dnd predict --sparse-anchor` applies it at the split's resolution after
// upsampling; the network's own output is `none`.
#pragma once

#include <string>

#include "core/image.h"

namespace dnd {

// Options of the sparse anchoring.
struct SparseAnchorOptions {
  // none | global | local | multiscale.
  std::string mode = "local";
  // Gaussian sigma of the local interpolation (multiscale: of its first, coarsest pass) in
  // output pixels; 0 means width / 32 (8 px at 256 px, 20 px at 640 px), multiscale width / 4.
  double sigma_px = 0;
  // multiscale: the sigma is halved while it stays >= this (0: width / 128, 2 px at 256 px).
  double finest_sigma_px = 0;
  // multiscale: the weight, in sparse points, of "no further change" in every pass after the
  // first (the first pass falls back to the image's global factor with prior_points).
  double fine_prior_points = 0.1;
  // Weight, in sparse points at the pixel itself, of the image's global factor in the local
  // interpolation: where no point lies within a few sigma, the local factor falls back to the
  // global one.
  double prior_points = 0.5;

  // Throws dnd::Error naming the option for a bad value.
  void Check() const;
};

// Counts of one anchoring.
struct SparseAnchorStats {
  int64_t points = 0;          // sparse pixels with a valid prediction (the anchors)
  double global_factor = 1.0;  // exp(median log(sparse / prediction)), 1 without anchors
};

// Multiplies `depth` (metres, row-major, sparse.width x sparse.height; values <= 0 or not
// finite are left as they are) by the anchoring factor of `options`. Without a valid sparse
// pixel, or with mode none, nothing changes. Throws dnd::Error for bad options.
SparseAnchorStats AnchorDepthToSparse(const DepthMap& sparse, const SparseAnchorOptions& options,
                                      float* depth);

// Returns the name written into pred.json, e.g. "local(sigma=8 px, prior=0.5 points)",
// "multiscale(sigma=64 px halving to 2 px, prior=0.5 points, then 0.1 points)",
// "global(median)" or "none"; `width` resolves sigma_px = 0.
std::string SparseAnchorName(const SparseAnchorOptions& options, int width);

}  // namespace dnd
