#include "ingest/localize/colmap_localizer.h"

#include <sqlite3.h>

#include <chrono>
#include <regex>

#include "ingest/colmap/colmap_runner.h"
#include "ingest/localize/query_features.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/sha256.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

double Seconds(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// Number of SIFT descriptors in a COLMAP database (0 when it cannot be read).
int64_t CountDescriptors(const fs::path& database) {
  sqlite3* db = nullptr;
  int64_t count = 0;
  if (sqlite3_open_v2(database.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) == SQLITE_OK) {
    sqlite3_stmt* statement = nullptr;
    if (sqlite3_prepare_v2(db, "SELECT SUM(rows) FROM descriptors", -1, &statement, nullptr) ==
            SQLITE_OK &&
        sqlite3_step(statement) == SQLITE_ROW) {
      count = sqlite3_column_int64(statement, 0);
    }
    sqlite3_finalize(statement);
  }
  sqlite3_close(db);
  return count;
}

// Builds (or reuses from the cache) the vocabulary tree of the map's database.
fs::path VocabTree(const LocalizationProblem& problem, const LocalizeOptions& options,
                   const std::string& colmap_version, const fs::path& logs,
                   std::vector<std::string>* command_lines, LocalizationRun* run) {
  int words = options.vocab_words;
  if (words == 0) {
    const int64_t descriptors = CountDescriptors(problem.database);
    words = 256;
    while (words < 65536 && static_cast<int64_t>(words) * 2 * 64 <= descriptors) words *= 2;
  }
  const fs::path cache = options.vocab_cache.empty()
                             ? problem.database.parent_path() / "vocab_tree_cache"
                             : options.vocab_cache;
  const std::string hash =
      Sha256Hex(StrCat(Sha256File(problem.database), " words ", words, " colmap ", colmap_version));
  const fs::path tree = cache / ("vocab_tree_" + hash.substr(0, 16) + ".bin");
  if (fs::exists(tree)) {
    run->notes.push_back(StrCat("vocabulary tree reused from the cache: ", tree.string()));
    return tree;
  }
  CreateDirectories(cache);
  const fs::path temporary = TemporarySiblingPath(tree);
  const auto start = std::chrono::steady_clock::now();
  RunColmapStep(
      options.colmap_binary,
      {"vocab_tree_builder", "--database_path", problem.database.string(), "--vocab_tree_path",
       temporary.string(), "--num_visual_words", std::to_string(words)},
      logs / "vocab_tree_builder.log", options.verbose, command_lines);
  fs::rename(temporary, tree);
  run->seconds_vocab_tree = Seconds(start);
  run->notes.push_back(StrCat("vocabulary tree of ", words, " words built on the map's database (",
                              run->seconds_vocab_tree, " s): ", tree.string()));
  return tree;
}

std::string WithoutExtension(const std::string& name) {
  const size_t dot = name.rfind('.');
  return dot == std::string::npos ? name : name.substr(0, dot);
}

}  // namespace

RetrievalLists ParseRetrievalLog(const fs::path& log) {
  RetrievalLists lists;
  const std::regex query(R"(Querying for image (\S+) \[)");
  const std::regex result(R"(image_id=\d+,\s*image_name=([^,]+),\s*score=)");
  std::string current;
  const std::vector<std::string> lines = ReadLines(log);
  for (size_t i = 0; i < lines.size(); ++i) {
    std::smatch match;
    if (std::regex_search(lines[i], match, query)) {
      current = match[1].str();
      lists[current];
    } else if (std::regex_search(lines[i], match, result)) {
      Check(!current.empty(), log.string(), ":", i + 1, ": a retrieval result before any query");
      lists[current].push_back(std::string(Trim(match[1].str())));
    }
  }
  return lists;
}

