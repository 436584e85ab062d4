#include "ingest/localize/localization_scoring.h"

#include <algorithm>

namespace dnd {

namespace {

double Median(std::vector<double> values) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t n = values.size();
  return n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
}

std::vector<RecallBin> Recall(const std::vector<std::pair<double, double>>& errors, int64_t scored,
                              const std::vector<std::pair<double, double>>& bins) {
  std::vector<RecallBin> out;
  for (const auto& [max_m, max_deg] : bins) {
    int64_t within = 0;
    for (const auto& [rotation_deg, position_m] : errors) {
      if (position_m <= max_m && rotation_deg <= max_deg) ++within;
    }
    out.push_back({max_m, max_deg,
                   scored > 0 ? static_cast<double>(within) / static_cast<double>(scored) : 0.0});
  }
  return out;
}

nlohmann::json BinsToJson(const std::vector<RecallBin>& bins) {
  nlohmann::json out = nlohmann::json::array();
  for (const RecallBin& bin : bins) {
    out.push_back({{"max_position_m", bin.max_position_m},
                   {"max_rotation_deg", bin.max_rotation_deg},
                   {"recall", bin.recall}});
  }
  return out;
}

}  // namespace

LocalizationScore ScoreLocalization(const Split& split, const std::vector<LocalizedPose>& poses) {
  LocalizationScore score;
  std::vector<std::pair<double, double>> errors;
  for (const LocalizedPose& pose : poses) {
    ++score.queries;
    if (pose.ok()) {
      ++score.localized;
    } else {
      ++score.failed;
    }
    const int64_t index = split.FindFrame(pose.id);
    if (index < 0 || !split.frames[index].cam_from_world) {
      ++score.without_known_pose;
      score.per_query.push_back({pose.id, std::nullopt});
      continue;
    }
    if (!pose.ok()) {
      score.per_query.push_back({pose.id, std::nullopt});
      continue;
    }
    const Rigid3d& known = *split.frames[index].cam_from_world;
    const double rotation_deg = RotationDifferenceDeg(*pose.cam_from_world, known);
    const double position_m =
        (ProjectionCenter(*pose.cam_from_world) - ProjectionCenter(known)).norm();
    errors.emplace_back(rotation_deg, position_m);
    score.per_query.push_back({pose.id, std::make_pair(rotation_deg, position_m)});
  }
  std::vector<double> rotations, positions;
  for (const auto& [r, p] : errors) {
    rotations.push_back(r);
    positions.push_back(p);
  }
  score.median_rotation_error_deg = Median(rotations);
  score.median_position_error_m = Median(positions);
  const int64_t scored = score.queries - score.without_known_pose;
  score.recall_kapture = Recall(errors, scored, {{0.25, 2.0}, {0.5, 5.0}, {5.0, 10.0}});
  score.recall_naver = Recall(errors, scored, {{0.1, 1.0}, {0.25, 2.0}, {1.0, 5.0}});
  return score;
}

nlohmann::json LocalizationScoreToJson(const LocalizationScore& score) {
  nlohmann::json per_query = nlohmann::json::array();
  for (const auto& [id, error] : score.per_query) {
    per_query.push_back({{"id", id},
                         {"rotation_error_deg", error ? nlohmann::json(error->first) : nullptr},
                         {"position_error_m", error ? nlohmann::json(error->second) : nullptr}});
  }
  return {{"queries", score.queries},
          {"localized", score.localized},
          {"failed", score.failed},
          {"without_known_pose", score.without_known_pose},
          {"median_rotation_error_deg", score.median_rotation_error_deg},
          {"median_position_error_m", score.median_position_error_m},
          {"recall_kapture", BinsToJson(score.recall_kapture)},
          {"recall_naver", BinsToJson(score.recall_naver)},
          {"per_query", per_query}};
}

}  // namespace dnd
