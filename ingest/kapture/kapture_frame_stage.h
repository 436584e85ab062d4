// Stage 1 of a kapture ingest, one frame at a time: pose, undistorted rgb, person mask and
// ground truth; the per-frame status and counters that the summary sums. Internal to
// ingest/kapture/.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/split.h"
#include "ingest/kapture/kapture_ingest_context.h"

namespace dnd::kapture {

// What became of a candidate frame.
enum class FrameStatus { kPending, kWritten, kNoPose, kMissingImage, kUnreadableImage };

// Returns the name of `status` in shard records (written, no_pose, ...).
const char* FrameStatusName(FrameStatus status);

// Returns the status named `name`; throws dnd::Error naming `where` for an unknown name.
FrameStatus FrameStatusFromName(const std::string& name, const std::string& where);

// Counters of one frame (summed into KaptureIngestSummary).
struct FrameCounters {
  int64_t masks_written = 0;
  int64_t masks_missing = 0;
  int64_t masks_bad = 0;
  int64_t with_gt = 0;
  int64_t gt_points_projected = 0;
  int64_t with_sparse = 0;
  int64_t over_100_sparse = 0;
  int64_t sparse_points = 0;
};

// Returns the counters as the JSON object of a shard entry.
nlohmann::json CountersToJson(const FrameCounters& c);

// Returns the counters of a shard entry's JSON object.
FrameCounters CountersFromJson(const nlohmann::json& j);

// Adds the counters of one frame to `summary`.
void AddCounters(const FrameCounters& c, KaptureIngestSummary* summary);

// One frame in work: its candidate, status, record, mask and counters.
struct FrameWork {
  Candidate candidate;
  FrameStatus status = FrameStatus::kPending;
  FrameRecord frame;
  InstanceMask mask;  // undistorted, for the frame's sparse depth (empty when none)
  bool mask_binary = false;
  bool has_mask = false;
  FrameCounters counters;
  std::vector<std::string> notes;
  // Indices of the ground-truth records in the frame's window.
  std::vector<size_t> gt_records;
  // Seconds its sparse depth took (IngestFrameWithSparse).
  double sparse_seconds = 0;
};

// Reads and undistorts the person mask of candidate `c` (raw size `width` x `height`); returns
// false when there is none. Throws dnd::Error for a bad mask.
bool ReadUndistortedMask(const IngestContext& ctx, const Candidate& c, int width, int height,
                         InstanceMask* mask, bool* binary, bool* missing);

// Stage 1 of one frame: pose, rgb, and (unless `rgb_only`) mask and ground truth. With
// `rgb_written` (this process wrote rgb/<id>.png already, for COLMAP) an existing rgb file is
// kept rather than written again.
void IngestFrame(IngestContext& ctx, FrameWork& w, bool rgb_only, bool rgb_written = false);

// Throws dnd::Error naming the capture and the skip counts when no frame was written.
void CheckSomeFrameWritten(const IngestContext& ctx, const KaptureIngestSummary& summary);

// Counts a frame of status `status` in `summary`.
void CountStatus(FrameStatus status, KaptureIngestSummary* summary);

// Adds `notes` to the summary's notes (at most 20 in all).
void AddNotes(const std::vector<std::string>& notes, KaptureIngestSummary* summary);

// Stage 1 (IngestFrame) of every candidate in time order on the worker threads; the result
// is indexed like ctx.candidates.
std::vector<FrameWork> IngestAllFrames(IngestContext& ctx, bool rgb_only, const char* label);

}  // namespace dnd::kapture
