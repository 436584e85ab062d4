#include "ingest/kapture/kapture_shard_records.h"

#include <vector>

#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd::kapture {

namespace fs = std::filesystem;
using nlohmann::json;

fs::path ShardsDir(const fs::path& out) { return out / "shards"; }
fs::path PlanPath(const fs::path& out) { return ShardsDir(out) / "plan.json"; }
fs::path StaticModelDir(const fs::path& out) { return ShardsDir(out) / "static_model"; }
fs::path MarkerPath(const fs::path& out, const std::string& id) {
  return ShardsDir(out) / "frames" / (id + ".json");
}
fs::path ShardRecordPath(const fs::path& out, int64_t index, int64_t count) {
  return ShardsDir(out) / StrCat("shard_", index, "_of_", count, ".json");
}

json ReadJsonFile(const fs::path& path) {
  try {
    return json::parse(ReadFileToString(path));
  } catch (const json::exception& error) {
    Fail(path.string(), ": invalid JSON: ", error.what());
  }
}

std::string CandidateIdsHash(const IngestContext& ctx) {
  Sha256 hash;
  for (const Candidate& c : ctx.candidates) {
    hash.Update(c.id.data(), c.id.size());
    hash.Update("\n", 1);
    hash.Update(c.record->path.data(), c.record->path.size());
    hash.Update("\n", 1);
  }
  return hash.HexDigest();
}


// The options that change outputs (all but --stage, --shard, --threads), for the plan.
json OptionsFingerprint(const KaptureIngestOptions& o) {
  json j;
  j["input"] = fs::absolute(o.input).lexically_normal().string();
  j["masks"] = o.masks.empty() ? "" : fs::absolute(o.masks).lexically_normal().string();
  j["dataset"] = o.dataset;
  j["sensors"] = o.sensors;
  j["timestamp_unit"] = TimestampUnitName(o.timestamp_unit);
  j["world_up"] =
      o.world_up ? json::array({o.world_up->x(), o.world_up->y(), o.world_up->z()}) : json(nullptr);
  j["max_pose_gap_s"] = o.max_pose_gap_s;
  j["gt_source"] = o.gt_source;
  j["lidar_window_s"] = o.gt.window_s;
  j["lidar_sensors"] = o.gt.sensors;
  j["gt_cache_records"] = o.gt.cache_records;
  j["gt_min_depth_m"] = o.gt.projection.min_depth_m;
  j["gt_max_depth_m"] = o.gt.projection.max_depth_m;
  j["gt_zbuffer_radius_px"] = o.gt.projection.zbuffer_radius_px;
  j["gt_occlusion_tolerance"] = o.gt.projection.occlusion_tolerance;
  j["gt_occlusion_radius_px"] = o.gt.projection.occlusion_radius_px;
  j["gt_occlusion_cell_px"] = o.gt.projection.occlusion_cell_px;
  j["gt_occlusion"] = o.gt.projection.occlusion;
  j["gt_edge_angle_deg"] = o.gt.mesh.min_edge_angle_deg;
  j["gt_near_window_s"] = o.gt.projection.near_window_s;
  j["depth_window_s"] = o.gt.depth_window_s;
  j["depth_time"] = DepthTimeModeName(o.gt.depth_time);
  j["depth_time_margin"] = o.gt.projection.time_blend_margin;
  j["gt_skirt_fraction"] = o.gt.projection.skirt_fraction;
  j["gt_edge_points"] = o.gt.projection.edge_min_points;
  j["gt_edge_radius_px"] = o.gt.projection.edge_radius_px;
  j["gt_edge_jump"] = o.gt.projection.edge_jump;
  j["gt_person"] = !o.gt.projection.person.enabled ? "none"
                   : o.gt.projection.person.fill  ? "cluster+fill"
                                                  : "cluster";
  j["gt_person_max_width_m"] = o.gt.projection.person.max_width_m;
  j["gt_person_max_height_m"] = o.gt.projection.person.max_height_m;
  j["mask_mode"] = static_cast<int>(o.mask_mode);
  j["mask_source"] = o.mask_source;
  j["max_width"] = o.max_width;
  j["sparse"] = o.sparse;
  j["sparse_points"] = o.sparse_points;
  j["sparse_splat_radius_px"] = o.sparse_splat_radius_px;
  j["drop_dynamic_points"] = o.drop_dynamic_points;
  j["min_track_length"] = o.min_track_length;
  j["min_triangulation_angle_deg"] = o.min_triangulation_angle_deg;
  j["scale"] = o.scale;
  j["colmap_model"] =
      o.colmap_model.empty() ? "" : fs::absolute(o.colmap_model).lexically_normal().string();
  j["map_images"] = o.map_images;
  j["matcher"] = o.matcher;
  j["colmap_binary"] = o.colmap.binary;
  j["colmap_max_num_features"] = o.colmap.max_num_features;
  j["colmap_max_image_size"] = o.colmap.max_image_size;
  j["colmap_first_octave"] = o.colmap.first_octave;
  j["colmap_sequential_overlap"] = o.colmap.sequential_overlap;
  j["colmap_spatial_max_neighbors"] = o.colmap.spatial_max_neighbors;
  j["test_list"] = o.test_list.empty() ? "" : fs::absolute(o.test_list).lexically_normal().string();
  j["test_sequences"] = o.test_sequences;
  j["test_time_range"] = o.test_time_range
                             ? json::array({o.test_time_range->first, o.test_time_range->second})
                             : json(nullptr);
  j["test_every"] = o.test_every;
  j["max_frames_per_sensor"] = o.max_frames_per_sensor;
  return j;
}

