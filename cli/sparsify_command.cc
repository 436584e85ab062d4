#include <cstdio>
#include <string>

#include "cli/commands.h"
#include "ingest/sparsify/model_sparsify.h"
#include "ingest/sparsify/sparse_variant.h"
#include "util/error.h"
#include "util/option_parser.h"

namespace dnd {

int RunSparsifyCommand(const CommandArgs& args) {
  UniformVariantOptions options;
  ModelVariantOptions model;
  std::string split_dir;
  std::string format = "tiff";
  std::string model_dir, poses;
  double scale = 0.0;
  bool from_model = false;
  int64_t uniform = 0;
  OptionParser parser(
      "dnd sparsify --split S (--from sparse|gt|VARIANT --uniform N | --from-model [--poses "
      "LOC/poses.jsonl] [--rotate-deg A]) [--seed K] --sparse-variant NAME",
      "Add a named sparse variant to a split: N uniformly chosen points per frame of an existing "
      "depth, or (--from-model) the split's COLMAP map points projected with the known pose, the "
      "pose `dnd localize` estimated (--poses), or the known pose rotated by --rotate-deg about a "
      "seeded random axis. --from-model chooses the points by visibility: those observed by the "
      "query's retrieved map images (or its --top-k nearest map images by known pose), without "
      "points seen on people or weakly triangulated, z-buffered in the view.");
  parser.AddString("split", &split_dir, "The split folder (rewritten in place).", true);
  parser.AddString("from", &options.from, "Source: sparse, gt or an existing variant name.");
  parser.AddInt("uniform", &uniform, "Points per frame.");
  parser.AddInt("seed", &options.seed,
                "Seed of the random choice or of the rotation axis (combined with each frame id).");
  parser.AddString("sparse-variant", &options.variant, "Name of the new sparse variant.", true);
  parser.AddAlias("variant", "sparse-variant");
  parser.AddFlag("from-model", &from_model, "Project the split's COLMAP map points with a pose.");
  parser.AddString("colmap-model", &model_dir,
                   "--from-model: the map (default: split.json model).");
  parser.AddString("poses", &poses, "--from-model: LOC/poses.jsonl of dnd localize.");
  parser.AddChoice("pose-source", &model.pose_source, {"known", "localized"},
                   "--from-model: the pose (default: localized with --poses, else known).");
  parser.AddDouble("rotate-deg", &model.rotate_deg,
                   "--from-model: turn the known pose by this many degrees (random axis, --seed).");
  parser.AddChoice("partition", &model.partition, {"test", "train", "all"},
                   "--from-model: the frames that get the variant.");
  parser.AddInt("top-k", &model.top_k,
                "--from-model: nearest map images that choose the points without a retrieval.");
  parser.AddChoice("format", &format, {"tiff", "exr", "png16", "npy"},
                   "Depth encoding of the written files.");
  parser.AddDouble("scale", &scale, "Values per metre for png16 (e.g. 5000).");
  parser.AddFlag("overwrite", &options.overwrite, "Replace a variant of the same name.");
  if (!parser.Parse(args)) return 0;
  options.encoding.format = format;
  options.encoding.scale = scale;
  Check(format != "png16" || scale > 0, "sparsify: --format png16 needs --scale");
  if (from_model) {
    Check(uniform == 0, "sparsify: --uniform and --from-model exclude each other");
    model.variant = options.variant;
    model.overwrite = options.overwrite;
    model.encoding = options.encoding;
    model.model_dir = model_dir;
    model.poses = poses;
    model.seed = options.seed;
    const ModelVariantSummary summary = AddModelSparseVariant(split_dir, model);
    std::printf(
        "%s: variant %s (pose %s%s): %lld of %lld frames written, %lld points; %lld failed to "
        "localize, %lld not in poses, %lld without known pose (no sparse input); map %lld points "
        "(%lld on people, %lld weak dropped)\n",
        split_dir.c_str(), model.variant.c_str(), model.ResolvedPoseSource().c_str(),
        model.rotate_deg > 0 ? (" rotated by " + std::to_string(model.rotate_deg) + " deg").c_str()
                             : "",
        static_cast<long long>(summary.frames_written),
        static_cast<long long>(summary.frames_considered),
        static_cast<long long>(summary.points_written),
        static_cast<long long>(summary.frames_failed),
        static_cast<long long>(summary.frames_not_in_poses),
        static_cast<long long>(summary.frames_without_known_pose),
        static_cast<long long>(summary.filter.model_points),
        static_cast<long long>(summary.filter.dynamic_points_dropped),
        static_cast<long long>(summary.filter.weak_points_dropped));
    return 0;
  }
  Check(model_dir.empty() && poses.empty() && model.rotate_deg == 0,
        "sparsify: --colmap-model, --poses and --rotate-deg need --from-model");
  Check(uniform > 0, "sparsify: --uniform N (N > 0) or --from-model is required");
  options.num_points = uniform;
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
