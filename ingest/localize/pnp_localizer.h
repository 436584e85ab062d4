// `dnd localize --method pnp`: the cross-check of the COLMAP method and its fallback where
// COLMAP's matching or registration fails. The SIFT features are COLMAP's (the map's from the
// map database, the queries' from the same feature_extractor step, ingest/localize/
// query_features.h); everything after extraction is OpenCV:
//   1. retrieval of the top K map images by bag of words (ingest/localize/bow_retrieval.h);
//   2. 2D-3D matches: each query descriptor against the descriptors of the retrieved images'
//      keypoints that observe a map point (brute-force L2, Lowe ratio --ratio), keeping per
//      query keypoint its closest match;
//   3. cv::solvePnPRansac (SOLVEPNP_AP3P minimal sets, --ransac-px, --ransac-iterations,
//      confidence 0.9999) with the query's known pinhole intrinsics, then cv::solvePnPRefineLM on
//      the inliers; the pose is accepted with at least --min-inliers inliers.
#pragma once

#include <filesystem>
#include <vector>

#include "ingest/localize/colmap_localizer.h"
#include "ingest/localize/localization_map.h"
#include "ingest/localize/localize_options.h"
#include "ingest/localize/localized_poses.h"
#include "util/provenance.h"

namespace dnd {

// Localizes the problem's queries with retrieval and OpenCV PnP in `workspace`; appends the
// feature extraction's command lines and COLMAP's version to `provenance`.
std::vector<LocalizedPose> LocalizeWithPnp(const LocalizationProblem& problem,
                                           const LocalizeOptions& options,
                                           const std::filesystem::path& workspace,
                                           LocalizationRun* run, Provenance* provenance);

}  // namespace dnd
