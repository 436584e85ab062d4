// NYU Depth v2 raw dumps: file names, the Kinect depth PGM, disparity to metres, and the
// registration of the depth camera into the colour camera (NYU toolbox calibration).
//
// Raw dump scene folders hold r-<timestamp>-<frame>.ppm (8-bit colour), d-<timestamp>-<frame>.pgm
// (raw depth) and a-<...>.dump (accelerometer, ignored); <timestamp> is decimal seconds.
//
// Depth PGM: header "P5 W H 65535", but the 16-bit samples are LITTLE-endian (the toolbox
// calls swapbytes after imread), i.e. byte-swapped against the PGM specification. Values are
// raw 11-bit disparity: depth_m = 351.3 / (1092.5 - raw); raw >= 2047 is invalid; depths <= 0
// or > 10 m are invalid (the toolbox clamps them to 10 m instead; we drop them).
//
// Registration (as the toolbox's project_depth_map.m, in COLMAP's pixel convention): each
// depth pixel centre is undistorted with the depth camera's calibration (k1 k2 p1 p2 k3),
// lifted to 3D at its depth, moved into the colour camera by rgb_from_depth, and projected
// with the colour camera's PINHOLE intrinsics (the colour image is undistorted with the colour
// distortion); nearest depth wins per colour pixel. The stored depth is the z in the colour
// camera (the toolbox stores the depth camera's z, which differs by < 1 %).
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/image.h"
#include "core/rigid3d.h"

namespace dnd {

// A parsed raw dump file name.
struct NyuRawFileName {
  // 'r' (colour), 'd' (depth) or 'a' (accelerometer).
  char kind = 0;
  int64_t timestamp_ns = 0;
  // The frame counter after the timestamp.
  int64_t counter = 0;
};

// Parses "r-1294439283.377657-2381571548.ppm" etc.; nullopt for other names.
std::optional<NyuRawFileName> ParseNyuRawFileName(const std::string& file_name);

// Reads a PGM (P5) file with 8- or 16-bit samples; 16-bit samples are read little-endian when
// `little_endian` (NYU dumps), big-endian (the PGM specification) otherwise. Throws dnd::Error
// naming the file for a bad header or truncated data.
Image<uint16_t> ReadPgm16(const std::filesystem::path& path, bool little_endian);

// Raw-disparity constants of the NYU toolbox (depth_rel2depth_abs.m / camera_params.m).
inline constexpr double kNyuDepthParam1 = 351.3;
inline constexpr double kNyuDepthParam2 = 1092.5;
inline constexpr uint16_t kNyuInvalidDisparity = 2047;
inline constexpr double kNyuMaxDepthM = 10.0;

// Converts raw disparity to metres (0 = invalid) as described above.
DepthMap NyuDisparityToDepth(const Image<uint16_t>& raw);

// Reads a raw depth PGM and converts it (ReadPgm16 little-endian + NyuDisparityToDepth). Throws
// dnd::Error naming the file when any sample exceeds 2047 (a byte-order mistake).
DepthMap ReadNyuRawDepth(const std::filesystem::path& path);

// The NYU toolbox calibration (camera_params.m), converted to COLMAP's conventions.
struct NyuCalibration {
  // FULL_OPENCV (k1 k2 p1 p2 k3, k4..k6 = 0), principal points from 1-based MATLAB pixels.
  Camera depth_camera;
  Camera rgb_camera_distorted;
  // The PINHOLE part of the colour camera: the camera of undistorted colour and registered depth.
  Camera rgb_camera;
  // Maps points in the depth camera frame to the colour camera frame.
  Rigid3d rgb_from_depth;
};

// Returns the toolbox calibration for 640x480 images.
NyuCalibration NyuToolboxCalibration();

// Registers depth (in the depth camera, metres) into the undistorted colour camera; see above.
class NyuDepthRegistration {
 public:
  explicit NyuDepthRegistration(const NyuCalibration& calibration);
  // Returns depth per colour pixel (0 = none), of the colour camera's size.
  DepthMap Register(const DepthMap& depth_in_depth_camera) const;
  // Returns the colour image undistorted to rgb_camera (bilinear).
  RgbImage UndistortRgb(const RgbImage& rgb) const;
  const NyuCalibration& calibration() const { return calibration_; }

 private:
  NyuCalibration calibration_;
  // Undistorted normalised rays (x/z, y/z) of every depth pixel centre.
  std::vector<Eigen::Vector2d> rays_;
  // Colour undistortion maps (OpenCV remap, CV_32FC1).
  std::vector<float> map_x_, map_y_;
};

}  // namespace dnd