std::vector<LocalizedPose> LocalizeWithColmap(const LocalizationProblem& problem,
                                              const LocalizeOptions& options,
                                              const fs::path& workspace, LocalizationRun* run,
                                              Provenance* provenance) {
  const fs::path logs = workspace / "logs";
  std::vector<std::string> commands;
  Progress progress("colmap localization steps", 5);
  const ColmapInfo colmap = ProbeColmap(options.colmap_binary);
  std::vector<std::string> tree_commands;
  const fs::path tree_logs = options.out / "vocab_tree_logs";
  const fs::path tree = VocabTree(problem, options, colmap.version, tree_logs, &tree_commands, run);
  progress.Advance();
  const auto start = std::chrono::steady_clock::now();
  QueryDatabase db = PrepareQueryDatabase(problem, options, workspace);
  commands = tree_commands;
  commands.insert(commands.end(), db.command_lines.begin(), db.command_lines.end());
  progress.Advance();

  std::string map_list;
  for (const auto& [id, image] : problem.map.images) map_list += image.name + "\n";
  WriteFileAtomic(workspace / "map_list.txt", map_list);
  const std::string threads = std::to_string(options.num_threads);
  RunColmapStep(options.colmap_binary,
                {"vocab_tree_retriever", "--database_path", db.database.string(),
                 "--vocab_tree_path", tree.string(), "--database_image_list_path",
                 (workspace / "map_list.txt").string(), "--query_image_list_path",
                 db.query_list.string(), "--num_images", std::to_string(options.top_k)},
                logs / "vocab_tree_retriever.log", options.verbose, &commands);
  const RetrievalLists retrieved = ParseRetrievalLog(logs / "vocab_tree_retriever.log");
  std::string pairs;
  for (const auto& [query, images] : retrieved) {
    for (const std::string& image : images) pairs += query + " " + image + "\n";
  }
  WriteFileAtomic(workspace / "pairs.txt", pairs);
  progress.Advance();
  if (!pairs.empty()) {
    RunColmapStep(options.colmap_binary,
                  {"matches_importer", "--database_path", db.database.string(), "--match_list_path",
                   (workspace / "pairs.txt").string(), "--match_type", "pairs",
                   "--SiftMatching.use_gpu", "0", "--SiftMatching.num_threads", threads},
                  logs / "matches_importer.log", options.verbose, &commands);
  }
  progress.Advance();
  CreateDirectories(workspace / "registered");
  RunColmapStep(options.colmap_binary,
                {"image_registrator", "--database_path", db.database.string(), "--input_path",
                 problem.model_dir.string(), "--output_path", (workspace / "registered").string(),
                 "--Mapper.ba_refine_focal_length", "0", "--Mapper.ba_refine_principal_point", "0",
                 "--Mapper.ba_refine_extra_params", "0", "--Mapper.num_threads", threads},
                logs / "image_registrator.log", options.verbose, &commands);
  progress.Advance();
  progress.Finish();
  run->seconds_queries = Seconds(start);
  const ColmapModel registered = ReadColmapModel(workspace / "registered");

  std::vector<LocalizedPose> poses;
  const double per_query = run->seconds_queries / static_cast<double>(problem.queries.size());
  for (const LocalizationQuery& query : problem.queries) {
    LocalizedPose pose;
    pose.id = query.id;
    pose.seconds = per_query;
    const auto list = retrieved.find(query.image_name);
    if (list != retrieved.end()) {
      for (const std::string& name : list->second) pose.retrieved.push_back(WithoutExtension(name));
    }
    const ColmapImage* image = registered.FindImageByName(query.image_name);
    if (image != nullptr) {
      pose.cam_from_world = image->cam_from_world;
      for (const ColmapPoint2D& p : image->points2d) pose.inliers += p.point3d_id >= 0 ? 1 : 0;
    }
    poses.push_back(std::move(pose));
  }
  for (const std::string& line : commands) provenance->commands.push_back(line);
  provenance->versions["colmap"] = colmap.version;
  provenance->notes.push_back("colmap: " + colmap.banner);
  return poses;
}

}  // namespace dnd
