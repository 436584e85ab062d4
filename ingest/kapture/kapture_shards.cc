#include "ingest/kapture/kapture_shards.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "ingest/colmap/colmap_model.h"
#include "ingest/kapture/kapture_frame_stage.h"
#include "ingest/kapture/kapture_shard_records.h"
#include "ingest/kapture/kapture_sparse_stage.h"
#include "ingest/kapture/kapture_split_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd::kapture {

namespace fs = std::filesystem;
using nlohmann::json;

// --stage model: selection, rgb images for COLMAP, the model and its static points, the plan.
KaptureIngestSummary IngestModelStage(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  KaptureIngestSummary summary;
  summary.stage = "model";
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(ctx.candidates.size());
  CreateDirectories(ShardsDir(options.out));
  json plan;
  plan["format"] = "dnd-kapture-plan-1";
  plan["options"] = OptionsFingerprint(options);
  plan["num_candidates"] = ctx.candidates.size();
  plan["candidate_ids_sha256"] = CandidateIdsHash(ctx);
  const StaticModel model = BuildStaticModel(ctx, &summary, &provenance);
  const SparseInputs& inputs = model.inputs;
  if (model.colmap) {
    WriteColmapModelBinary(*model.colmap, StaticModelDir(options.out));
    plan["model"] = {{"path", inputs.reference->path},
                     {"sha256", inputs.reference->sha256},
                     {"kind", inputs.reference->kind}};
    plan["static_model_sha256"] = ColmapModelHash(StaticModelDir(options.out));
  } else {
    plan["model"] = nullptr;
  }
  CopyModelCounts(inputs, &summary);
  plan["sparse_source"] = inputs.sparse_source;
  plan["model_kind"] = inputs.model_kind;
  plan["model_points"] = inputs.model_points;
  plan["dynamic_points_dropped"] = inputs.dynamic_points_dropped;
  plan["weak_points_dropped"] = inputs.weak_points_dropped;
  plan["colmap_seconds"] = summary.colmap_seconds;
  plan["notes"] = summary.notes;
  plan["plan_id"] =
      Sha256Hex(plan["options"].dump() + "\n" + plan["candidate_ids_sha256"].get<std::string>() +
                "\n" + plan["model"].dump() + "\n" + plan.value("static_model_sha256", ""));
  provenance.notes.push_back("kapture ingest --stage model");
  plan["provenance"] = json::parse(provenance.ToJson());
  WriteFileAtomic(PlanPath(options.out), plan.dump(1) + "\n");
  summary.notes.push_back(StrCat("plan written: ", PlanPath(options.out).string(), " (",
                                 ctx.candidates.size(), " candidate frames)"));
  return summary;
}

// --stage frames --shard I/N.
KaptureIngestSummary IngestFramesStage(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  const json plan = ReadPlan(ctx);
  const std::string plan_id = plan.at("plan_id").get<std::string>();
  const auto [shard, num_shards] = ParseShardSpec(options.shard);
  // Not a structured binding: lambdas below capture it (clang 14, the fuzz build, cannot).
  const std::pair<int64_t, int64_t> range =
      ShardRange(static_cast<int64_t>(ctx.candidates.size()), shard, num_shards);
  const int64_t begin = range.first, end = range.second;
  KaptureIngestSummary summary;
  summary.stage = StrCat("frames ", shard, "/", num_shards);
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = end - begin;
  CreateFrameFolders(options.out);
  CreateDirectories(ShardsDir(options.out) / "frames");

  // Sparse inputs for this shard's frames.
  std::optional<ColmapModel> static_model;
  if (options.sparse == "colmap") {
    const fs::path dir = StaticModelDir(options.out);
    Check(ColmapModelHash(dir) == plan.at("static_model_sha256").get<std::string>(), dir.string(),
          ": the static model changed since --stage model; rerun --stage model");
    static_model = ReadColmapModel(dir);
  }
  const SparseInputs inputs =
      SparseInputsForFrames(ctx, static_model ? &*static_model : nullptr, begin, end);
  static_model.reset();

  std::vector<json> entries(static_cast<size_t>(end - begin));
  std::atomic<int64_t> reused{0};
  const auto start = std::chrono::steady_clock::now();
  RunParallel(
      entries.size(), options.num_threads,
      [&](size_t i) {
        const int64_t position = begin + static_cast<int64_t>(i);
        const Candidate& c = ctx.candidates[ctx.order[position]];
        std::optional<json> finished = FinishedEntry(ctx, plan_id, c, position);
        if (finished) {
          entries[i] = std::move(*finished);
          ++reused;
          return;
        }
        FrameWork w;
        w.candidate = c;
        IngestFrameWithSparse(ctx, inputs, w);
        entries[i] = EntryOfFrame(ctx, w, position);
        if (w.status == FrameStatus::kWritten) {
          // The done marker, after every file of the frame.
          WriteFileAtomic(MarkerPath(options.out, c.id),
                          json{{"plan_id", plan_id}, {"entry", entries[i]}}.dump() + "\n");
        }
      },
      StrCat("ingest frames (shard ", shard, "/", num_shards, ")"));
  summary.frames_seconds = SecondsSince(start);
  summary.frames_reused = reused.load();
  const GroundTruthSourceStats run_stats = ctx.ground_truth->stats();

  std::map<int64_t, GroundTruthRecordOutcome> records;
  for (const json& entry : entries) {
    AddEntryToSummary(entry, "shard", &summary);
    CollectRecordOutcomes(entry, &records);
  }
  summary.gt = StatsOfRecords(records);
  summary.gt.load_seconds = run_stats.load_seconds;
  summary.gt.project_seconds = run_stats.project_seconds;
  summary.model_kind = plan.at("model_kind").get<std::string>();
  summary.model_points = plan.at("model_points").get<int64_t>();

  json record;
  record["format"] = "dnd-kapture-shard-1";
  record["plan_id"] = plan_id;
  record["shard"] = shard;
  record["num_shards"] = num_shards;
  record["begin"] = begin;
  record["end"] = end;
  record["frames_reused"] = summary.frames_reused;
  record["frames_seconds"] = summary.frames_seconds;
  record["gt_load_seconds"] = run_stats.load_seconds;
  record["gt_project_seconds"] = run_stats.project_seconds;
  record["entries"] = entries;
  provenance.notes.push_back(StrCat("kapture ingest --stage frames --shard ", shard, "/",
                                    num_shards, ": positions [", begin, ", ", end, ")"));
  record["provenance"] = json::parse(provenance.ToJson());
  WriteFileAtomic(ShardRecordPath(options.out, shard, num_shards), record.dump() + "\n");
  return summary;
}

