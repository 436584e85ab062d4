#include "ingest/localize/query_features.h"

#include <chrono>

#include "ingest/colmap/colmap_database.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

QueryDatabase PrepareQueryDatabase(const LocalizationProblem& problem,
                                   const LocalizeOptions& options, const fs::path& workspace) {
  const auto start = std::chrono::steady_clock::now();
  QueryDatabase result;
  result.workspace = workspace;
  result.colmap = ProbeColmap(options.colmap_binary);
  std::error_code ignored;
  fs::remove_all(workspace, ignored);
  CreateDirectories(workspace / "query_images");
  CreateDirectories(workspace / "logs");
  result.database = workspace / "database.db";
  fs::copy_file(problem.database, result.database, fs::copy_options::overwrite_existing);
  std::string list;
  std::map<std::string, Camera> cameras;
  for (const LocalizationQuery& query : problem.queries) {
    Check(fs::exists(query.image_path), "query ", query.id, ": no image ",
          query.image_path.string());
    fs::create_symlink(fs::absolute(query.image_path),
                       workspace / "query_images" / query.image_name);
    list += query.image_name + "\n";
    cameras[query.image_name] = query.camera;
  }
  result.query_list = workspace / "query_list.txt";
  WriteFileAtomic(result.query_list, list);
  std::vector<std::string> extract = {"feature_extractor",
                                      "--database_path",
                                      result.database.string(),
                                      "--image_path",
                                      (workspace / "query_images").string(),
                                      "--image_list_path",
                                      result.query_list.string(),
                                      "--ImageReader.camera_model",
                                      "PINHOLE",
                                      "--ImageReader.single_camera",
                                      "0",
                                      "--SiftExtraction.use_gpu",
                                      "0",
                                      "--SiftExtraction.num_threads",
                                      std::to_string(options.num_threads),
                                      "--SiftExtraction.max_num_features",
                                      std::to_string(options.max_num_features),
                                      "--SiftExtraction.first_octave",
                                      std::to_string(options.first_octave)};
  RunColmapStep(options.colmap_binary, extract, workspace / "logs" / "feature_extractor.log",
                options.verbose, &result.command_lines);
  const std::map<std::string, int64_t> ids = ReadColmapImageIds(result.database);
  for (const LocalizationQuery& query : problem.queries) {
    const auto it = ids.find(query.image_name);
    Check(it != ids.end(), "query ", query.id, ": COLMAP feature_extractor did not add ",
          query.image_name, " (see ", (workspace / "logs" / "feature_extractor.log").string(), ")");
    result.query_ids[query.image_name] = it->second;
  }
  SetColmapImageCameras(result.database, cameras);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace dnd
