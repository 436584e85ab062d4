// `dnd ingest tum`: a TUM RGB-D sequence folder (rgb.txt, depth.txt, groundtruth.txt, rgb/,
// depth/) to a canonical split.
//
// Each rgb frame is associated one to one with a depth frame (associate.py, max difference
// 0.02 s, optional offset added to depth times); its pose is groundtruth's world_from_cam
// interpolated at the rgb time (centre linearly, rotation by shortest-arc slerp, between rows
// at most max_pose_gap apart) and stored inverted as cam_from_world. The camera is the
// published fr1/fr2/fr3 calibration chosen by the sequence name (fr1 and fr2 images are
// undistorted to PINHOLE: colour bilinearly, depth and masks nearest-neighbour), or a camera
// file. Ground truth is the Kinect depth (PNG / 5000); the sparse input is that depth at no
// more than 200 SIFT keypoints. Partitions come from a list file of sequence names. Expected
// partial failures (missing files, no pose, no depth match) are counted, not thrown.
//
// Partition list format (ingest/tum/lists/tum_walking_split.txt): one "sequence partition" per
// line (partition: train or test); '#' starts a comment; sequence names are compared without
// a leading "rgbd_dataset_".
//
// Camera file format (the generator's calibration.json): a JSON object holding a `camera`
// object {model, width, height, params} (or those fields at top level), params in COLMAP's
// pixel convention unless `pixel_convention` is "opencv" (then cx, cy get + 0.5); optional
// "depth_factor" (PNG values per metre, default 5000). A camera with distortion (OPENCV, ...)
// is undistorted to its PINHOLE part like fr1 / fr2.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "core/camera.h"
#include "core/split.h"
#include "ingest/sparsify/sift_sparsify.h"

namespace dnd {

// Options of IngestTum().
struct TumIngestOptions {
  std::filesystem::path input_dir;
  std::filesystem::path out_dir;
  // Camera file instead of the published calibration ("" = published).
  std::filesystem::path camera_file;
  // Folder of 16-bit instance PNGs named after the rgb.txt paths, or a COCO instance JSON file
  // (ingest/masks/coco_masks.h; "" = no masks).
  std::filesystem::path masks_dir;
  // What made the masks (split.json mask_source); "" = "oracle" when the masks path has an
  // "oracle" component, else "external" (as `dnd ingest kapture`).
  std::string mask_source;
  // Partition list file ("" = the repository's list, see DefaultTumPartitionList()).
  std::filesystem::path partition_list;
  // "train" or "test" for every frame, overriding the list ("" = from the list).
  std::string partition;
  // Sequence name ("" = the input folder's name).
  std::string sequence;
  int64_t max_difference_ns = 20'000'000;
  int64_t offset_ns = 0;
  // Largest gap between the groundtruth rows a pose is interpolated between.
  int64_t max_pose_gap_ns = 100'000'000;
  // split.json max_neighbor_dt_ns.
  int64_t max_neighbor_dt_ns = 100'000'000;
  // Keep every k-th associated frame (1 = all).
  int64_t frame_step = 1;
  // Stop after this many written frames (0 = all).
  int64_t max_frames = 0;
  // Replace an existing split in out_dir.
  bool overwrite = false;
  SiftSparsifyOptions sift;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Counts printed by `dnd ingest tum`.
struct TumIngestSummary {
  int64_t rgb_entries = 0;
  int64_t depth_entries = 0;
  int64_t pose_entries = 0;
  // groundtruth.txt rows that repeated a timestamp (dropped).
  int64_t pose_duplicates = 0;
  int64_t associated = 0;
  int64_t skipped_by_step = 0;
  int64_t skipped_no_depth_match = 0;
  int64_t skipped_missing_rgb = 0;
  int64_t skipped_missing_depth = 0;
  int64_t skipped_no_pose = 0;
  int64_t frames_without_mask = 0;
  int64_t frames_written = 0;
  int64_t sparse_points = 0;
  int64_t keypoints_without_depth = 0;
  std::string camera_source;
  std::string partition;
};

// Returns the repository's TUM walking partition list (ingest/tum/lists/tum_walking_split.txt
// under the source tree the binary was built from).
std::filesystem::path DefaultTumPartitionList();

// Returns the partition of `sequence` in a partition list file; throws dnd::Error naming the
// file when the sequence is not listed or a line is malformed.
Partition TumPartitionFromList(const std::filesystem::path& list, const std::string& sequence);

// A camera file's contents.
struct TumCameraFile {
  Camera camera;
  double depth_factor = 5000.0;
};

// Reads a camera file (format above); throws dnd::Error naming the file.
TumCameraFile ReadTumCameraFile(const std::filesystem::path& path);

// Ingests one sequence; throws dnd::Error on bad input that makes the whole sequence unusable.
TumIngestSummary IngestTum(const TumIngestOptions& options);

}  // namespace dnd
