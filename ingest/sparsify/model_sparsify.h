// `dnd sparsify --from-model`: a named sparse variant projected from the split's 3D model (its
// COLMAP map) with a chosen pose, for the localization experiment (issue 16) and the
// orientation-noise sweep (issue 14):
//   known          the frame's known pose (`known_pose_same_map`)
//   localized      the pose `dnd localize` estimated (LOC/poses.jsonl); frames that failed to
//                  localize get no sparse input and are counted
//   known_rotated  the known pose turned by --rotate-deg about a seeded random axis through the
//                  camera centre (ingest/sparsify/pose_noise.h)
// The points are chosen by the visibility rule of ingest/sparsify/visible_map_points.h, the same
// for every pose source, so two arms differ only in the pose.
//
// Writes sparse/NAME/<id><ext> for each frame that got a pose, `sparse_variants.NAME` in
// split.json (source "localized_sfm" or "sfm", pose_source, pose_rotation_deg, seed) and in
// frames.jsonl, and sparse/NAME/provenance.json; the split is rewritten atomically at the end.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/split.h"
#include "ingest/sparsify/visible_map_points.h"

namespace dnd {

// Options of AddModelSparseVariant().
struct ModelVariantOptions {
  // Name of the new variant (file-name safe).
  std::string variant;
  bool overwrite = false;
  DepthEncoding encoding;
  // The COLMAP model; empty: split.json's `model.path`.
  std::filesystem::path model_dir;
  // LOC/poses.jsonl of `dnd localize` (its retrieved images choose the points; needed for
  // pose_source localized).
  std::filesystem::path poses;
  // known | localized | "" (localized when `poses` is given, else known).
  std::string pose_source;
  // Turn the known pose by this many degrees (0: not at all) about a random axis drawn with
  // `seed`.
  double rotate_deg = 0;
  int64_t seed = 0;
  // test | train | all: the frames that get the variant.
  std::string partition = "test";
  // Support images when a frame has no retrieval: the K nearest map images by the known pose.
  int top_k = 5;
  // z-buffer disc radius of the projection (the ingest's --sparse-splat-radius default).
  double splat_radius_px = 2.0;
  MapPointFilterOptions filter;

  // Returns the pose source after the default is applied.
  std::string ResolvedPoseSource() const;
  // Throws dnd::Error when an option is out of range or inconsistent.
  void Check() const;
};

// What AddModelSparseVariant() did.
struct ModelVariantSummary {
  int64_t frames_considered = 0;
  int64_t frames_written = 0;
  // pose_source localized: frames whose localization failed, and frames absent from poses.jsonl.
  int64_t frames_failed = 0;
  int64_t frames_not_in_poses = 0;
  // Frames without a known pose (needed for known, known_rotated and nearest-image support).
  int64_t frames_without_known_pose = 0;
  // Frames whose support came from the retrieval / from the nearest map images.
  int64_t frames_with_retrieved_support = 0;
  int64_t frames_with_nearest_support = 0;
  int64_t points_written = 0;
  MapPointFilterStats filter;
};

// Adds the variant to the split at `split_dir`; throws dnd::Error naming the split, file or
// frame on bad input (nothing is written to split.json then).
ModelVariantSummary AddModelSparseVariant(const std::filesystem::path& split_dir,
                                          const ModelVariantOptions& options);

}  // namespace dnd
