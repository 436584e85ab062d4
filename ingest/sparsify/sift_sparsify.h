// Sparse depth at SIFT keypoints, mimicking the point pattern of an SfM model (TUM RGB-D, NYUv2).
//
// OpenCV SIFT finds keypoints on the grey image; they are ordered by response (descending),
// then row, then column, and the strongest `max_keypoints` distinct pixels are kept, so the
// result does not depend on OpenCV's internal order. For each keypoint the nearest valid depth
// pixel within `search_radius_px` of the keypoint (distance from the keypoint's sub-pixel
// position to the pixel centre; ties by row, then column) gives the sample, and the sample is
// written at that valid pixel's own location: a neighbour's depth is never copied onto the
// keypoint's pixel, since keypoints cluster on depth edges. Keypoints with no valid pixel in
// reach are skipped and counted.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "core/image.h"

namespace dnd {

// Options of SparsifyAtSiftKeypoints().
struct SiftSparsifyOptions {
  // Most keypoints (distinct samples) per image.
  int max_keypoints = 200;
  // Largest distance in pixels from a keypoint to the valid depth pixel it takes.
  double search_radius_px = 2.0;
  // OpenCV SIFT parameters (OpenCV's defaults).
  double contrast_threshold = 0.04;
  double edge_threshold = 10.0;
  // Keypoints whose sample pixel lies on a person (mask > 0) are dropped when a mask is given.
  bool drop_on_person = false;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// What SparsifyAtSiftKeypoints() did.
struct SiftSparsifyStats {
  // Keypoints SIFT detected (before the limit).
  int64_t num_detected = 0;
  // Keypoints considered (strongest distinct pixels, at most max_keypoints).
  int64_t num_keypoints = 0;
  // Keypoints with no valid depth pixel within the radius.
  int64_t num_no_depth = 0;
  // Keypoints whose sample fell on a person (drop_on_person).
  int64_t num_on_person = 0;
  // Keypoints whose sample pixel another keypoint had already taken.
  int64_t num_duplicate = 0;
  // Valid pixels of the output.
  int64_t num_written = 0;
};

// A keypoint position in COLMAP pixel coordinates (top-left pixel centre at (0.5, 0.5)).
struct KeypointPosition {
  double x = 0;
  double y = 0;
  double response = 0;
};

// Detects SIFT keypoints on `rgb` and returns them in the deterministic order described above,
// one per pixel, at most `max_keypoints` (0 = all).
std::vector<KeypointPosition> DetectSiftKeypoints(const RgbImage& rgb,
                                                  const SiftSparsifyOptions& options);

// Returns a depth map of `depth`'s size that holds depth's value at the valid pixels nearest to
// the keypoints and 0 elsewhere. `person_mask` may be null.
DepthMap SampleDepthAtKeypoints(const std::vector<KeypointPosition>& keypoints,
                                const DepthMap& depth, const InstanceMask* person_mask,
                                const SiftSparsifyOptions& options,
                                SiftSparsifyStats* stats = nullptr);

// DetectSiftKeypoints() followed by SampleDepthAtKeypoints(); `rgb` and `depth` must have the
// same size (throws dnd::Error otherwise).
DepthMap SparsifyAtSiftKeypoints(const RgbImage& rgb, const DepthMap& depth,
                                 const InstanceMask* person_mask,
                                 const SiftSparsifyOptions& options,
                                 SiftSparsifyStats* stats = nullptr);

}  // namespace dnd
