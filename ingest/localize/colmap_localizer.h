// `dnd localize --method colmap`: localization with what COLMAP 3.8 offers, driven through
// ingest/colmap/colmap_runner.h (RunColmapStep).
//
//   1. vocab_tree_builder on the map's own database (no downloaded tree), cached as
//      <cache>/vocab_tree_<sha256 of the map database, the word count and COLMAP's version>.bin;
//   2. the queries' features (ingest/localize/query_features.h);
//   3. vocab_tree_retriever --num_images K with the map images as its database list and the
//      queries as its query list, so a query retrieves only map images (vocab_tree_matcher
//      indexes every image of the database, queries included, so its K best could be other
//      queries); the K retrieved per query become the match list (retrieval.txt parsed from
//      its log, pairs.txt);
//   4. matches_importer --match_type pairs on that list (SIFT matching and geometric
//      verification of exactly the query-to-map pairs);
//   5. image_registrator on the fixed map: each query by PnP + RANSAC (abs_pose_max_error 12 px,
//      >= 30 inliers, COLMAP's defaults) and pose-only refinement; the query shares its
//      sensor's map camera, so its intrinsics are not refined.
// The map is not bundle-adjusted: COLMAP 3.8's bundle_adjuster cannot hold the map fixed while
// refining only the queries, and moving the map would move the world the known poses are in.
#pragma once

#include <filesystem>
#include <vector>

#include "ingest/localize/localization_map.h"
#include "ingest/localize/localize_options.h"
#include "ingest/localize/localized_poses.h"
#include "util/provenance.h"

namespace dnd {

// Timing and remarks of a localization run.
struct LocalizationRun {
  double seconds_vocab_tree = 0;
  // Time of the per-query work (extraction, retrieval, matching, registration) over all queries.
  double seconds_queries = 0;
  std::vector<std::string> notes;
};

// Retrieval of one query from a vocab_tree_retriever log: image names, best first.
using RetrievalLists = std::map<std::string, std::vector<std::string>>;

// Parses the log of vocab_tree_retriever ("Querying for image NAME [i/N]" lines followed by
// "image_id=ID, image_name=NAME, score=S" lines); throws dnd::Error naming the log when a
// result line comes before any query line.
RetrievalLists ParseRetrievalLog(const std::filesystem::path& log);

// Localizes the problem's queries with COLMAP in `workspace`; appends every command line and
// COLMAP's version to `provenance`.
std::vector<LocalizedPose> LocalizeWithColmap(const LocalizationProblem& problem,
                                              const LocalizeOptions& options,
                                              const std::filesystem::path& workspace,
                                              LocalizationRun* run, Provenance* provenance);

}  // namespace dnd
