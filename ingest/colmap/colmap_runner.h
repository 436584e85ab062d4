// The one place that runs COLMAP as a subprocess: a metric sparse model from images with known
// poses (feature_extractor, a matcher, point_triangulator on an input model whose ids match the
// database).
//
// Workspace layout (under `workspace`):
//   image_list.txt          the images given to feature_extractor (names relative to image_dir)
//   database.db             COLMAP's database; after extraction its cameras are replaced by the
//                           known pinhole cameras, every image gets its camera id and its known
//                           centre as position prior (prior_tx/ty/tz or the pose_priors
//                           table, whichever the COLMAP version has: see colmap_database.h)
//   input_model/            cameras.txt, images.txt (known cam_from_world, ids from the
//                           database), empty points3D.txt
//   sparse/                 point_triangulator's output (binary), the metric model
//   logs/<step>.log         stdout and stderr of every step
// Dense MVS (image_undistorter, patch_match_stereo, stereo_fusion) needs COLMAP with CUDA; it is
// not run by this build (see ColmapInfo::has_cuda and the notes of ColmapRunResult).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/rigid3d.h"

namespace dnd {

// What the COLMAP found on the system is.
struct ColmapInfo {
  std::string binary;
  // E.g. "3.8" (from `colmap -h`).
  std::string version;
  // The full first two lines of `colmap -h`.
  std::string banner;
  bool has_cuda = false;
};

// Runs `binary -h` and parses its banner; throws dnd::Error when COLMAP cannot be run.
ColmapInfo ProbeColmap(const std::string& binary);

// Options of BuildMetricModel().
struct ColmapRunnerOptions {
  std::string binary = "colmap";
  // sequential | exhaustive | spatial.
  std::string matcher = "sequential";
  int max_num_features = 2048;
  // SiftExtraction.max_image_size (longer side), 0 = COLMAP's default.
  int max_image_size = 0;
  // SiftExtraction.first_octave: -1 (COLMAP's default) upsamples the image twice first; 0 (ours) is
  // about 3x faster and finds fewer small-scale features.
  int first_octave = 0;
  int sequential_overlap = 5;
  int spatial_max_neighbors = 20;
  // Spatial matching: ignore z (only when the world's up axis is z).
  bool spatial_ignore_z = false;
  int num_threads = 2;
  // Reprint COLMAP's output live instead of keeping it in the logs only.
  bool verbose = false;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// One image given to COLMAP.
struct ColmapInputImage {
  // File name relative to the image folder (COLMAP's image name).
  std::string name;
  // Index into the camera list.
  int camera_index = 0;
  Rigid3d cam_from_world;
};

// What BuildMetricModel() did.
struct ColmapRunResult {
  std::filesystem::path model_dir;
  ColmapInfo info;
  // Every command line run, in order.
  std::vector<std::string> command_lines;
  // Remarks for provenance ("SfM only: COLMAP has no CUDA", ...).
  std::vector<std::string> notes;
  double seconds = 0;
  int64_t num_points = 0;
  int64_t num_images = 0;
};

// Builds a metric sparse model: the cameras must be pinhole (PINHOLE or SIMPLE_PINHOLE) and the
// images already undistorted. Throws dnd::Error with COLMAP's last log lines when a step fails.
ColmapRunResult BuildMetricModel(const std::filesystem::path& image_dir,
                                 const std::vector<Camera>& cameras,
                                 const std::vector<ColmapInputImage>& images,
                                 const std::filesystem::path& workspace,
                                 const ColmapRunnerOptions& options);

// Runs one COLMAP command (`args` after the binary), logging to `log_path`; appends the command
// line to `command_lines`. Throws dnd::Error with the log's last lines on a non-zero exit.
void RunColmapStep(const std::string& binary, const std::vector<std::string>& args,
                   const std::filesystem::path& log_path, bool verbose,
                   std::vector<std::string>* command_lines);

}  // namespace dnd
