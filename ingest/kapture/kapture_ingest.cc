#include "ingest/kapture/kapture_ingest.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "ingest/kapture/kapture_frame_stage.h"
#include "ingest/kapture/kapture_ingest_context.h"
#include "ingest/kapture/kapture_shard_records.h"
#include "ingest/kapture/kapture_shards.h"
#include "ingest/kapture/kapture_sparse_stage.h"
#include "ingest/kapture/kapture_split_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"
#include "util/string_util.h"
#include "util/unit_lock.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

std::string SafeSensorName(const std::string& sensor_id) {
  std::string out;
  for (char c : sensor_id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '.' || c == '_' || c == '-';
    out += ok ? c : '_';
  }
  if (out.empty() || out == "." || out == "..") out = "sensor" + out;
  return out;
}

namespace kapture {
namespace {

// --stage all: the model stage (stage 2, streaming), one shard of every frame (stages 1 and 3)
// and the merge, in one process and without the shard files. Only the frame records stay in
// memory: each frame's mask is released once its sparse depth is written.
KaptureIngestSummary IngestAll(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  const size_t count = ctx.candidates.size();
  KaptureIngestSummary model_summary;
  const StaticModel model = BuildStaticModel(ctx, &model_summary, &provenance);
  const SparseInputs inputs = SparseInputsForFrames(ctx, model.colmap ? &*model.colmap : nullptr, 0,
                                                    static_cast<int64_t>(count));

  KaptureIngestSummary summary;
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(count);
  CreateFrameFolders(options.out);
  const auto frames_start = std::chrono::steady_clock::now();
  std::vector<FrameWork> work(count);
  RunParallel(
      count, options.num_threads,
      [&](size_t k) {
        FrameWork& w = work[ctx.order[k]];
        w.candidate = ctx.candidates[ctx.order[k]];
        IngestFrameWithSparse(ctx, inputs, w, model.wrote_rgb);
        w.mask = InstanceMask();
      },
      "ingest frames");
  summary.frames_seconds = SecondsSince(frames_start);
  summary.gt = ctx.ground_truth->stats();

  // The merge, in candidate order.
  std::vector<FrameRecord> frames;
  SplitFacts facts;
  double sparse_seconds = 0;
  for (FrameWork& w : work) {
    CountStatus(w.status, &summary);
    AddNotes(w.notes, &summary);
    if (w.status != FrameStatus::kWritten) continue;
    AddCounters(w.counters, &summary);
    if (w.has_mask) (w.mask_binary ? facts.any_binary : facts.any_instance) = true;
    sparse_seconds += w.sparse_seconds;
    frames.push_back(std::move(w.frame));
  }
  work.clear();
  CheckSomeFrameWritten(ctx, summary);
  for (const std::string& note : model_summary.notes) summary.notes.push_back(note);
  summary.colmap_seconds = model_summary.colmap_seconds;
  // Worker seconds spent on sparse depth, per thread (it runs inside the frame pass).
  summary.sparse_seconds = sparse_seconds / std::max(1, options.num_threads);
  CopyModelCounts(model.inputs, &summary);
  facts.sparse_source = model.inputs.sparse_source;
  facts.reference = model.inputs.reference;
  WriteIngestSplit(ctx, frames, facts, summary, provenance);
  return summary;
}

// Removes the temporary files that a killed run of this stage left: those of the frames the
// stage writes (--stage model: their rgb; frames: its shard's files and done markers; all:
// every frame's files) and of its records (the plan, the shard record, the split files).
// Called under the stage's lock; returns how many were removed.
int RemoveTemporariesOfStage(const IngestContext& ctx) {
  const KaptureIngestOptions& options = ctx.options;
  const fs::path out(options.out);
  const int64_t count = static_cast<int64_t>(ctx.candidates.size());
  std::vector<fs::path> records;
  int removed = 0;
  if (options.stage == "model") {
    removed += RemoveFrameTemporaries(ctx, {out / "rgb"}, 0, count);
    records.push_back(PlanPath(out));
  } else if (options.stage == "frames") {
    const auto [shard, num_shards] = ParseShardSpec(options.shard);
    const std::pair<int64_t, int64_t> range = ShardRange(count, shard, num_shards);
    std::vector<fs::path> dirs = FrameFolders(out);
    dirs.push_back(MarkerPath(out, "x").parent_path());
    removed += RemoveFrameTemporaries(ctx, dirs, range.first, range.second);
    records.push_back(ShardRecordPath(out, shard, num_shards));
  } else {
    if (options.stage == "all") removed += RemoveFrameTemporaries(ctx, FrameFolders(out), 0, count);
    for (const char* name : {"split.json", "frames.jsonl", kProvenanceFileName})
      records.push_back(out / name);
  }
  for (const fs::path& path : records) {
    removed += RemoveOwnedTemporaries(path.parent_path(), [&](const std::string& target) {
      return target == path.filename().string();
    });
  }
  return removed;
}

}  // namespace
}  // namespace kapture

KaptureIngestSummary IngestKapture(const KaptureIngestOptions& options, Provenance provenance) {
  options.Check();
  kapture::IngestContext ctx(options);
  // The lock of this stage's unit of work, taken once the inputs were read.
  const fs::path out(options.out);
  fs::path lock_path = out / "ingest_all.lock";
  std::string unit = "the ingest (--stage all)";
  if (options.stage == "frames") {
    const auto [shard, num_shards] = ParseShardSpec(options.shard);
    lock_path = kapture::ShardsDir(out) / StrCat("shard_", shard, "_of_", num_shards, ".lock");
    unit = StrCat("ingest shard ", shard, "/", num_shards);
  } else if (options.stage != "all") {
    lock_path = kapture::ShardsDir(out) / (options.stage + ".lock");
    unit = StrCat("the ingest's --stage ", options.stage);
  }
  CreateDirectories(lock_path.parent_path());
  const UnitLock lock(lock_path, unit);
  if (lock.took_over_stale()) {
    std::printf("%s: took over a stale lock (its process is gone)\n", lock_path.c_str());
  }
  const int removed = kapture::RemoveTemporariesOfStage(ctx);
  if (removed > 0) {
    std::printf("%s: removed %d temporary files of a killed run\n", options.out.c_str(), removed);
  }
  if (options.stage == "model") return kapture::IngestModelStage(ctx, std::move(provenance));
  if (options.stage == "frames") return kapture::IngestFramesStage(ctx, std::move(provenance));
  if (options.stage == "merge") return kapture::IngestMergeStage(ctx, std::move(provenance));
  return kapture::IngestAll(ctx, std::move(provenance));
}

}  // namespace dnd
