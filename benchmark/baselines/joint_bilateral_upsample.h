// Colour-guided upsampling of a low-resolution depth prediction to its RGB image's size:
// joint bilateral upsampling (Kopf, Cohen, Lischinski, Uyttendaele, SIGGRAPH 2007). `dnd
// predict` uses it when the network ran below the split's resolution.
#pragma once

#include <string>

#include "core/image.h"

namespace dnd {

// Options of the joint bilateral upsampling.
struct JointBilateralUpsampleOptions {
  // Spatial sigma in low-resolution pixels; the window reaches 2 sigma (at least 1 pixel).
  double sigma_spatial = 1.0;
  // Colour sigma in 8-bit RGB units (Euclidean distance over the 3 channels).
  double sigma_colour = 12.0;
};

// Upsamples `inverse_depth` (1/m, in_w x in_h, row-major) to rgb's size. Each output pixel is
// the average of the low-resolution samples in its window, weighted by a Gaussian of their
// distance (in low-resolution pixels, from the output pixel's position on that grid) and of the
// colour difference between the output pixel and the sample's colour (rgb area-averaged to
// in_w x in_h: what the network saw). The result, inverted into metres, goes to `depth_out`
// (rgb.width x rgb.height). Throws dnd::Error for bad sizes, options or non-positive inverse
// depth.
void JointBilateralUpsampleDepth(const float* inverse_depth, int in_w, int in_h,
                                 const RgbImage& rgb, const JointBilateralUpsampleOptions& options,
                                 float* depth_out);

// Returns the name written into pred.json, e.g.
// "joint_bilateral(sigma_spatial=1 px low-res, sigma_colour=12)".
std::string JointBilateralUpsampleName(const JointBilateralUpsampleOptions& options);

}  // namespace dnd
