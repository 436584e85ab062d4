// The options and the summary of `dnd ingest kapture` (ingest/kapture/kapture_ingest.h runs it).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "ingest/colmap/colmap_runner.h"
#include "ingest/kapture/ground_truth_source.h"
#include "ingest/kapture/kapture_reader.h"
#include "ingest/kapture/undistortion.h"

namespace dnd {

// Options of IngestKapture() (the command-line flags of `dnd ingest kapture`).
struct KaptureIngestOptions {
  std::filesystem::path input;
  std::filesystem::path out;
  std::filesystem::path masks;
  std::string dataset;
  // Camera sensor ids to use; empty = every camera with records.
  std::vector<std::string> sensors;
  TimestampUnit timestamp_unit = TimestampUnit::kMicroseconds;
  std::optional<Eigen::Vector3d> world_up;
  // Largest gap between trajectory rows that is interpolated.
  double max_pose_gap_s = 0.25;
  // auto (lidar when records_lidar exists, else depth when records_depth exists) | lidar |
  // depth | none.
  std::string gt_source = "auto";
  GroundTruthSourceOptions gt;
  MaskMode mask_mode = MaskMode::kAuto;
  // "" = derived from --masks ("oracle" when the path has an "oracle" component, else
  // "external").
  std::string mask_source;
  // Largest width of the written images (0 = raw size).
  int max_width = 0;
  // colmap | kapture (points3d + observations of the capture) | none.
  std::string sparse = "colmap";
  // track (points observed in the image) | all (every point, z-buffer and splat).
  std::string sparse_points = "track";
  double sparse_splat_radius_px = 2.0;
  // Drop model points that any image observes on a person mask (moving people triangulate
  // into wrong 3D points with fixed poses); points on this image's mask are always dropped.
  bool drop_dynamic_points = true;
  // COLMAP points with shorter tracks or a smaller largest triangulation angle are dropped
  // (forward motion triangulates far points with tiny angles and large depth errors).
  int min_track_length = 3;
  double min_triangulation_angle_deg = 2.0;
  // metric | relative (for captures whose poses are not in metres, e.g. maupertuis).
  std::string scale = "metric";
  std::filesystem::path colmap_model;
  // all | train: which images build the COLMAP model.
  std::string map_images = "all";
  // "" = sequential when frames have timestamps, else exhaustive (<= 60 images) or spatial.
  std::string matcher;
  ColmapRunnerOptions colmap;
  // Partition: list file of frame ids or image paths, sensor ids, or a raw time range.
  std::filesystem::path test_list;
  std::vector<std::string> test_sequences;
  std::optional<std::pair<int64_t, int64_t>> test_time_range;
  // Every N-th distinct image time is test (times k with k % N == N / 2, all cameras of that
  // time together; 0: not used): queries inside the mapped walk, map images on both sides.
  int test_every = 0;
  int num_threads = 2;
  // Keep only the first N frames of each sensor (0 = all), for quick runs.
  int64_t max_frames_per_sensor = 0;
  // all | model | frames | merge (see the file comment).
  std::string stage = "all";
  // "I/N" for --stage frames (shard I of N, 0 <= I < N); empty otherwise.
  std::string shard;

  // Throws dnd::Error when an option is out of range or inconsistent.
  void Check() const;
};

// Parses a shard "I/N" (0 <= I < N, N >= 1); throws dnd::Error naming the text otherwise.
std::pair<int64_t, int64_t> ParseShardSpec(const std::string& text);

// Returns the first position and one past the last of shard `index` of `num_shards` over
// `count` candidates: [index * count / num_shards, (index + 1) * count / num_shards).
std::pair<int64_t, int64_t> ShardRange(int64_t count, int64_t index, int64_t num_shards);

// What IngestKapture() did; printed by the command and stored in split.json ("ingest_summary").
struct KaptureIngestSummary {
  int64_t records = 0;
  int64_t frames_written = 0;
  int64_t skipped_no_pose = 0;
  int64_t skipped_missing_image = 0;
  int64_t skipped_unreadable_image = 0;
  int64_t masks_written = 0;
  int64_t masks_missing = 0;
  int64_t masks_bad = 0;
  int64_t frames_with_gt = 0;
  int64_t frames_with_sparse = 0;
  int64_t frames_over_100_sparse = 0;
  GroundTruthSourceStats gt;
  int64_t gt_points_projected = 0;
  int64_t sparse_points_total = 0;
  int64_t model_points = 0;
  int64_t dynamic_points_dropped = 0;
  int64_t weak_points_dropped = 0;
  // --stage frames: frames whose finished outputs were reused (not redone).
  int64_t frames_reused = 0;
  double frames_seconds = 0;
  double colmap_seconds = 0;
  double sparse_seconds = 0;
  std::string model_kind;
  // The stage that ran (all, model, frames I/N, merge).
  std::string stage = "all";
  int num_threads = 1;
  std::vector<std::string> notes;

  // Returns the summary as human-readable lines.
  std::string ToText() const;
};

}  // namespace dnd
