// Anchoring a dense depth prediction to the sparse input it was made from: the log ratio
// sparse / prediction at the sparse pixels, either as one median factor per image (`global`) or
// interpolated over the image by normalised Gaussian convolution (`local`), or by a coarse-to-
// fine series of such passes, each at half the sigma of the last and anchoring what the coarser
// ones left (`multiscale`), multiplies the prediction. With `people`, each person instance of
// the frame's mask is first scaled by its own points alone (their mean log ratio, shrunk
// towards no change), so that a person's points set the person's depth and do not pull the
// background around it. `dnd predict --sparse-anchor` applies it at the split's resolution after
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
  // Before global / local / multiscale: multiply each person instance's pixels by
  // exp(sum_k r_k / (n + people_prior_points)) over its own n sparse points' log ratios r_k
  // (instances without a point are left as they are). Needs the frame's person mask.
  bool people = false;
  double people_prior_points = 0.25;

  // Throws dnd::Error naming the option for a bad value.
  void Check() const;
};

// Counts of one anchoring.
struct SparseAnchorStats {
  int64_t points = 0;           // sparse pixels with a valid prediction (the anchors)
  double global_factor = 1.0;   // exp(median log(sparse / prediction)), 1 without anchors
  int64_t people = 0;           // person instances in the mask (people)
  int64_t people_anchored = 0;  // of them, those with a sparse point (scaled by the people pass)
};

// Multiplies `depth` (metres, row-major, sparse.width x sparse.height; values <= 0 or not
// finite are left as they are) by the anchoring factor of `options`. Without a valid sparse
// pixel, or with mode none and no people pass, nothing changes. `person_mask` (the frame's, of
// the same size) is needed with options.people and not read otherwise. Throws dnd::Error for
// bad options or a missing or mis-sized mask.
SparseAnchorStats AnchorDepthToSparse(const DepthMap& sparse, const SparseAnchorOptions& options,
                                      float* depth, const InstanceMask* person_mask = nullptr);

// Returns the name written into pred.json, e.g. "local(sigma=8 px, prior=0.5 points)",
// "multiscale(sigma=64 px halving to 2 px, prior=0.5 points, then 0.1 points)",
// "global(median)" or "none", with "people(prior=0.25 points) + " before it for the people
// pass; `width` resolves sigma_px = 0.
std::string SparseAnchorName(const SparseAnchorOptions& options, int width);

}  // namespace dnd
