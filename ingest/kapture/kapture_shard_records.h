// The files of a sharded kapture ingest (formats in ingest/kapture/kapture_ingest.h): their
// paths, the plan's options fingerprint and check, and the per-frame entries of the shard
// records and done markers. Internal to ingest/kapture/.
#pragma once

#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "ingest/kapture/ground_truth_source.h"
#include "ingest/kapture/kapture_frame_stage.h"
#include "ingest/kapture/kapture_ingest_context.h"

namespace dnd::kapture {

// Returns <out>/shards.
std::filesystem::path ShardsDir(const std::filesystem::path& out);
// Returns <out>/shards/plan.json.
std::filesystem::path PlanPath(const std::filesystem::path& out);
// Returns <out>/shards/static_model (the binary COLMAP model without the dropped points).
std::filesystem::path StaticModelDir(const std::filesystem::path& out);
// Returns <out>/shards/frames/<id>.json (the done marker of frame `id`).
std::filesystem::path MarkerPath(const std::filesystem::path& out, const std::string& id);
// Returns <out>/shards/shard_<index>_of_<count>.json.
std::filesystem::path ShardRecordPath(const std::filesystem::path& out, int64_t index,
                                      int64_t count);

// Returns the JSON of the file at `path`; throws dnd::Error naming it when it is invalid.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

// Returns the sha256 of the candidate ids and image paths, in candidate order.
std::string CandidateIdsHash(const IngestContext& ctx);

// The options that change outputs (all but --stage, --shard, --threads), for the plan.
nlohmann::json OptionsFingerprint(const KaptureIngestOptions& o);

// Reads shards/plan.json and checks that it was made with the same options and capture.
nlohmann::json ReadPlan(const IngestContext& ctx);

// The JSON entry of a finished frame (see the header).
nlohmann::json EntryOfFrame(const IngestContext& ctx, const FrameWork& w, int64_t position);

// Returns the entry of a finished frame from its done marker, or nullopt when the frame must be
// (re)done: no marker, another plan, unreadable marker, or a file missing or of another size.
std::optional<nlohmann::json> FinishedEntry(const IngestContext& ctx, const std::string& plan_id,
                                            const Candidate& c, int64_t position);

// Adds the ground-truth record outcomes of `entry` to `records` (index -> outcome).
void CollectRecordOutcomes(const nlohmann::json& entry,
                           std::map<int64_t, GroundTruthRecordOutcome>* records);

// Returns the record counters of `records` (index -> outcome), without the timings.
GroundTruthSourceStats StatsOfRecords(const std::map<int64_t, GroundTruthRecordOutcome>& records);

// Adds a finished entry to a summary (status, counters, notes).
void AddEntryToSummary(const nlohmann::json& entry, const std::string& where,
                       KaptureIngestSummary* summary);

}  // namespace dnd::kapture
