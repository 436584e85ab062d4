// Depth maps back-projected to coloured point clouds, and their VTK XML PolyData (.vtp) files
// for ParaView.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <vector>

#include "core/camera.h"
#include "core/image.h"

namespace dnd {

// Points in the camera frame (x right, y down, z forward along the optical axis), metres, with
// one RGB colour per point.
struct PointCloud {
  std::vector<std::array<float, 3>> points_in_cam_m;
  std::vector<std::array<uint8_t, 3>> colors;

  // Returns the number of points.
  size_t size() const { return points_in_cam_m.size(); }
};

// Returns the pixel step in x and y that keeps at most `max_points` of a width x height map
// (1 when it already fits; max_points <= 0: 1).
int PointStrideForBudget(int width, int height, int64_t max_points);

// Back-projects every `stride`-th pixel (in x and y, from the top-left one) of `depth` that has
// a value (finite z-depth > 0): pixel centre (x + 0.5, y + 0.5) through `camera` (its
// distortion undone; rescaled when the map's size differs from the camera's) to z = depth.
// Colours come from `rgb` at the same pixel (grey when `rgb` is empty or of another size).
PointCloud BackProjectDepth(const DepthMap& depth, const RgbImage& rgb, const Camera& camera,
                            int stride = 1);

// Writes `cloud` atomically as VTK XML PolyData (.vtp, binary, zlib-compressed): points, one
// vertex cell per point, and the point array "rgb" (unsigned char, 3 components).
void WritePointCloudVtp(const PointCloud& cloud, const std::filesystem::path& path);

// Reads a .vtp file back (points and "rgb" when present). Throws dnd::Error naming the file
// when it cannot be read.
PointCloud ReadPointCloudVtp(const std::filesystem::path& path);

}  // namespace dnd
