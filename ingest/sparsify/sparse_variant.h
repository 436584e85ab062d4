// Named sparse-depth variants added to an existing split (`dnd sparsify`).
//
// A variant NAME is written to `sparse/NAME/<id><ext>` for every frame that has the source
// depth, described in split.json (`sparse_variants.NAME`: path_pattern, source "uniform",
// scale, num_points, seed, derived_from; `encodings.NAME`) and listed per frame in
// frames.jsonl (`sparse_variants.NAME`). The folder `sparse/NAME/` gets its own
// provenance.json. The split is rewritten atomically after all files are written.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "core/split.h"

namespace dnd {

// Throws dnd::Error unless `variant` is a file-name safe, unreserved variant name.
void CheckSparseVariantName(const std::string& variant);

// Throws dnd::Error naming the split when `info` has `variant` already and `overwrite` is off.
void CheckVariantIsNew(const std::filesystem::path& split_dir, const SplitInfo& info,
                       const std::string& variant, bool overwrite);

// Options of AddUniformSparseVariant().
struct UniformVariantOptions {
  // "sparse" (the default sparse files), "gt", or the name of an existing variant.
  std::string from = "sparse";
  // Points per frame.
  int64_t num_points = 200;
  // Seed of the subsampling (combined with each frame id).
  int64_t seed = 0;
  // Name of the new variant (file-name safe; not "sparse" or "gt").
  std::string variant;
  // Replace an existing variant of the same name.
  bool overwrite = false;
  // Encoding of the written files.
  DepthEncoding encoding;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// What AddUniformSparseVariant() did.
struct UniformVariantSummary {
  int64_t frames_written = 0;
  // Frames without the source depth (skipped).
  int64_t frames_without_source = 0;
  // Frames whose source had fewer valid pixels than requested (all were kept).
  int64_t frames_with_fewer_points = 0;
  // Points written over all frames.
  int64_t points_written = 0;
};

// Adds a variant of `options.num_points` uniformly subsampled points per frame to the split at
// `split_dir`; throws dnd::Error naming the split or frame on bad input.
UniformVariantSummary AddUniformSparseVariant(const std::filesystem::path& split_dir,
                                              const UniformVariantOptions& options);

}  // namespace dnd
