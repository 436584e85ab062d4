#include "ingest/kapture/kapture_ingest_options.h"

#include <algorithm>
#include <cstdio>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {

void KaptureIngestOptions::Check() const {
  dnd::Check(!input.empty(), "--input is required");
  dnd::Check(!out.empty(), "--out is required");
  dnd::Check(
      gt_source == "auto" || gt_source == "lidar" || gt_source == "depth" || gt_source == "none",
      "--gt-source must be auto, lidar, depth or none, got '", gt_source, "'");
  dnd::Check(sparse == "colmap" || sparse == "kapture" || sparse == "none",
             "--sparse-source must be colmap, kapture or none, got '", sparse, "'");
  dnd::Check(sparse_points == "track" || sparse_points == "all",
             "--sparse-points must be track or all, got '", sparse_points, "'");
  dnd::Check(sparse_splat_radius_px > 0 && sparse_splat_radius_px <= 32,
             "--splat-radius must be in (0, 32]");
  dnd::Check(scale == "metric" || scale == "relative", "--scale must be metric or relative");
  dnd::Check(map_images == "all" || map_images == "train", "--map-images must be all or train");
  dnd::Check(
      matcher.empty() || matcher == "sequential" || matcher == "exhaustive" || matcher == "spatial",
      "--matcher must be sequential, exhaustive or spatial");
  dnd::Check(max_pose_gap_s > 0, "--max-pose-gap must be > 0");
  dnd::Check(min_track_length >= 2, "--min-track-length must be >= 2");
  dnd::Check(min_triangulation_angle_deg >= 0 && min_triangulation_angle_deg < 90,
             "--min-tri-angle must be in [0, 90) degrees");
  dnd::Check(max_width >= 0, "--max-width must be >= 0");
  dnd::Check(num_threads >= 1 && num_threads <= 256, "--threads must be in [1, 256]");
  dnd::Check(test_every == 0 || test_every >= 2, "--test-every must be 0 (off) or >= 2");
  dnd::Check(max_frames_per_sensor >= 0, "--frames-per-camera must be >= 0");
  if (world_up) dnd::Check(world_up->norm() > 0, "--world-up must be a non-zero vector");
  gt.Check();
  if (!colmap_model.empty()) {
    dnd::Check(sparse == "colmap", "--colmap-model needs --sparse-source colmap");
  }
  dnd::Check(stage == "all" || stage == "model" || stage == "frames" || stage == "merge",
             "--stage must be all, model, frames or merge, got '", stage, "'");
  if (stage == "frames") {
    dnd::Check(!shard.empty(), "--stage frames needs --shard I/N (e.g. 0/1)");
    ParseShardSpec(shard);
  } else {
    dnd::Check(shard.empty(), "--shard is only for --stage frames (got --stage ", stage, ")");
  }
}

std::pair<int64_t, int64_t> ParseShardSpec(const std::string& text) {
  const std::vector<std::string> parts = SplitAndTrim(text, '/');
  const std::optional<int64_t> index = parts.size() == 2 ? ParseInt64(parts[0]) : std::nullopt;
  const std::optional<int64_t> count = parts.size() == 2 ? ParseInt64(parts[1]) : std::nullopt;
  dnd::Check(index.has_value() && count.has_value(), "--shard must be I/N with integers, got '",
             text, "'");
  dnd::Check(*count >= 1 && *count <= 1'000'000, "--shard '", text, "': N must be in [1, 1000000]");
  dnd::Check(*index >= 0 && *index < *count, "--shard '", text, "': I must be in [0, ", *count - 1,
             "] (shards are numbered from 0)");
  return {*index, *count};
}

std::pair<int64_t, int64_t> ShardRange(int64_t count, int64_t index, int64_t num_shards) {
  return {index * count / num_shards, (index + 1) * count / num_shards};
}

std::string KaptureIngestSummary::ToText() const {
  std::string out;
  if (stage != "all") out += StrCat("stage:                     ", stage, "\n");
  out += StrCat("camera records:            ", records, "\n");
  out += StrCat("frames written:            ", frames_written, "\n");
  out += StrCat("skipped, no pose:          ", skipped_no_pose, "\n");
  out += StrCat("skipped, missing/empty:    ", skipped_missing_image, "\n");
  out += StrCat("skipped, unreadable image: ", skipped_unreadable_image, "\n");
  out += StrCat("masks written / missing / bad: ", masks_written, " / ", masks_missing, " / ",
                masks_bad, "\n");
  out += StrCat("frames with ground truth:  ", frames_with_gt, " (records loaded ",
                gt.records_loaded, ", missing/empty ", gt.records_missing_or_empty, ", unreadable ",
                gt.records_unreadable, ", points ", gt.points_loaded, ", points without pose ",
                gt.points_without_pose, ")\n");
  out += StrCat("frames with sparse depth:  ", frames_with_sparse,
                " (> 100 points: ", frames_over_100_sparse, ")\n");
  out += StrCat("model: ", model_kind.empty() ? "none" : model_kind, " (", model_points,
                " points; dropped: ", dynamic_points_dropped, " observed on people, ",
                weak_points_dropped, " short track or small triangulation angle)\n");
  if (frames_reused > 0) out += StrCat("frames reused (finished before): ", frames_reused, "\n");
  char timing[512];
  const int64_t processed = frames_written - frames_reused;
  std::snprintf(timing, sizeof(timing),
                "seconds: frames %.2f (%.1f frames/s, %lld frames processed), colmap %.2f, "
                "sparse %.2f\n",
                frames_seconds, frames_seconds > 0 ? processed / frames_seconds : 0.0,
                static_cast<long long>(processed), colmap_seconds, sparse_seconds);
  out += timing;
  if (gt.points_loaded > 0) {
    // CPU seconds of the worker threads: the rate the LiDAR work alone reaches on them.
    const double lidar_seconds = (gt.load_seconds + gt.project_seconds) / std::max(1, num_threads);
    std::snprintf(timing, sizeof(timing),
                  "ground truth: %.2f M points loaded+de-skewed in %.2f CPU-s (%.2f M/s per "
                  "core), %.2f M point projections in %.2f CPU-s (%.2f M/s per core); "
                  "LiDAR points (loaded+de-skewed+projected)/s on %d threads: %.2f M\n",
                  gt.points_loaded * 1e-6, gt.load_seconds,
                  gt.load_seconds > 0 ? gt.points_loaded * 1e-6 / gt.load_seconds : 0.0,
                  gt_points_projected * 1e-6, gt.project_seconds,
                  gt.project_seconds > 0 ? gt_points_projected * 1e-6 / gt.project_seconds : 0.0,
                  num_threads, lidar_seconds > 0 ? gt.points_loaded * 1e-6 / lidar_seconds : 0.0);
    out += timing;
  }
  for (const std::string& note : notes) out += "note: " + note + "\n";
  return out;
}

}  // namespace dnd
