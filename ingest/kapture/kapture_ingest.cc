#include "ingest/kapture/kapture_ingest.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <map>
#include <set>
#include <vector>

#include "ingest/colmap/colmap_model.h"
#include "ingest/kapture/kapture_frame_stage.h"
#include "ingest/kapture/kapture_ingest_context.h"
#include "ingest/kapture/kapture_shards.h"
#include "ingest/kapture/kapture_sparse_stage.h"
#include "ingest/kapture/kapture_split_writer.h"
#include "util/error.h"
#include "util/file_util.h"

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

std::optional<Eigen::Vector3d> ReadWorldUpFromScene(const fs::path& input) {
  for (const fs::path& path :
       {input / "oracle" / "scene.json", input / ".." / "oracle" / "scene.json"}) {
    if (!fs::exists(path)) continue;
    json scene;
    try {
      scene = json::parse(ReadFileToString(path));
    } catch (const json::exception& error) {
      Fail(path.string(), ": invalid JSON: ", error.what());
    }
    const auto it = scene.find("world_up");
    if (it == scene.end()) continue;
    if (!it->is_array() || it->size() != 3) Fail(path.string(), ": 'world_up' must be [x, y, z]");
    Eigen::Vector3d up((*it)[0].get<double>(), (*it)[1].get<double>(), (*it)[2].get<double>());
    Check(up.norm() > 0, path.string(), ": 'world_up' is zero");
    return up.normalized();
  }
  return std::nullopt;
}

namespace kapture {
namespace {

// --stage all: everything in one process (images, masks, ground truth; the model; sparse depth).
KaptureIngestSummary IngestAll(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  KaptureIngestSummary summary;
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(ctx.candidates.size());
  CreateFrameFolders(options.out);

  // Stage 1: images, masks, ground truth.
  const auto frames_start = std::chrono::steady_clock::now();
  std::vector<FrameWork> work = IngestAllFrames(ctx, false, "ingest frames");
  summary.frames_seconds = SecondsSince(frames_start);
  summary.gt = ctx.ground_truth->stats();

  std::vector<FrameWork*> written;
  SplitFacts facts;
  for (FrameWork& w : work) {
    CountStatus(w.status, &summary);
    AddNotes(w.notes, &summary);
    if (w.status != FrameStatus::kWritten) continue;
    written.push_back(&w);
    AddCounters(w.counters, &summary);
    if (w.has_mask) (w.mask_binary ? facts.any_binary : facts.any_instance) = true;
  }
  CheckSomeFrameWritten(ctx, summary);

  // Stage 2: the 3D model.
  SparseInputs inputs;
  if (options.sparse == "colmap") {
    fs::path model_dir = options.colmap_model;
    if (model_dir.empty()) {
      std::vector<const FrameRecord*> frames;
      for (const FrameWork* w : written) frames.push_back(&w->frame);
      model_dir = BuildModelWithColmap(ctx, frames, &summary, &provenance);
    } else {
      summary.notes.push_back("reused COLMAP model " + model_dir.string());
    }
    const ColmapModel model = ReadColmapModel(model_dir);
    // Points observed on a person anywhere are dynamic.
    std::set<int64_t> dropped;
    if (options.drop_dynamic_points) {
      std::map<std::string, const FrameWork*> by_name;
      for (const FrameWork* w : written) by_name[w->frame.id + ".png"] = w;
      for (const auto& [id, image] : model.images) {
        const auto it = by_name.find(image.name);
        if (it == by_name.end() || !it->second->has_mask) continue;
        CollectDynamicPoints(image, it->second->mask, &dropped);
      }
    }
    const int64_t weak = DropWeakPoints(model, options, &dropped);
    SetModelReference(ctx, model_dir, model, dropped, weak, &inputs, &provenance);
    TracksFromModel(model, dropped, &inputs);
  } else if (options.sparse == "kapture") {
    std::map<std::string, std::string> name_of_path;
    for (const FrameWork* w : written)
      name_of_path[w->candidate.record->path] = w->frame.id + ".png";
    TracksFromKapture(ctx, name_of_path, &inputs);
  }
  CopyModelCounts(inputs, &summary);
  facts.sparse_source = inputs.sparse_source;
  facts.reference = inputs.reference;

  // Stage 3: sparse depth.
  if (options.sparse != "none") {
    const auto sparse_start = std::chrono::steady_clock::now();
    RunParallel(
        written.size(), options.num_threads,
        [&](size_t i) { WriteSparseDepth(ctx, inputs, *written[i]); }, "sparse depth");
    for (const FrameWork* w : written) {
      summary.frames_with_sparse += w->counters.with_sparse;
      summary.frames_over_100_sparse += w->counters.over_100_sparse;
      summary.sparse_points_total += w->counters.sparse_points;
    }
    summary.sparse_seconds = SecondsSince(sparse_start);
  }

  std::vector<FrameRecord> frames;
  frames.reserve(written.size());
  for (const FrameWork* w : written) frames.push_back(w->frame);
  WriteIngestSplit(ctx, frames, facts, summary, provenance);
  return summary;
}

}  // namespace
}  // namespace kapture

KaptureIngestSummary IngestKapture(const KaptureIngestOptions& options, Provenance provenance) {
  options.Check();
  kapture::IngestContext ctx(options);
  if (options.stage == "model") return kapture::IngestModelStage(ctx, std::move(provenance));
  if (options.stage == "frames") return kapture::IngestFramesStage(ctx, std::move(provenance));
  if (options.stage == "merge") return kapture::IngestMergeStage(ctx, std::move(provenance));
  return kapture::IngestAll(ctx, std::move(provenance));
}

}  // namespace dnd