// Reads shards/plan.json and checks that it was made with the same options and capture.
json ReadPlan(const IngestContext& ctx) {
  const fs::path path = PlanPath(ctx.options.out);
  Check(fs::exists(path), path.string(), " is missing: run --stage model first (with the same ",
        "options) before --stage ", ctx.options.stage);
  const json plan = ReadJsonFile(path);
  try {
    Check(plan.at("format").get<std::string>() == "dnd-kapture-plan-1", path.string(),
          ": unknown format '", plan.at("format").get<std::string>(), "'");
    const json expected = OptionsFingerprint(ctx.options);
    const json& recorded = plan.at("options");
    std::vector<std::string> differing;
    for (const auto& [key, value] : expected.items()) {
      if (!recorded.contains(key) || recorded.at(key) != value) {
        differing.push_back(StrCat(
            key, " (model stage: ", recorded.contains(key) ? recorded.at(key).dump() : "absent",
            ", now: ", value.dump(), ")"));
      }
    }
    Check(differing.empty(), path.string(), ": --stage ", ctx.options.stage,
          " must use the options of --stage model; these differ: ", Join(differing, "; "));
    Check(plan.at("num_candidates").get<int64_t>() == static_cast<int64_t>(ctx.candidates.size()) &&
              plan.at("candidate_ids_sha256").get<std::string>() == CandidateIdsHash(ctx),
          path.string(), ": the capture's camera records changed since --stage model (",
          plan.at("num_candidates").get<int64_t>(), " candidates then, ", ctx.candidates.size(),
          " now); rerun --stage model");
  } catch (const json::exception& error) {
    Fail(path.string(), ": malformed plan: ", error.what());
  }
  return plan;
}

