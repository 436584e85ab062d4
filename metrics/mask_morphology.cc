#include "metrics/mask_morphology.h"

#include <algorithm>
#include <optional>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {

namespace {

// Replaces every value by the min (or max) over the window of +-radius along x (step 1) or y
// (step width); the window is clipped to the image.
void FilterLines(std::vector<uint16_t>* values, int width, int height, int radius, bool along_x,
                 bool take_max) {
  const std::vector<uint16_t> in = *values;
  const int length = along_x ? width : height;
  const int lines = along_x ? height : width;
  for (int line = 0; line < lines; ++line) {
    for (int i = 0; i < length; ++i) {
      uint16_t best = take_max ? 0 : UINT16_MAX;
      for (int j = std::max(0, i - radius); j <= std::min(length - 1, i + radius); ++j) {
        const size_t at =
            along_x ? static_cast<size_t>(line) * width + j : static_cast<size_t>(j) * width + line;
        best = take_max ? std::max(best, in[at]) : std::min(best, in[at]);
      }
      const size_t at =
          along_x ? static_cast<size_t>(line) * width + i : static_cast<size_t>(i) * width + line;
      (*values)[at] = best;
    }
  }
}

}  // namespace

MaskMorphology ParseMaskMorphology(const std::string& text) {
  const std::vector<std::string> parts = SplitAndTrim(text, ':');
  const std::optional<int64_t> radius =
      parts.size() == 2 ? ParseInt64(parts[1]) : std::optional<int64_t>();
  Check(parts.size() == 2 && (parts[0] == "erode" || parts[0] == "dilate") && radius.has_value() &&
            *radius >= 0 && *radius <= 1000,
        "--mask-morph: '", text, "' is not erode:R or dilate:R with R in 0..1000 pixels");
  MaskMorphology morphology;
  morphology.operation = parts[0];
  morphology.radius_px = static_cast<int>(*radius);
  return morphology;
}

InstanceMask MorphMask(const InstanceMask& mask, const MaskMorphology& morphology) {
  Check(mask.channels == 1, "MorphMask: a mask has one channel, got ", mask.channels);
  const int r = morphology.radius_px;
  if (r == 0 || mask.empty()) return mask;
  InstanceMask out = mask;
  if (morphology.operation == "erode") {
    std::vector<uint16_t> person(mask.data.size());
    for (size_t i = 0; i < person.size(); ++i) person[i] = mask.data[i] > 0 ? 1 : 0;
    FilterLines(&person, mask.width, mask.height, r, true, false);
    FilterLines(&person, mask.width, mask.height, r, false, false);
    for (size_t i = 0; i < person.size(); ++i) {
      if (person[i] == 0) out.data[i] = 0;
    }
  } else {
    Check(morphology.operation == "dilate", "MorphMask: unknown operation '", morphology.operation,
          "'");
    std::vector<uint16_t> largest = mask.data;
    FilterLines(&largest, mask.width, mask.height, r, true, true);
    FilterLines(&largest, mask.width, mask.height, r, false, true);
    for (size_t i = 0; i < largest.size(); ++i) {
      if (out.data[i] == 0) out.data[i] = largest[i];
    }
  }
  return out;
}

}  // namespace dnd
