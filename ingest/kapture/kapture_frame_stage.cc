#include "ingest/kapture/kapture_frame_stage.h"

#include <optional>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd::kapture {

namespace fs = std::filesystem;
using nlohmann::json;

const char* FrameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kWritten:
      return "written";
    case FrameStatus::kNoPose:
      return "no_pose";
    case FrameStatus::kMissingImage:
      return "missing_image";
    case FrameStatus::kUnreadableImage:
      return "unreadable_image";
    case FrameStatus::kPending:
      break;
  }
  return "pending";
}

FrameStatus FrameStatusFromName(const std::string& name, const std::string& where) {
  for (FrameStatus status : {FrameStatus::kWritten, FrameStatus::kNoPose,
                             FrameStatus::kMissingImage, FrameStatus::kUnreadableImage}) {
    if (name == FrameStatusName(status)) return status;
  }
  Fail(where, ": unknown frame status '", name, "'");
}
json CountersToJson(const FrameCounters& c) {
  return {{"masks_written", c.masks_written},
          {"masks_missing", c.masks_missing},
          {"masks_bad", c.masks_bad},
          {"with_gt", c.with_gt},
          {"gt_points_projected", c.gt_points_projected},
          {"with_sparse", c.with_sparse},
          {"over_100_sparse", c.over_100_sparse},
          {"sparse_points", c.sparse_points}};
}

FrameCounters CountersFromJson(const json& j) {
  FrameCounters c;
  c.masks_written = j.at("masks_written").get<int64_t>();
  c.masks_missing = j.at("masks_missing").get<int64_t>();
  c.masks_bad = j.at("masks_bad").get<int64_t>();
  c.with_gt = j.at("with_gt").get<int64_t>();
  c.gt_points_projected = j.at("gt_points_projected").get<int64_t>();
  c.with_sparse = j.at("with_sparse").get<int64_t>();
  c.over_100_sparse = j.at("over_100_sparse").get<int64_t>();
  c.sparse_points = j.at("sparse_points").get<int64_t>();
  return c;
}

void AddCounters(const FrameCounters& c, KaptureIngestSummary* summary) {
  summary->masks_written += c.masks_written;
  summary->masks_missing += c.masks_missing;
  summary->masks_bad += c.masks_bad;
  summary->frames_with_gt += c.with_gt;
  summary->gt_points_projected += c.gt_points_projected;
  summary->frames_with_sparse += c.with_sparse;
  summary->frames_over_100_sparse += c.over_100_sparse;
  summary->sparse_points_total += c.sparse_points;
}

// Reads and undistorts the person mask of candidate `c` (raw size `width` x `height`); returns
// false when there is none. Throws dnd::Error for a bad mask.
bool ReadUndistortedMask(const IngestContext& ctx, const Candidate& c, int width, int height,
                         InstanceMask* mask, bool* binary, bool* missing) {
  *missing = false;
  if (ctx.options.masks.empty()) return false;
  if (ctx.coco_masks) {
    const std::optional<InstanceMask> coco = ctx.coco_masks->ForImage(c.record->path, width, height);
    if (!coco) {
      *missing = true;
      return false;
    }
    *binary = false;
    *mask = ctx.undistorters.at(c.sensor_id)->Mask(*coco, ctx.options.masks.string());
    return true;
  }
  const fs::path mask_path = (ctx.options.masks / c.record->path).replace_extension(".png");
  if (FileSizeOrMinusOne(mask_path) <= 0) {
    *missing = true;
    return false;
  }
  const InstanceMask raw_mask =
      ReadPersonMask(mask_path, width, height, ctx.options.mask_mode, binary);
  *mask = ctx.undistorters.at(c.sensor_id)->Mask(raw_mask, mask_path.string());
  return true;
}

