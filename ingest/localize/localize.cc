#include "ingest/localize/localize.h"

#include <chrono>

#include "ingest/colmap/colmap_model.h"
#include "ingest/localize/colmap_localizer.h"
#include "ingest/localize/localization_map.h"
#include "ingest/localize/pnp_localizer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

LocalizeSummary Localize(const LocalizeOptions& options) {
  options.Check();
  const auto start = std::chrono::steady_clock::now();
  const LocalizationProblem problem = LoadLocalizationProblem(options);
  CreateDirectories(options.out);
  for (const char* name : {"poses.jsonl", "summary.json"}) {
    std::error_code ignored;
    fs::remove(options.out / name, ignored);
  }
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"split", options.split.string()},
                        {"method", options.method},
                        {"top_k", std::to_string(options.top_k)},
                        {"colmap_model", problem.model_dir.string()},
                        {"colmap_database", problem.database.string()},
                        {"max_features", std::to_string(options.max_num_features)},
                        {"sift_first_octave", std::to_string(options.first_octave)},
                        {"vocab_words", std::to_string(options.vocab_words)},
                        {"bow_words", std::to_string(options.bow_words)},
                        {"ratio", StrCat(options.ratio)},
                        {"ransac_px", StrCat(options.ransac_px)},
                        {"ransac_iterations", std::to_string(options.ransac_iterations)},
                        {"min_inliers", std::to_string(options.min_inliers)},
                        {"threads", std::to_string(options.num_threads)}};
  provenance.AddInputHash("split", options.split.string(), SplitHash(options.split));
  provenance.AddInputHash("colmap_model", problem.model_dir.string(),
                          ColmapModelHash(problem.model_dir));
  provenance.AddInputFile("colmap_database", problem.database);

  LocalizationRun run;
  const fs::path workspace = options.out / "colmap";
  std::vector<LocalizedPose> poses =
      options.method == "colmap"
          ? LocalizeWithColmap(problem, options, workspace, &run, &provenance)
          : LocalizeWithPnp(problem, options, workspace, &run, &provenance);
  // The known poses are read only now, to score the estimates.
  LocalizeSummary summary;
  summary.score = ScoreLocalization(problem.split, poses);
  summary.seconds_total =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.seconds_per_query = run.seconds_queries / static_cast<double>(problem.queries.size());

  nlohmann::json json = LocalizationScoreToJson(summary.score);
  json["method"] = options.method;
  json["map_images"] = problem.map.images.size();
  json["map_points"] = problem.map.points3d.size();
  json["seconds_per_query"] = summary.seconds_per_query;
  json["seconds_total"] = summary.seconds_total;
  json["seconds_vocab_tree"] = run.seconds_vocab_tree;
  json["notes"] = run.notes;
  for (const std::string& note : run.notes) provenance.notes.push_back(note);
  provenance.notes.push_back(
      "the map is not bundle-adjusted: COLMAP 3.8's bundle_adjuster cannot hold the map fixed "
      "while refining only the queries");
  WriteLocalizedPoses(options.out / "poses.jsonl", poses);
  provenance.WriteToDirectory(options.out);
  WriteFileAtomic(options.out / "summary.json", json.dump(2) + "\n");
  return summary;
}

}  // namespace dnd
