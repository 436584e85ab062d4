// The first step of both localization methods: a copy of the map's COLMAP database with the
// queries' SIFT features added by COLMAP's feature_extractor (the map's own extractor and
// settings), each query given the map camera with its known intrinsics and no pose prior.
//
// Workspace (LOC/colmap/):
//   database.db        the map's database plus the queries
//   query_images/      <id>.png links to the queries' rgb files (COLMAP's --image_path)
//   query_list.txt     the query image names
//   logs/<step>.log    each COLMAP step's command line and output
#pragma once

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "ingest/colmap/colmap_runner.h"
#include "ingest/localize/localization_map.h"
#include "ingest/localize/localize_options.h"

namespace dnd {

// What PrepareQueryDatabase() made.
struct QueryDatabase {
  std::filesystem::path workspace;
  std::filesystem::path database;
  std::filesystem::path query_list;
  // Query image name -> database image id.
  std::map<std::string, int64_t> query_ids;
  ColmapInfo colmap;
  std::vector<std::string> command_lines;
  double seconds = 0;
};

// Copies the map's database into `workspace` (replacing an earlier workspace) and extracts the
// queries' features into it; throws dnd::Error with COLMAP's last log line when a step fails.
QueryDatabase PrepareQueryDatabase(const LocalizationProblem& problem,
                                   const LocalizeOptions& options,
                                   const std::filesystem::path& workspace);

}  // namespace dnd
