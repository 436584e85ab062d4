#include <cstdio>

#include "cli/commands.h"
#include "ingest/localize/localize.h"
#include "util/option_parser.h"

namespace dnd {

int RunLocalizeCommand(const CommandArgs& args) {
  LocalizeOptions options;
  std::string split, out, model, database, cache;
  OptionParser parser(
      "dnd localize --split SPLIT --out LOC [--method colmap|pnp] [--top-k 5] [--colmap-model "
      "DIR]",
      "Localize the split's test frames against a map built from its train frames (the split's "
      "COLMAP model from `dnd ingest kapture --map-images train`, or --colmap-model): COLMAP's "
      "vocabulary-tree retrieval, matching and image_registrator (colmap), or bag-of-words "
      "retrieval and OpenCV PnP + RANSAC (pnp). Writes LOC/poses.jsonl and LOC/summary.json "
      "(errors against the known poses, read only to score, and recall bins).");
  parser.AddString("split", &split, "The split folder.", true);
  parser.AddString("out", &out, "Output folder LOC.", true);
  parser.AddChoice("method", &options.method, {"colmap", "pnp"}, "Localization method.");
  parser.AddInt("top-k", &options.top_k, "Map images retrieved per query.");
  parser.AddString("colmap-model", &model, "The map (default: the split's model).");
  parser.AddString("colmap-database", &database,
                   "The map's COLMAP database (default: beside the model, ../database.db).");
  parser.AddString("colmap-binary", &options.colmap_binary, "COLMAP executable.");
  parser.AddString("vocab-cache", &cache, "Folder of cached vocabulary trees.");
  parser.AddInt("vocab-words", &options.vocab_words, "colmap: words of the tree (0: auto).");
  parser.AddInt("bow-words", &options.bow_words, "pnp: words of the bag of words.");
  parser.AddInt("max-features", &options.max_num_features, "SIFT features per query.");
  parser.AddInt("min-inliers", &options.min_inliers, "pnp: least inliers of an accepted pose.");
  parser.AddDouble("ransac-px", &options.ransac_px, "pnp: RANSAC reprojection threshold (px).");
  parser.AddInt("threads", &options.num_threads, "Threads of COLMAP's steps.");
  parser.AddFlag("verbose", &options.verbose, "Print COLMAP's output.");
  if (!parser.Parse(args)) return 0;
  options.split = split;
  options.out = out;
  options.colmap_model = model;
  options.colmap_database = database;
  options.vocab_cache = cache;
  const LocalizeSummary summary = Localize(options);
  const LocalizationScore& s = summary.score;
  std::printf(
      "%s: %s: %lld queries, %lld localized, %lld failed; median error %.3f deg, %.3f m; "
      "%.2f s per query, %.1f s in all\n",
      out.c_str(), options.method.c_str(), static_cast<long long>(s.queries),
      static_cast<long long>(s.localized), static_cast<long long>(s.failed),
      s.median_rotation_error_deg, s.median_position_error_m, summary.seconds_per_query,
      summary.seconds_total);
  std::printf("  recall (kapture bins):");
  for (const RecallBin& bin : s.recall_kapture)
    std::printf(" (%.2f m, %.0f deg) %.1f %%", bin.max_position_m, bin.max_rotation_deg,
                100 * bin.recall);
  std::printf("\n  recall (NAVER LABS bins):");
  for (const RecallBin& bin : s.recall_naver)
    std::printf(" (%.2f m, %.0f deg) %.1f %%", bin.max_position_m, bin.max_rotation_deg,
                100 * bin.recall);
  std::printf("\n");
  return 0;
}

}  // namespace dnd
