#include "ingest/localize/localization_map.h"

#include <set>

#include "ingest/colmap/colmap_database.h"
#include "util/error.h"

namespace dnd {

namespace fs = std::filesystem;

void CheckMapExcludesQueries(const ColmapModel& map,
                             const std::vector<std::string>& database_images,
                             const std::vector<LocalizationQuery>& queries,
                             const std::string& where) {
  std::set<std::string> names(database_images.begin(), database_images.end());
  for (const auto& [id, image] : map.images) names.insert(image.name);
  for (const LocalizationQuery& query : queries) {
    if (names.count(query.image_name) != 0) {
      Fail(where, ": the map contains query image ", query.image_name,
           " (a test frame); build the map from the train frames only (dnd ingest kapture "
           "--map-images train) or pass one with --colmap-model");
    }
  }
}

LocalizationProblem LoadLocalizationProblem(const LocalizeOptions& options) {
  LocalizationProblem problem;
  problem.split = ReadSplit(options.split);
  const Split& split = problem.split;
  for (const FrameRecord& frame : split.frames) {
    if (frame.partition != Partition::kTest) continue;
    Check(frame.camera.IsPinhole(), options.split.string(), ": query ", frame.id, " has a ",
          CameraModelName(frame.camera.model),
          " camera; localize needs undistorted "
          "pinhole frames");
    problem.queries.push_back(
        {frame.id, frame.id + ".png", split.Resolve(frame.rgb), frame.camera});
  }
  Check(!problem.queries.empty(), options.split.string(), ": no test frames to localize");
  problem.model_dir = options.colmap_model;
  if (problem.model_dir.empty()) {
    Check(split.info.model.has_value() && !split.info.model->path.empty(), options.split.string(),
          ": split.json names no 3D model (pass --colmap-model DIR)");
    problem.model_dir = split.Resolve(split.info.model->path);
  }
  problem.map = ReadColmapModel(problem.model_dir);
  CheckMapExcludesQueries(problem.map, {}, problem.queries, problem.model_dir.string());
  problem.database = options.colmap_database.empty()
                         ? problem.model_dir.parent_path() / "database.db"
                         : options.colmap_database;
  Check(fs::exists(problem.database), problem.database.string(),
        ": no COLMAP database beside the map (pass --colmap-database FILE)");
  for (const auto& [name, id] : ReadColmapImageIds(problem.database))
    problem.database_images.push_back(name);
  CheckMapExcludesQueries(problem.map, problem.database_images, problem.queries,
                          problem.model_dir.string());
  return problem;
}

}  // namespace dnd
