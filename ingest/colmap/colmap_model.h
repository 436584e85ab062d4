// COLMAP sparse models (cameras, images, points3D) in text and binary form, read and write.
//
// Text (COLMAP's write_model format):
//   cameras.txt   CAMERA_ID MODEL WIDTH HEIGHT PARAMS[]
//   images.txt    two lines per image: IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME, then
//                 POINTS2D[] as (X Y POINT3D_ID), POINT3D_ID -1 when untriangulated;
//                 the pose is cam_from_world.
//   points3D.txt  POINT3D_ID X Y Z R G B ERROR TRACK[] as (IMAGE_ID POINT2D_IDX)
// Binary (little-endian): cameras.bin  uint64 count, then per camera: int32 camera_id,
//   int32 model_id, uint64 width, uint64 height, double params[num_params(model)];
//   images.bin  uint64 count, then per image: int32 image_id, double qw qx qy qz tx ty tz,
//   int32 camera_id, NAME as NUL-terminated bytes, uint64 num_points2D, then per point
//   double x, double y, int64 point3D_id;
//   points3D.bin  uint64 count, then per point: uint64 point3D_id, double x y z, uint8 r g b,
//   double error, uint64 track_length, then per element int32 image_id, int32 point2D_idx.
// Pixel coordinates are COLMAP's (top-left pixel centre at (0.5, 0.5)), like core/camera.h.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/rigid3d.h"

namespace dnd {

// One keypoint of an image and the 3D point it observes (-1 when none).
struct ColmapPoint2D {
  Eigen::Vector2d xy = Eigen::Vector2d::Zero();
  int64_t point3d_id = -1;
};

// One registered image.
struct ColmapImage {
  int64_t image_id = 0;
  int64_t camera_id = 0;
  std::string name;
  Rigid3d cam_from_world;
  std::vector<ColmapPoint2D> points2d;
};

// One element of a point's track.
struct ColmapTrackElement {
  int64_t image_id = 0;
  int64_t point2d_idx = 0;
};

// One triangulated point.
struct ColmapPoint3D {
  int64_t point3d_id = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
  Eigen::Matrix<uint8_t, 3, 1> rgb = Eigen::Matrix<uint8_t, 3, 1>::Zero();
  double error = -1;
  std::vector<ColmapTrackElement> track;
};

// A whole sparse model, keyed by id.
struct ColmapModel {
  std::map<int64_t, Camera> cameras;
  std::map<int64_t, ColmapImage> images;
  std::map<int64_t, ColmapPoint3D> points3d;

  // Returns the number of track elements over all points.
  int64_t NumObservations() const;
  // Returns the image with `name`, or null.
  const ColmapImage* FindImageByName(const std::string& name) const;
  // Checks that every image's camera, every observation's point and every track's image and
  // point2D index exist and agree; throws dnd::Error naming `source` and the first problem.
  void CheckConsistency(const std::string& source) const;
};

// Reads a model folder: binary when cameras.bin, images.bin and points3D.bin exist, otherwise
// text. Throws dnd::Error naming the file (and line for text) for missing or malformed files.
ColmapModel ReadColmapModel(const std::filesystem::path& dir);
// Reads the text form; throws dnd::Error "file:line: ...".
ColmapModel ReadColmapModelText(const std::filesystem::path& dir);
// Reads the binary form; throws dnd::Error naming the file for truncated or invalid data.
ColmapModel ReadColmapModelBinary(const std::filesystem::path& dir);

// Writes the text form (cameras.txt, images.txt, points3D.txt), each file atomically, with
// round-trip precision for doubles.
void WriteColmapModelText(const ColmapModel& model, const std::filesystem::path& dir);
// Writes the binary form, each file atomically.
void WriteColmapModelBinary(const ColmapModel& model, const std::filesystem::path& dir);

// Reprojection statistics of a model.
struct ReprojectionStats {
  int64_t num_observations = 0;
  // Mean over all observations of |project(X) - x| in pixels.
  double mean_per_observation_px = 0;
  // Mean of the points' stored ERROR column (COLMAP: mean over each point's track).
  double mean_error_column_px = 0;
  // Mean over points of the recomputed per-point mean error (comparable to the ERROR column).
  double mean_per_point_px = 0;
};

// Recomputes the reprojection error of every observation with the cameras and poses.
ReprojectionStats ComputeReprojectionStats(const ColmapModel& model);

// Returns the largest angle in degrees between the viewing rays of a point's track (from the
// point to each observing camera centre); 0 for tracks shorter than 2.
double MaxTriangulationAngleDeg(const ColmapModel& model, const ColmapPoint3D& point);

// Returns the SHA-256 over a model folder's cameras, images and points3D files (binary files
// when present, else text), for the `model` reference of split.json.
std::string ColmapModelHash(const std::filesystem::path& dir);

}  // namespace dnd