namespace {

// Returns the shard count N of the shard records shard_I_of_N.json of plan `plan_id` in
// <out>/shards; throws dnd::Error when there are none, records of several N, or missing shards.
int64_t ShardCountOfPlan(const fs::path& out, const std::string& plan_id) {
  const std::regex name_pattern("shard_([0-9]+)_of_([0-9]+)\\.json");
  std::map<int64_t, std::set<int64_t>> present;  // N -> shard indices
  if (fs::exists(ShardsDir(out))) {
    for (const fs::directory_entry& file : fs::directory_iterator(ShardsDir(out))) {
      std::smatch match;
      const std::string name = file.path().filename().string();
      if (!std::regex_match(name, match, name_pattern)) continue;
      const json head = ReadJsonFile(file.path());
      if (head.value("plan_id", "") != plan_id) continue;  // stale: another plan
      present[std::stoll(match[2].str())].insert(std::stoll(match[1].str()));
    }
  }
  Check(!present.empty(), ShardsDir(out).string(),
        ": no shard record of this plan (shard_I_of_N.json); run --stage frames --shard I/N first");
  if (present.size() > 1) {
    std::vector<std::string> ns;
    for (const auto& [n, shards] : present) ns.push_back(std::to_string(n));
    Fail(ShardsDir(out).string(), ": shard records of this plan with different N (",
         Join(ns, ", "), "); remove the records of the shard count you do not want");
  }
  const int64_t num_shards = present.begin()->first;
  std::vector<std::string> missing;
  for (int64_t i = 0; i < num_shards; ++i) {
    if (present.begin()->second.count(i) == 0)
      missing.push_back(ShardRecordPath(out, i, num_shards).string());
  }
  Check(missing.empty(), "--stage merge: ", missing.size(), " of ", num_shards,
        " shards have no record: ", Join(missing, ", "), " (run --stage frames --shard I/",
        num_shards, " for them)");
  return num_shards;
}

}  // namespace

