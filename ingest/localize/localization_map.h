// The inputs of `dnd localize`: the map (a COLMAP model and its database, built from the split's
// train frames) and the queries (the split's test frames), and the check that the map holds no
// query.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/split.h"
#include "ingest/colmap/colmap_model.h"
#include "ingest/localize/localize_options.h"

namespace dnd {

// One query: a test frame of the split. Its known pose is not here: it is read only to score.
struct LocalizationQuery {
  std::string id;
  // COLMAP image name, <id>.png.
  std::string image_name;
  std::filesystem::path image_path;
  Camera camera;
};

// What Localize() works on.
struct LocalizationProblem {
  Split split;
  std::vector<LocalizationQuery> queries;
  std::filesystem::path model_dir;
  std::filesystem::path database;
  ColmapModel map;
  // Image names of the map's database.
  std::vector<std::string> database_images;
};

// Throws dnd::Error naming the first query image that the map model or its database holds
// (`where`: the map's folder, for the message).
void CheckMapExcludesQueries(const ColmapModel& map,
                             const std::vector<std::string>& database_images,
                             const std::vector<LocalizationQuery>& queries,
                             const std::string& where);

// Reads the split, its test frames as queries and the map (options.colmap_model or the split's
// model, with its database), and checks that the map holds no query; throws dnd::Error naming
// the file or image on bad input.
LocalizationProblem LoadLocalizationProblem(const LocalizeOptions& options);

}  // namespace dnd
