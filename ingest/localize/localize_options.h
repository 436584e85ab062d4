// Options of `dnd localize` (ingest/localize/localize.h runs it).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

namespace dnd {

// Options of Localize().
struct LocalizeOptions {
  std::filesystem::path split;
  // Output folder LOC (poses.jsonl, summary.json, provenance.json, colmap/ workspace).
  std::filesystem::path out;
  // colmap | pnp.
  std::string method = "colmap";
  // Map images retrieved per query.
  int top_k = 5;
  // The map (COLMAP model folder); empty: split.json's `model.path`.
  std::filesystem::path colmap_model;
  // The map's COLMAP database (features of the map images); empty: <colmap_model>/../database.db.
  std::filesystem::path colmap_database;
  std::string colmap_binary = "colmap";
  // SIFT extraction of the queries, as the kapture ingest extracts the map's (its defaults).
  int max_num_features = 2048;
  int first_octave = 0;
  // colmap: visual words of the vocabulary tree built on the map (0: the map's descriptor count
  // / 64, rounded down to a power of two, within [256, 65536]).
  int vocab_words = 0;
  // Where vocabulary trees are cached by hash; empty: <colmap_database>/../vocab_tree_cache.
  std::filesystem::path vocab_cache;
  // pnp: visual words of the bag-of-words (OpenCV k-means over a sample of the map's SIFT).
  int bow_words = 256;
  // pnp: Lowe ratio, RANSAC reprojection threshold (px), iterations, minimum inliers (COLMAP's
  // abs_pose_min_num_inliers default).
  double ratio = 0.8;
  double ransac_px = 8.0;
  int ransac_iterations = 2000;
  int min_inliers = 30;
  int num_threads = 2;
  bool verbose = false;

  // Throws dnd::Error naming the first bad option.
  void Check() const;
};

}  // namespace dnd
