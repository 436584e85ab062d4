// Erosion and dilation of person masks, to measure how much the F metrics depend on mask
// quality (`dnd eval --mask-morph erode:R|dilate:R`).
//
// The structuring element is the (2R+1) x (2R+1) square (every pixel within Chebyshev distance
// R). Pixels outside the image are ignored: a person touching the border is not eroded there.
//   erode:R   a person pixel stays (with its instance id) when every pixel of its window is a
//             person pixel (of any instance); the others become background.
//   dilate:R  person pixels keep their id; a background pixel with a person pixel in its window
//             takes the largest instance id there.
#pragma once

#include <string>

#include "core/image.h"

namespace dnd {

// One morphological change of a mask; radius_px 0 leaves the mask as it is.
struct MaskMorphology {
  // erode | dilate
  std::string operation = "erode";
  int radius_px = 0;
};

// Parses "erode:R" or "dilate:R" (R an integer >= 0); throws dnd::Error naming `text`.
MaskMorphology ParseMaskMorphology(const std::string& text);

// Returns `mask` eroded or dilated as `morphology` says.
InstanceMask MorphMask(const InstanceMask& mask, const MaskMorphology& morphology);

}  // namespace dnd
