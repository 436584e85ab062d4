// Colour maps for depth figures, as the paper's: jet for depth, grey where there is no value.
#pragma once

#include <array>
#include <cstdint>

#include "core/image.h"

namespace dnd {

// Returns the jet colour (RGB) of `t` in [0, 1] (clamped): dark blue, blue, cyan, yellow, red,
// dark red.
std::array<uint8_t, 3> JetColor(double t);

// Returns the error colour of `t` in [0, 1] (clamped): black, red, yellow, white.
std::array<uint8_t, 3> ErrorColor(double t);

// Colour used where a depth map has no value.
inline constexpr std::array<uint8_t, 3> kNoValueGrey = {128, 128, 128};

// Maps a depth map to colour: near = red, far = blue (the paper's figures), on the fixed range
// [min_m, max_m] so that maps of one frame are comparable; 0 / non-finite become grey.
RgbImage ColorizeDepth(const DepthMap& depth, double min_m, double max_m);

// Returns the [p_low, p_high] percentiles of the valid values of a depth map (e.g. 2 and 98),
// for a shared colour range; (0, 1) when the map has no valid value.
std::array<double, 2> DepthPercentiles(const DepthMap& depth, double p_low, double p_high);

// Maps an absolute-relative-error map |d - d*| / d* to colour on [0, max_error] (black = 0,
// hot colours = large), grey where either map has no value.
RgbImage ColorizeError(const DepthMap& prediction, const DepthMap& ground_truth, double max_error);

// Draws person-mask boundaries (mask > 0 next to mask == 0) in white onto `image`.
void OverlayMaskOutline(const InstanceMask& mask, RgbImage* image);

}  // namespace dnd
