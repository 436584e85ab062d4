// Evaluation protocols: every convention that changes the numbers, named and printed.
//
// Named protocols (ProtocolByName):
//   dnd           the suite's reading of the paper: gt range from split.json (exclusive),
//                 predictions clipped to it, no crop, Sq Rel /g, RMSE log in ln, no resizing
//                 (a size mismatch is an error)
//   dnd_paper     dnd with the definitions the paper's published numbers fit (`dnd experiment
//                 check-paper`): RMSE log as mean |log10 d - log10 g|, Sq Rel /g^2
//   monodepth2    1e-3 < g < 80 m, clipped to it, Garg crop, Sq Rel /g, bilinear resize of the
//                 raw prediction, median scaling for relative predictions
//   bts_nyu       1e-3 < g < 10 m, clipped, Eigen crop as Python slice [45:471, 41:601]
//                 (426x560), Sq Rel /g
//   kitti_devkit  g > 0 only, no clipping, no crop, Sq Rel /g^2
//   void          0.2 < g < 5 m (VOID / KBNet), no clipping, no crop, Sq Rel /g
// Every field can be overridden after choosing a protocol (the name then stays, and the
// overridden fields are printed and stored like all others).
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <limits>
#include <string>

#include "metrics/depth_metrics.h"

namespace dnd {

// The conventions of one evaluation.
struct EvalProtocol {
  // dnd | dnd_paper | monodepth2 | bts_nyu | kitti_devkit | void.
  std::string name = "dnd";
  // Ground-truth validity range in metres; NaN means "gt_valid_range_m of split.json".
  double gt_min_m = std::numeric_limits<double>::quiet_NaN();
  double gt_max_m = std::numeric_limits<double>::quiet_NaN();
  // Whether the range bounds themselves are valid (min <= g <= max instead of min < g < max).
  bool gt_bounds_inclusive = false;
  // none | gt_range: clip predictions to the ground-truth range after alignment.
  std::string clip = "gt_range";
  // What happens to NaN, inf and non-positive predictions at valid ground-truth pixels (always
  // counted): clamp (NaN, <= 0 and -inf to the lower, +inf to the upper clamp bound) | exclude
  // (pixel left out) | error (the evaluation fails naming the frame).
  std::string invalid_prediction = "clamp";
  // none | eigen_matlab (rows 45..471, cols 41..601 1-based inclusive: 427x561) | eigen_py
  // ([45:471, 41:601]: 426x560) | garg (rows 0.40810811..0.99189189 H, cols
  // 0.03594771..0.96405229 W, truncated to integers).
  std::string crop = "none";
  // over_gt: mean((d-g)^2/g) | over_gt_squared: mean((d-g)^2/g^2).
  std::string sq_rel = "over_gt";
  // What the RMSE log field reports: ln: sqrt(mean((ln d - ln g)^2)) | log10: sqrt(mean((log10 d
  // - log10 g)^2)) | abs_log10: mean(|log10 d - log10 g|).
  std::string rmse_log = "ln";
  // none (prediction size must equal ground truth) | nearest | bilinear (of the raw values).
  std::string resize = "none";
  // auto (by pred.json kind: metric none, relative_depth median, relative_inverse_depth
  // lsq_inverse) | none | median | lsq (scale and shift in depth) | lsq_inverse (scale and shift
  // in inverse depth).
  std::string alignment = "auto";
  // An image enters the F average with at least this many valid person pixels.
  int64_t min_person_pixels = 20;
  // An image enters the F+B and B averages with at least this many valid pixels.
  int64_t min_valid_pixels = 1;

  // Throws dnd::Error naming the first bad field.
  void Check() const;
};

// Returns a named protocol; throws dnd::Error listing the names for an unknown one.
EvalProtocol ProtocolByName(const std::string& name);

// Returns the comma-separated list of protocol names.
std::string ProtocolNames();

// A protocol with its ground-truth range resolved against a split.
struct ResolvedProtocol {
  EvalProtocol protocol;
  double gt_min_m = 0;
  double gt_max_m = 0;
  // "split.json", "protocol", or "protocol and split.json" (one bound from each).
  std::string gt_range_source;
  // Bounds used by invalid_prediction = clamp.
  double clamp_min_m = 0;
  double clamp_max_m = 0;
};

// Resolves NaN range bounds from `split_gt_range_m`; throws dnd::Error for an empty range.
ResolvedProtocol ResolveProtocol(const EvalProtocol& protocol,
                                 const std::array<double, 2>& split_gt_range_m);

// Returns the kernel options of a resolved protocol for an image of the given size (the crop
// depends on it; eigen crops need 640x480 and throw dnd::Error otherwise).
KernelOptions MakeKernelOptions(const ResolvedProtocol& resolved, int width, int height);

// Returns the crop rectangle of `crop` for an image of the given size.
PixelRect CropRectangle(const std::string& crop, int width, int height);

// Returns the Sq Rel variant of a protocol.
SqRelVariant SqRelVariantOf(const EvalProtocol& protocol);

// Returns the RMSE log variant of a protocol.
RmseLogVariant RmseLogVariantOf(const EvalProtocol& protocol);

// Converts a resolved protocol to JSON (every field, including the resolved range).
nlohmann::json ResolvedProtocolToJson(const ResolvedProtocol& resolved);
// Reads what ResolvedProtocolToJson wrote; throws dnd::Error naming `source`.
ResolvedProtocol ResolvedProtocolFromJson(const nlohmann::json& json, const std::string& source);

// Returns the conventions as lines of text for printing with every result.
std::string DescribeProtocol(const ResolvedProtocol& resolved);

}  // namespace dnd
