#include "ingest/sparsify/sparse_variant.h"

#include "core_io/depth_io.h"
#include "ingest/sparsify/uniform_subsample.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/provenance.h"

namespace dnd {

void CheckSparseVariantName(const std::string& variant) {
  dnd::Check(!variant.empty(), "sparsify: --variant is required");
  dnd::Check(IsFileNameSafe(variant), "sparsify: variant name '", variant,
             "' must be file-name safe ([A-Za-z0-9._-]+)");
  dnd::Check(variant != "sparse" && variant != "gt" && variant != "gt_confidence",
             "sparsify: variant name '", variant, "' is reserved");
}

void CheckVariantIsNew(const std::filesystem::path& split_dir, const SplitInfo& info,
                       const std::string& variant, bool overwrite) {
  if (info.sparse_variants.count(variant) != 0 && !overwrite) {
    Fail(split_dir.string(), ": sparse variant '", variant,
         "' exists already (pass --overwrite to replace it)");
  }
}

void UniformVariantOptions::Check() const {
  CheckSparseVariantName(variant);
  dnd::Check(!from.empty(), "sparsify: --from must be sparse, gt or a variant name");
  dnd::Check(from != variant, "sparsify: a variant cannot be derived from itself");
  dnd::Check(num_points > 0, "sparsify: --uniform must be > 0, got ", num_points);
  dnd::Check(seed >= 0, "sparsify: --seed must be >= 0, got ", seed);
  DepthFormatExtension(encoding.format);  // throws for unknown formats
}

UniformVariantSummary AddUniformSparseVariant(const std::filesystem::path& split_dir,
                                              const UniformVariantOptions& options) {
  options.Check();
  Split split = ReadSplit(split_dir);
  SplitInfo& info = split.info;
  CheckVariantIsNew(split_dir, info, options.variant, options.overwrite);
  std::string scale = "metric";
  if (options.from == "sparse") {
    scale = info.sparse_scale;
  } else if (options.from != "gt") {
    const auto it = info.sparse_variants.find(options.from);
    Check(it != info.sparse_variants.end(), split_dir.string(), ": --from '", options.from,
          "' is neither sparse, gt nor a sparse variant of this split");
    scale = it->second.scale;
  }
  const auto encoding_it = info.encodings.find(options.from);
  DepthEncoding source_encoding;
  source_encoding.format = "auto";
  if (encoding_it != info.encodings.end()) source_encoding = encoding_it->second;

  const std::string folder = "sparse/" + options.variant;
  const std::string pattern = folder + "/{id}" + DepthFormatExtension(options.encoding.format);
  CreateDirectories(split.dir / folder);

  UniformVariantSummary summary;
  Progress progress("sparsify " + options.variant, static_cast<int64_t>(split.frames.size()));
  for (FrameRecord& frame : split.frames) {
    std::string source_path;
    if (options.from == "sparse") {
      source_path = frame.sparse;
    } else if (options.from == "gt") {
      source_path = frame.gt;
    } else {
      const auto it = frame.sparse_variants.find(options.from);
      if (it != frame.sparse_variants.end()) source_path = it->second;
    }
    frame.sparse_variants.erase(options.variant);
    if (source_path.empty()) {
      ++summary.frames_without_source;
      progress.Advance();
      continue;
    }
    DepthMap source;
    try {
      source = ReadDepth(split.Resolve(source_path), source_encoding, frame.camera.width,
                         frame.camera.height);
    } catch (const Error& error) {
      Fail("frame ", frame.id, ": ", error.what());
    }
    int64_t available = 0;
    const DepthMap sampled = SubsampleUniform(
        source, options.num_points, static_cast<uint64_t>(options.seed), frame.id, &available);
    if (available < options.num_points) ++summary.frames_with_fewer_points;
    const std::string relative = ExpandIdPattern(pattern, frame.id);
    WriteDepth(split.Resolve(relative), sampled, options.encoding);
    frame.sparse_variants[options.variant] = relative;
    summary.points_written += CountValidDepth(sampled);
    ++summary.frames_written;
    progress.Advance();
  }
  progress.Finish();

  SparseVariant variant;
  variant.path_pattern = pattern;
  variant.source = "uniform";
  variant.scale = scale;
  variant.num_points = options.num_points;
  variant.seed = options.seed;
  variant.derived_from = options.from;
  info.sparse_variants[options.variant] = variant;
  info.encodings[options.variant] = options.encoding;

  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"from", options.from},
                        {"uniform", std::to_string(options.num_points)},
                        {"seed", std::to_string(options.seed)},
                        {"variant", options.variant},
                        {"format", options.encoding.format}};
  provenance.AddInputHash("split", split.dir.string(), SplitHash(split.dir));
  provenance.notes.push_back(StrCat(
      "frames written ", summary.frames_written, ", without source ", summary.frames_without_source,
      ", with fewer points than requested ", summary.frames_with_fewer_points));
  provenance.WriteToDirectory(split.dir / folder);
  WriteSplit(split.dir, info, split.frames);
  return summary;
}

}  // namespace dnd
