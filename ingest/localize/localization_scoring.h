// Scoring of `dnd localize` against the queries' known poses, and LOC/summary.json.
//
// summary.json fields:
//   method, queries, localized, failed, without_known_pose (not scored)
//   median_rotation_error_deg, median_position_error_m   over the localized, scored queries
//   per_query      [{id, rotation_error_deg, position_error_m}] (null errors when failed)
//   recall_kapture [{max_position_m, max_rotation_deg, recall}] at (0.25 m, 2 deg),
//                  (0.5 m, 5 deg), (5 m, 10 deg) (kapture-localization's defaults)
//   recall_naver   the same at (0.1 m, 1 deg), (0.25 m, 2 deg), (1 m, 5 deg) (NAVER LABS indoor)
//   recall is over every scored query: failed ones count as outside every bin.
//   seconds_per_query, seconds_total, seconds_vocab_tree (colmap), notes
// Rotation error: the angle of R_est * R_known^T in degrees; position error: the distance between
// the camera centres in metres.
#pragma once

#include <nlohmann/json.hpp>

#include <optional>
#include <string>
#include <vector>

#include "core/split.h"
#include "ingest/localize/localized_poses.h"

namespace dnd {

// One recall bin.
struct RecallBin {
  double max_position_m = 0;
  double max_rotation_deg = 0;
  double recall = 0;
};

// The score of one run.
struct LocalizationScore {
  int64_t queries = 0;
  int64_t localized = 0;
  int64_t failed = 0;
  int64_t without_known_pose = 0;
  double median_rotation_error_deg = 0;
  double median_position_error_m = 0;
  std::vector<RecallBin> recall_kapture;
  std::vector<RecallBin> recall_naver;
  // Per query: id, and the errors (empty when failed or without a known pose).
  std::vector<std::pair<std::string, std::optional<std::pair<double, double>>>> per_query;
};

// Scores `poses` against the known poses of `split` (frames by id).
LocalizationScore ScoreLocalization(const Split& split, const std::vector<LocalizedPose>& poses);

// Returns the score as the summary.json object (without method, timing and notes).
nlohmann::json LocalizationScoreToJson(const LocalizationScore& score);

}  // namespace dnd