// Stage 1 of one frame: pose, rgb, and (unless `rgb_only`) mask and ground truth.
void IngestFrame(IngestContext& ctx, FrameWork& w, bool rgb_only, bool rgb_written) {
  const Candidate& c = w.candidate;
  const fs::path& out = ctx.options.out;
  const std::optional<Rigid3d> cam_from_world =
      ctx.poses->SensorFromWorld(c.sensor_id, c.record->timestamp);
  if (!cam_from_world) {
    w.status = FrameStatus::kNoPose;
    return;
  }
  const fs::path image_path = ctx.capture.RecordPath(c.record->path);
  if (FileSizeOrMinusOne(image_path) <= 0) {
    w.status = FrameStatus::kMissingImage;
    return;
  }
  const Camera& raw_camera = ctx.raw_cameras.at(c.sensor_id);
  RgbImage raw;
  try {
    raw = ReadRgb(image_path);
    if (raw.width != raw_camera.width || raw.height != raw_camera.height) {
      Fail(image_path.string(), ": image is ", raw.width, "x", raw.height, " but sensor '",
           c.sensor_id, "' is ", raw_camera.width, "x", raw_camera.height);
    }
  } catch (const Error& error) {
    w.notes.push_back(StrCat("skipped: ", error.what()));
    w.status = FrameStatus::kUnreadableImage;
    return;
  }
  const Camera& camera = ctx.target_cameras.at(c.sensor_id);
  const Undistorter& undistorter = *ctx.undistorters.at(c.sensor_id);
  FrameRecord& frame = w.frame;
  frame.id = c.id;
  frame.sensor_id = c.sensor_id;
  frame.sequence = c.sensor_id;
  frame.index = c.index;
  frame.timestamp_ns = TimestampToNanoseconds(c.record->timestamp, ctx.unit);
  frame.partition = ctx.PartitionOf(c);
  frame.camera = camera;
  frame.cam_from_world = *cam_from_world;
  frame.extra["kapture_image"] = c.record->path;
  frame.extra["kapture_timestamp"] = c.record->timestamp;
  frame.rgb = "rgb/" + c.id + ".png";
  if (!rgb_written || FileSizeOrMinusOne(out / frame.rgb) <= 0)
    WriteRgb(out / frame.rgb, undistorter.Rgb(raw, image_path.string()));
  w.status = FrameStatus::kWritten;
  if (rgb_only) return;
  // Mask.
  try {
    bool missing = false;
    w.has_mask =
        ReadUndistortedMask(ctx, c, raw.width, raw.height, &w.mask, &w.mask_binary, &missing);
    if (missing) ++w.counters.masks_missing;
    if (w.has_mask) {
      frame.mask = "mask/" + c.id + ".png";
      WriteInstanceMask(out / frame.mask, w.mask);
      const CrowdStats crowd = ComputeCrowdStats(w.mask);
      frame.stats.crowd_density = crowd.crowd_density;
      frame.stats.num_people = crowd.num_people;
      ++w.counters.masks_written;
    }
  } catch (const Error& error) {
    w.has_mask = false;
    w.mask = InstanceMask();
    frame.mask.clear();
    ++w.counters.masks_bad;
    w.notes.push_back(StrCat("mask skipped: ", error.what()));
  }
  // Ground truth.
  if (ctx.gt_options.kind != GroundTruthKind::kNone) {
    int num_records = 0;
    GroundTruthImage gt = ctx.ground_truth->ForImage(c.record->timestamp, *cam_from_world, camera,
                                                     false, &num_records, &w.gt_records,
                                                     w.has_mask ? &w.mask : nullptr);
    if (num_records > 0 && gt.num_written > 0) {
      frame.gt = "gt/" + c.id + ctx.depth_ext;
      frame.gt_confidence = "gt_confidence/" + c.id + ctx.depth_ext;
      WriteDepth(out / frame.gt, gt.depth, ctx.encoding);
      WriteDepth(out / frame.gt_confidence, gt.confidence, ctx.encoding);
      frame.gt_reason = "gt_reason/" + c.id + ".png";
      WriteInstanceMask(out / frame.gt_reason, gt.reason);
      frame.stats.num_gt = gt.num_written;
      ++w.counters.with_gt;
      w.counters.gt_points_projected += gt.num_input;
    } else {
      frame.stats.num_gt = 0;
    }
  }
}

void CheckSomeFrameWritten(const IngestContext& ctx, const KaptureIngestSummary& summary) {
  Check(summary.frames_written > 0, ctx.options.input.string(), ": no frame could be ingested (",
        summary.skipped_no_pose, " without pose, ", summary.skipped_missing_image,
        " with missing images, ", summary.skipped_unreadable_image, " unreadable)");
  // Ground-truth records that exist but of which not one could be read: no usable split.
  const GroundTruthSourceStats& gt = summary.gt;
  const int64_t failed = gt.records_missing_or_empty + gt.records_unreadable;
  if (summary.frames_with_gt == 0 && failed > 0 && gt.points_loaded == 0) {
    Fail(gt.first_failure.empty() ? ctx.options.input.string() : gt.first_failure,
         " (not one of the ground-truth records could be read: ", gt.records_unreadable,
         " unreadable, ", gt.records_missing_or_empty, " missing or empty; pass --gt-source none "
         "to ingest without ground truth)");
  }
}

void CountStatus(FrameStatus status, KaptureIngestSummary* summary) {
  switch (status) {
    case FrameStatus::kWritten:
      ++summary->frames_written;
      break;
    case FrameStatus::kNoPose:
      ++summary->skipped_no_pose;
      break;
    case FrameStatus::kMissingImage:
      ++summary->skipped_missing_image;
      break;
    case FrameStatus::kUnreadableImage:
      ++summary->skipped_unreadable_image;
      break;
    case FrameStatus::kPending:
      break;
  }
}

void AddNotes(const std::vector<std::string>& notes, KaptureIngestSummary* summary) {
  for (const std::string& note : notes) {
    if (summary->notes.size() < 20) summary->notes.push_back(note);
  }
}

// Stage 1 (IngestFrame) of every candidate in time order on the worker threads; the result
// is indexed like ctx.candidates.
std::vector<FrameWork> IngestAllFrames(IngestContext& ctx, bool rgb_only, const char* label) {
  std::vector<FrameWork> work(ctx.candidates.size());
  RunParallel(
      ctx.candidates.size(), ctx.options.num_threads,
      [&](size_t k) {
        FrameWork& w = work[ctx.order[k]];
        w.candidate = ctx.candidates[ctx.order[k]];
        IngestFrame(ctx, w, rgb_only);
      },
      label);
  return work;
}

}  // namespace dnd::kapture
