// `dnd localize`: the split's test frames localized against a map built from its train frames
// (ingest/localize/localization_map.h), by COLMAP (colmap_localizer.h) or by retrieval and
// OpenCV PnP (pnp_localizer.h), scored against the known poses after the estimate
// (localization_scoring.h).
//
// Output folder LOC:
//   poses.jsonl      one line per query (ingest/localize/localized_poses.h)
//   summary.json     the score (ingest/localize/localization_scoring.h)
//   provenance.json  command, options, input hashes, every COLMAP command line and version
//   colmap/          the COLMAP workspace (ingest/localize/query_features.h)
#pragma once

#include <filesystem>

#include "ingest/localize/localization_scoring.h"
#include "ingest/localize/localize_options.h"

namespace dnd {

// What Localize() found.
struct LocalizeSummary {
  LocalizationScore score;
  double seconds_per_query = 0;
  double seconds_total = 0;
};

// Runs the localization; throws dnd::Error naming the file, image or step on bad input or a
// failed COLMAP step (poses.jsonl and summary.json are then not written).
LocalizeSummary Localize(const LocalizeOptions& options);

}  // namespace dnd