// The JSON entry of a finished frame (see the header).
json EntryOfFrame(const IngestContext& ctx, const FrameWork& w, int64_t position) {
  json entry;
  entry["position"] = position;
  entry["candidate"] = ctx.order[position];
  entry["status"] = FrameStatusName(w.status);
  entry["notes"] = w.notes;
  if (w.status != FrameStatus::kWritten) return entry;
  entry["frame"] = FrameRecordToJson(w.frame);
  json files = json::object();
  for (const std::string* path :
       {&w.frame.rgb, &w.frame.mask, &w.frame.gt, &w.frame.gt_confidence, &w.frame.gt_reason,
        &w.frame.sparse}) {
    if (path->empty()) continue;
    const int64_t size = FileSizeOrMinusOne(ctx.options.out / *path);
    Check(size > 0, (ctx.options.out / *path).string(), ": just written but missing or empty");
    files[*path] = size;
  }
  entry["files"] = files;
  entry["has_mask"] = w.has_mask;
  entry["mask_binary"] = w.mask_binary;
  entry["counters"] = CountersToJson(w.counters);
  json records = json::array();
  for (size_t index : w.gt_records) {
    const std::optional<GroundTruthRecordOutcome> outcome = ctx.ground_truth->Outcome(index);
    if (!outcome) continue;
    records.push_back(
        {index, static_cast<int>(outcome->status), outcome->points, outcome->points_without_pose});
  }
  entry["gt_records"] = records;
  return entry;
}

// Returns the entry of a finished frame from its done marker, or nullopt when the frame must be
// (re)done: no marker, another plan, unreadable marker, or a file missing or of another size.
std::optional<json> FinishedEntry(const IngestContext& ctx, const std::string& plan_id,
                                  const Candidate& c, int64_t position) {
  const fs::path path = MarkerPath(ctx.options.out, c.id);
  if (FileSizeOrMinusOne(path) <= 0) return std::nullopt;
  try {
    const json marker = json::parse(ReadFileToString(path));
    if (marker.at("plan_id").get<std::string>() != plan_id) return std::nullopt;
    const json& entry = marker.at("entry");
    if (entry.at("position").get<int64_t>() != position ||
        entry.at("candidate").get<size_t>() != ctx.order[position] ||
        entry.at("status").get<std::string>() != "written") {
      return std::nullopt;
    }
    for (const auto& [file, size] : entry.at("files").items()) {
      if (FileSizeOrMinusOne(ctx.options.out / file) != size.get<int64_t>()) return std::nullopt;
    }
    return entry;
  } catch (const std::exception&) {
    return std::nullopt;
  }
}

// Adds the ground-truth record outcomes of `entry` to `records` (index -> outcome).
void CollectRecordOutcomes(const json& entry,
                           std::map<int64_t, GroundTruthRecordOutcome>* records) {
  if (!entry.contains("gt_records")) return;
  for (const json& row : entry.at("gt_records")) {
    GroundTruthRecordOutcome outcome;
    outcome.status = static_cast<GroundTruthRecordOutcome::Status>(row.at(1).get<int>());
    outcome.points = row.at(2).get<int64_t>();
    outcome.points_without_pose = row.at(3).get<int64_t>();
    (*records)[row.at(0).get<int64_t>()] = outcome;
  }
}

GroundTruthSourceStats StatsOfRecords(const std::map<int64_t, GroundTruthRecordOutcome>& records) {
  GroundTruthSourceStats stats;
  for (const auto& [index, outcome] : records) {
    switch (outcome.status) {
      case GroundTruthRecordOutcome::Status::kLoaded:
        ++stats.records_loaded;
        stats.points_loaded += outcome.points;
        stats.points_without_pose += outcome.points_without_pose;
        break;
      case GroundTruthRecordOutcome::Status::kMissingOrEmpty:
        ++stats.records_missing_or_empty;
        break;
      case GroundTruthRecordOutcome::Status::kUnreadable:
        ++stats.records_unreadable;
        break;
    }
  }
  return stats;
}

// Adds a finished entry to a summary (status, counters, notes).
void AddEntryToSummary(const json& entry, const std::string& where, KaptureIngestSummary* summary) {
  const FrameStatus status = FrameStatusFromName(entry.at("status").get<std::string>(), where);
  CountStatus(status, summary);
  AddNotes(entry.at("notes").get<std::vector<std::string>>(), summary);
  if (status == FrameStatus::kWritten) AddCounters(CountersFromJson(entry.at("counters")), summary);
}

}  // namespace dnd::kapture
