// Edits of COLMAP's SQLite database between feature extraction and matching: the known cameras
// and every image's known centre as position prior, in whichever schema the database has.
//
// Prior schemas (told apart with PRAGMA table_info):
//   image columns   COLMAP <= 3.9: images(..., prior_qw, prior_qx, prior_qy, prior_qz,
//                   prior_tx, prior_ty, prior_tz); we write cam_from_world's rotation (w, x, y,
//                   z) and the projection centre in world coordinates (metres)
//   pose_priors     COLMAP 3.10 and 3.11: pose_priors(image_id PRIMARY KEY, position BLOB,
//                   coordinate_system INTEGER [, position_covariance BLOB]); position = the
//                   centre as 3 float64 (raw, as COLMAP writes them), coordinate_system = 1
//                   (CARTESIAN), position_covariance (3.11) = 9 float64 NaN (unknown, COLMAP's
//                   default)
// Later schemas (pose_priors keyed by corr_data_id, with rigs and frames) are refused with an
// error, as is a database with neither form.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/camera.h"
#include "ingest/colmap/colmap_runner.h"

namespace dnd {

// Where a COLMAP database keeps an image's position prior.
enum class ColmapPriorSchema {
  // prior_qw..prior_tz columns of the images table (COLMAP <= 3.9).
  kImageColumns,
  // pose_priors(image_id, position, coordinate_system) (COLMAP 3.10).
  kPosePriors,
  // pose_priors(image_id, position, coordinate_system, position_covariance) (COLMAP 3.11).
  kPosePriorsWithCovariance,
};

// Returns the prior schema of the COLMAP database at `database`; throws dnd::Error naming the
// database when it cannot be opened or has no schema this driver can write.
ColmapPriorSchema DetectColmapPriorSchema(const std::filesystem::path& database);

// Returns the image ids of the database by image name.
std::map<std::string, int64_t> ReadColmapImageIds(const std::filesystem::path& database);

// In one transaction, replaces the database's cameras by `cameras` (ids 1..N, their pinhole
// part, prior_focal_length 1) and gives every image of `images` its camera id and its centre
// (and, in the image-column schema, its rotation) as prior. Throws dnd::Error when an image is
// not in the database or a statement fails; the transaction is then rolled back and the
// database left unlocked.
void WriteColmapCamerasAndPriors(const std::filesystem::path& database,
                                 const std::vector<Camera>& cameras,
                                 const std::vector<ColmapInputImage>& images);

// In one transaction, gives each named image (query images added by feature_extractor) the
// database camera with the same pinhole intrinsics, inserting one (prior_focal_length 1) when
// none matches, and deletes the cameras no image uses. Writes no pose prior.
void SetColmapImageCameras(const std::filesystem::path& database,
                           const std::map<std::string, Camera>& camera_of_image);

// The SIFT features of one image in a COLMAP database: keypoint positions (COLMAP pixel
// coordinates, the first two columns of `keypoints`) and 128-byte descriptors, row by row.
struct ColmapFeatures {
  std::vector<Eigen::Vector2d> xy;
  std::vector<uint8_t> descriptors;
};

// Reads the features of `image_id`; empty when it has none; throws dnd::Error naming the
// database for malformed blobs.
ColmapFeatures ReadColmapFeatures(const std::filesystem::path& database, int64_t image_id);

}  // namespace dnd
