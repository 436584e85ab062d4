// Resampling of raw images into the split's pinhole camera, and person-mask handling.
//
// The target camera is the raw camera's pinhole part (same focal lengths, principal point and
// size), optionally scaled to a smaller width. Colour is sampled bilinearly, masks with the
// nearest neighbour so that instance ids are never blended.
#pragma once

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>

#include "core/camera.h"
#include "core/image.h"

namespace dnd {

// Returns the pinhole camera the split's files use for a raw camera: its pinhole part, scaled
// to `max_width` (keeping the aspect ratio) when the raw image is wider; 0 = no scaling.
Camera TargetPinholeCamera(const Camera& raw, int max_width);

// Maps target pixels to raw pixels once per camera pair and resamples images.
class Undistorter {
 public:
  // Precomputes the maps from `target` (pinhole) pixels to `raw` pixels.
  Undistorter(const Camera& raw, const Camera& target);

  // Returns true when raw and target are the same pinhole camera (no resampling).
  bool identity() const { return identity_; }
  // Resamples colour bilinearly; throws dnd::Error when the image is not the raw camera's size.
  RgbImage Rgb(const RgbImage& raw, const std::string& source) const;
  // Resamples a mask with the nearest neighbour; throws dnd::Error on a size mismatch.
  InstanceMask Mask(const InstanceMask& raw, const std::string& source) const;
  // Resamples a z-depth map with the nearest neighbour (the target shares the raw camera's
  // pose, so z is unchanged); throws dnd::Error on a size mismatch.
  DepthMap Depth(const DepthMap& raw, const std::string& source) const;

 private:
  Camera raw_;
  Camera target_;
  bool identity_ = false;
  cv::Mat map_x_, map_y_;
};

// How --masks files are interpreted.
enum class MaskMode { kAuto, kInstance, kBinary };

// Parses "auto", "instance" or "binary"; throws dnd::Error otherwise.
MaskMode MaskModeFromName(const std::string& name);

// Reads a person mask (16-bit or 8-bit PNG, 0 = background). In kBinary mode, and in kAuto
// mode when every person pixel has the same value, the mask is binary and is split into
// 8-connected components (1..N); `was_binary` (may be null) says which happened. Throws
// dnd::Error naming the file when it is missing, unreadable, or not `width` x `height`.
InstanceMask ReadPersonMask(const std::filesystem::path& path, int width, int height, MaskMode mode,
                            bool* was_binary);

// Crowd statistics of a mask: person pixels / all pixels, and the number of distinct instances.
struct CrowdStats {
  double crowd_density = 0;
  int64_t num_people = 0;
};

// Computes CrowdStats of a mask.
CrowdStats ComputeCrowdStats(const InstanceMask& mask);

}  // namespace dnd
