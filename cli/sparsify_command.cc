#include <cstdio>

#include "cli/commands.h"
#include "ingest/sparsify/sparse_variant.h"
#include "util/error.h"
#include "util/option_parser.h"

namespace dnd {

int RunSparsifyCommand(const CommandArgs& args) {
  UniformVariantOptions options;
  std::string split_dir;
  std::string format = "tiff";
  double scale = 0.0;
  OptionParser parser(
      "dnd sparsify --split S --from sparse|gt|VARIANT --uniform N --seed K --sparse-variant NAME",
      "Add a named sparse variant of N uniformly chosen points per frame to any split.");
  parser.AddString("split", &split_dir, "The split folder (rewritten in place).", true);
  parser.AddString("from", &options.from, "Source: sparse, gt or an existing variant name.");
  parser.AddInt("uniform", &options.num_points, "Points per frame.", true);
  parser.AddInt("seed", &options.seed, "Seed of the random choice (combined with each frame id).");
  parser.AddString("sparse-variant", &options.variant, "Name of the new sparse variant.", true);
  parser.AddAlias("variant", "sparse-variant");
  parser.AddChoice("format", &format, {"tiff", "exr", "png16", "npy"},
                   "Depth encoding of the written files.");
  parser.AddDouble("scale", &scale, "Values per metre for png16 (e.g. 5000).");
  parser.AddFlag("overwrite", &options.overwrite, "Replace a variant of the same name.");
  if (!parser.Parse(args)) return 0;
  options.encoding.format = format;
  options.encoding.scale = scale;
  Check(format != "png16" || scale > 0, "sparsify: --format png16 needs --scale");
  const UniformVariantSummary summary = AddUniformSparseVariant(split_dir, options);
  std::printf(
      "%s: variant %s: %lld frames written, %lld points, %lld frames without %s (skipped), "
      "%lld frames with fewer than %lld points (all kept)\n",
      split_dir.c_str(), options.variant.c_str(), static_cast<long long>(summary.frames_written),
      static_cast<long long>(summary.points_written),
      static_cast<long long>(summary.frames_without_source), options.from.c_str(),
      static_cast<long long>(summary.frames_with_fewer_points),
      static_cast<long long>(options.num_points));
  return 0;
}

}  // namespace dnd
