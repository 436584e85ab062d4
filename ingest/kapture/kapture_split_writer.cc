#include "ingest/kapture/kapture_split_writer.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>

#include "util/string_util.h"

namespace dnd::kapture {

namespace fs = std::filesystem;
using nlohmann::json;

void WriteIngestSplit(const IngestContext& ctx, const std::vector<FrameRecord>& frames,
                      const SplitFacts& facts, const KaptureIngestSummary& summary,
                      Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  SplitInfo info;
  if (facts.reference) info.model = *facts.reference;
  info.dataset = options.dataset.empty()
                     ? fs::absolute(options.input).lexically_normal().filename().string()
                     : options.dataset;
  if (info.dataset.empty() || info.dataset == "kapture") {
    info.dataset = fs::absolute(options.input).lexically_normal().parent_path().filename().string();
  }
  if (options.world_up) info.world_up = options.world_up->normalized();
  info.camera_model = "PINHOLE";
  info.sparse_source = facts.sparse_source;
  info.sparse_scale = options.scale;
  info.pose_source = "known";
  const bool any_mask = facts.any_binary || facts.any_instance;
  info.mask_kind = !any_mask ? "none" : (facts.any_instance ? "instance" : "binary_components");
  info.mask_source = any_mask ? ctx.mask_source : "none";
  info.gt_valid_range_m = {ctx.gt_options.projection.min_depth_m,
                           ctx.gt_options.projection.max_depth_m};
  if (facts.sparse_source != "none") info.encodings["sparse"] = ctx.encoding;
  if (summary.frames_with_gt > 0) {
    info.encodings["gt"] = ctx.encoding;
    info.encodings["gt_confidence"] = ctx.encoding;
  }
  if (ctx.timed) {
    // 1.5 x the median time between consecutive records of a sensor.
    std::vector<int64_t> gaps;
    std::map<std::string, int64_t> last;
    for (const FrameRecord& frame : frames) {
      const auto it = last.find(frame.sensor_id);
      if (it != last.end()) gaps.push_back(*frame.timestamp_ns - it->second);
      last[frame.sensor_id] = *frame.timestamp_ns;
    }
    if (!gaps.empty()) {
      std::nth_element(gaps.begin(), gaps.begin() + gaps.size() / 2, gaps.end());
      info.max_neighbor_dt_ns = gaps[gaps.size() / 2] * 3 / 2;
    }
  }
  info.extra["timestamp_unit"] = TimestampUnitName(ctx.unit);
  info.extra["gt_source"] = ctx.gt_source;
  if (ctx.gt_options.kind == GroundTruthKind::kLidar)
    info.extra["lidar_window_s"] = ctx.gt_options.window_s;
  info.extra["sparse_points"] = options.sparse_points;
  info.extra["source_capture"] = fs::absolute(options.input).lexically_normal().string();
  json counts = {{"records", summary.records},
                 {"frames_written", summary.frames_written},
                 {"skipped_no_pose", summary.skipped_no_pose},
                 {"skipped_missing_image", summary.skipped_missing_image},
                 {"skipped_unreadable_image", summary.skipped_unreadable_image},
                 {"masks_missing", summary.masks_missing},
                 {"masks_bad", summary.masks_bad},
                 {"gt_records_missing_or_empty", summary.gt.records_missing_or_empty},
                 {"gt_records_unreadable", summary.gt.records_unreadable},
                 {"frames_with_gt", summary.frames_with_gt},
                 {"frames_with_sparse", summary.frames_with_sparse},
                 {"frames_over_100_sparse", summary.frames_over_100_sparse},
                 {"model_points", summary.model_points},
                 {"dynamic_points_dropped", summary.dynamic_points_dropped},
                 {"weak_points_dropped", summary.weak_points_dropped}};
  info.extra["ingest_summary"] = counts;
  for (const std::string& note : summary.notes) provenance.notes.push_back(note);
  provenance.AddInputFile("sensors.txt", options.input / "sensors" / "sensors.txt");
  if (fs::exists(options.input / "sensors" / "trajectories.txt")) {
    provenance.AddInputFile("trajectories.txt", options.input / "sensors" / "trajectories.txt");
  }
  if (fs::exists(options.input / "sensors" / "records_camera.txt")) {
    provenance.AddInputFile("records_camera.txt", options.input / "sensors" / "records_camera.txt");
  }
  info.provenance = json::parse(provenance.ToJson());
  provenance.WriteToDirectory(options.out);
  WriteSplit(options.out, info, frames);
}

}  // namespace dnd::kapture