// --stage merge: shard records -> split.json.
KaptureIngestSummary IngestMergeStage(IngestContext& ctx, Provenance provenance) {
  const KaptureIngestOptions& options = ctx.options;
  const json plan = ReadPlan(ctx);
  const std::string plan_id = plan.at("plan_id").get<std::string>();
  KaptureIngestSummary summary;
  summary.stage = "merge";
  summary.num_threads = options.num_threads;
  summary.notes = ctx.notes;
  summary.records = static_cast<int64_t>(ctx.candidates.size());

  const int64_t num_shards = ShardCountOfPlan(options.out, plan_id);

  std::vector<std::pair<int64_t, json>> written;  // candidate index -> entry
  std::vector<std::pair<int64_t, std::vector<std::string>>> notes;
  std::map<int64_t, GroundTruthRecordOutcome> records;
  SplitFacts facts;
  double frames_seconds = 0;
  for (int64_t i = 0; i < num_shards; ++i) {
    const fs::path path = ShardRecordPath(options.out, i, num_shards);
    json record = ReadJsonFile(path);
    try {
      const auto [begin, end] =
          ShardRange(static_cast<int64_t>(ctx.candidates.size()), i, num_shards);
      Check(record.at("format").get<std::string>() == "dnd-kapture-shard-1" &&
                record.at("begin").get<int64_t>() == begin &&
                record.at("end").get<int64_t>() == end &&
                static_cast<int64_t>(record.at("entries").size()) == end - begin,
            path.string(), ": not the record of shard ", i, "/", num_shards, " of this plan");
      frames_seconds += record.at("frames_seconds").get<double>();
      summary.gt.load_seconds += record.at("gt_load_seconds").get<double>();
      summary.gt.project_seconds += record.at("gt_project_seconds").get<double>();
      for (json& entry : record.at("entries")) {
        const int64_t candidate = entry.at("candidate").get<int64_t>();
        AddEntryToSummary(entry, path.string(), &summary);
        CollectRecordOutcomes(entry, &records);
        notes.emplace_back(candidate, entry.at("notes").get<std::vector<std::string>>());
        if (entry.at("status").get<std::string>() != "written") continue;
        for (const auto& [file, size] : entry.at("files").items()) {
          Check(FileSizeOrMinusOne(options.out / file) == size.get<int64_t>(), path.string(),
                ": file ", (options.out / file).string(), " of frame ",
                entry.at("frame").at("id").get<std::string>(),
                " is missing or changed; rerun --stage frames --shard ", i, "/", num_shards);
        }
        if (entry.at("has_mask").get<bool>())
          (entry.at("mask_binary").get<bool>() ? facts.any_binary : facts.any_instance) = true;
        written.emplace_back(candidate, std::move(entry));
      }
    } catch (const json::exception& error) {
      Fail(path.string(), ": malformed shard record: ", error.what());
    }
  }
  // Notes in candidate order, as --stage all gives them.
  summary.notes = ctx.notes;
  std::sort(notes.begin(), notes.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [candidate, list] : notes) AddNotes(list, &summary);
  for (const json& note : plan.at("notes")) {
    const std::string text = note.get<std::string>();
    if (std::find(summary.notes.begin(), summary.notes.end(), text) == summary.notes.end())
      summary.notes.push_back(text);
  }
  const double load_seconds = summary.gt.load_seconds, project_seconds = summary.gt.project_seconds;
  summary.gt = StatsOfRecords(records);
  summary.gt.load_seconds = load_seconds;
  summary.gt.project_seconds = project_seconds;
  summary.frames_seconds = frames_seconds;
  CheckSomeFrameWritten(ctx, summary);
  summary.model_points = plan.at("model_points").get<int64_t>();
  summary.dynamic_points_dropped = plan.at("dynamic_points_dropped").get<int64_t>();
  summary.weak_points_dropped = plan.at("weak_points_dropped").get<int64_t>();
  summary.model_kind = plan.at("model_kind").get<std::string>();
  summary.colmap_seconds = plan.at("colmap_seconds").get<double>();
  facts.sparse_source = plan.at("sparse_source").get<std::string>();
  if (!plan.at("model").is_null()) {
    ModelReference reference;
    reference.path = plan.at("model").at("path").get<std::string>();
    reference.sha256 = plan.at("model").at("sha256").get<std::string>();
    reference.kind = plan.at("model").at("kind").get<std::string>();
    facts.reference = reference;
    provenance.AddInputHash("colmap_model", reference.path, reference.sha256);
  }
  // The model stage's external commands and versions (COLMAP).
  const json& model_provenance = plan.at("provenance");
  const json commands = model_provenance.value("commands", json::array());
  const json versions = model_provenance.value("versions", json::object());
  for (const json& command : commands) provenance.commands.push_back(command.get<std::string>());
  for (const auto& [name, version] : versions.items()) {
    if (provenance.versions.count(name) == 0)
      provenance.versions[name] = version.get<std::string>();
  }
  provenance.notes.push_back(StrCat("kapture ingest --stage merge of ", num_shards,
                                    " shards (plan ", plan_id.substr(0, 12), ")"));

  std::sort(written.begin(), written.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<FrameRecord> frames;
  frames.reserve(written.size());
  for (const auto& [candidate, entry] : written) {
    const json& frame_json = entry.at("frame");
    frames.push_back(FrameRecordFromJson(frame_json, "shard entry"));
    // The pose exactly as the frames stage had it (PoseFromJson re-normalizes the quaternion,
    // which can change its last bits).
    if (frames.back().cam_from_world) {
      const json& pose = frame_json.at("cam_from_world");
      Rigid3d exact;
      exact.rotation = Eigen::Quaterniond(pose.at("qw").get<double>(), pose.at("qx").get<double>(),
                                          pose.at("qy").get<double>(), pose.at("qz").get<double>());
      exact.translation = Eigen::Vector3d(pose.at("tx").get<double>(), pose.at("ty").get<double>(),
                                          pose.at("tz").get<double>());
      frames.back().cam_from_world = exact;
    }
  }
  WriteIngestSplit(ctx, frames, facts, summary, provenance);
  return summary;
}

}  // namespace dnd::kapture
