// `dnd ingest kapture`: a kapture capture -> a canonical split (core/split.h).
//
// Per selected camera record: the image is undistorted to the split's PINHOLE camera (rgb
// bilinear, masks nearest) and written as rgb/<id>.png; the person mask from --masks DIR
// (<DIR>/<image path relative to records_data, extension .png>) as mask/<id>.png; ground truth
// from LiDAR or depth records as gt/<id>.tiff with gt_confidence/<id>.tiff (points per pixel
// that agree); the sparse input as sparse/<id>.tiff, projected with ProjectPointsToDepth() from
// the metric COLMAP model (built by ingest/colmap/colmap_runner.h on the written images, or
// reused with --colmap-model) or from the capture's own points3d/observations.
// Frame ids are <sensor>_<index> with the record's index in its sensor's time-ordered stream.
// Frames without a pose or with missing/empty/unreadable images are counted and skipped.
//
// Sharded runs (job arrays, e.g. Slurm): --stage all (default) does everything in one process.
// Otherwise:
//   --stage model         once: reads the capture, selects the frames, and for --sparse colmap
//                         writes rgb/<id>.png of every frame (COLMAP's input: the model is built
//                         on the undistorted images), builds or reuses the COLMAP model, finds
//                         the points to drop (seen on a person mask, short track, small
//                         triangulation angle) and writes the remaining ones as the binary model
//                         shards/static_model/. Writes the plan shards/plan.json last.
//   --stage frames --shard I/N   on many machines: the frames are the full candidate list in
//                         processing order (time order across cameras, the order of
//                         --stage all), which is independent of N; shard I takes the
//                         contiguous block of positions [I*M/N, (I+1)*M/N) of the M candidates
//                         (blocks, not index % N, so that the LiDAR sweeps shared by neighbouring
//                         frames are read once per shard). Writes each frame's rgb, mask, gt,
//                         gt_confidence and sparse files, then its done marker
//                         shards/frames/<id>.json, then the shard record
//                         shards/shard_I_of_N.json. A rerun reuses a frame whose marker belongs
//                         to the same plan and whose files all exist with the recorded sizes;
//                         anything else (no marker: a killed run; a deleted or truncated file) is
//                         redone. Skipped frames (no pose, missing or unreadable image) have no
//                         marker and are checked again.
//   --stage merge         once: reads every shard record of the plan (fails naming the missing
//                         ones), sums the counters (LiDAR/depth record counters are the union
//                         over records, as in --stage all) and writes frames.jsonl, then
//                         split.json last.
// The options of all stages must be equal (except --stage, --shard, --threads); the plan
// records them and frames/merge fail naming the options that differ.
//
// File formats (JSON, written atomically):
//   shards/plan.json      {"format": "dnd-kapture-plan-1", "plan_id": sha256 of options +
//                         candidate ids + model hashes, "options": {...} (every option but
//                         --stage, --shard, --threads), "num_candidates": M,
//                         "candidate_ids_sha256", "sparse_source", "model": {path, sha256,
//                         kind} or null, "static_model_sha256" (colmap), "model_kind",
//                         "model_points", "dynamic_points_dropped",
//                         "weak_points_dropped", "colmap_seconds", "notes": [...],
//                         "provenance": {...} of the model stage}
//   shards/frames/<id>.json  {"plan_id", "entry": ENTRY}
//   shards/shard_I_of_N.json {"format": "dnd-kapture-shard-1", "plan_id", "shard": I,
//                         "num_shards": N, "begin", "end" (positions), "frames_reused",
//                         "frames_seconds", "gt_load_seconds", "gt_project_seconds",
//                         "entries": [ENTRY...], "provenance": {...}}
//   ENTRY                 {"position", "candidate" (index in the candidate list), "status"
//                         (written | no_pose | missing_image | unreadable_image), "notes", and
//                         for written frames "frame" (the frames.jsonl record), "files"
//                         {relative path: size in bytes}, "has_mask", "mask_binary", "counters"
//                         {masks_written, masks_missing, masks_bad, with_gt,
//                         gt_points_projected, with_sparse, over_100_sparse, sparse_points},
//                         "gt_records" [[record index, status 0 loaded | 1 missing/empty |
//                         2 unreadable, points, points without pose]...]}
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "ingest/colmap/colmap_runner.h"
#include "ingest/kapture/ground_truth_source.h"
#include "ingest/kapture/kapture_reader.h"
#include "ingest/kapture/undistortion.h"
#include "util/provenance.h"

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

// Runs the ingest stage options.stage (the whole ingest for "all"); the split (all, merge) is
// written via WriteSplit with provenance.json into options.out. `provenance` is filled further
// (commands, versions, notes) and written (into the stage records for model and frames).
KaptureIngestSummary IngestKapture(const KaptureIngestOptions& options, Provenance provenance);

// Returns world_up from <input>/oracle/scene.json or <input>/../oracle/scene.json (key
// "world_up"), or nullopt when neither exists.
std::optional<Eigen::Vector3d> ReadWorldUpFromScene(const std::filesystem::path& input);

// Returns a file-name safe form of a sensor id ([A-Za-z0-9._-], others become '_').
std::string SafeSensorName(const std::string& sensor_id);

}  // namespace dnd
