#include "ingest/sparsify/model_sparsify.h"

#include <map>
#include <optional>

#include "core/projection.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/colmap/colmap_model.h"
#include "ingest/localize/localized_poses.h"
#include "ingest/sparsify/pose_noise.h"
#include "ingest/sparsify/sparse_variant.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

std::string ModelVariantOptions::ResolvedPoseSource() const {
  if (!pose_source.empty()) return pose_source;
  return poses.empty() ? "known" : "localized";
}

void ModelVariantOptions::Check() const {
  CheckSparseVariantName(variant);
  const std::string source = ResolvedPoseSource();
  dnd::Check(source == "known" || source == "localized",
             "sparsify: --pose-source must be known or localized, got '", source, "'");
  dnd::Check(source != "localized" || !poses.empty(),
             "sparsify: --pose-source localized needs --poses LOC/poses.jsonl");
  dnd::Check(rotate_deg >= 0 && rotate_deg <= 180, "sparsify: --rotate-deg must be in [0, 180]");
  dnd::Check(rotate_deg == 0 || source == "known",
             "sparsify: --rotate-deg turns the known pose; it cannot be used with localized poses");
  dnd::Check(seed >= 0, "sparsify: --seed must be >= 0, got ", seed);
  dnd::Check(partition == "test" || partition == "train" || partition == "all",
             "sparsify: --partition must be test, train or all");
  dnd::Check(top_k >= 1 && top_k <= 100, "sparsify: --top-k must be in [1, 100]");
  dnd::Check(splat_radius_px >= 0 && splat_radius_px <= 20,
             "sparsify: --splat-radius must be in [0, 20]");
  DepthFormatExtension(encoding.format);  // throws for unknown formats
}

namespace {

// The pose a frame is projected with, and why it has none.
struct FramePose {
  std::optional<Rigid3d> cam_from_world;
  std::vector<std::string> support;
};

bool InPartition(const FrameRecord& frame, const std::string& partition) {
  if (frame.partition == Partition::kContext) return false;
  if (partition == "all") return true;
  return PartitionName(frame.partition) == partition;
}

}  // namespace

ModelVariantSummary AddModelSparseVariant(const fs::path& split_dir,
                                          const ModelVariantOptions& options) {
  options.Check();
  Split split = ReadSplit(split_dir);
  SplitInfo& info = split.info;
  CheckVariantIsNew(split_dir, info, options.variant, options.overwrite);
  fs::path model_dir = options.model_dir;
  if (model_dir.empty()) {
    Check(info.model.has_value() && !info.model->path.empty(), split_dir.string(),
          ": split.json names no 3D model (pass --colmap-model DIR)");
    model_dir = split.Resolve(info.model->path);
  }
  const ColmapModel raw_model = ReadColmapModel(model_dir);
  ModelVariantSummary summary;
  const ColmapModel model = FilterMapPoints(raw_model, split, options.filter, &summary.filter);

  const std::string pose_source = options.ResolvedPoseSource();
  std::map<std::string, LocalizedPose> localized;
  if (!options.poses.empty()) {
    for (LocalizedPose& pose : ReadLocalizedPoses(options.poses)) {
      Check(split.FindFrame(pose.id) >= 0, options.poses.string(), ": query ", pose.id,
            " is not a frame of ", split_dir.string());
      localized[pose.id] = std::move(pose);
    }
  }

  const std::string folder = "sparse/" + options.variant;
  const std::string pattern = folder + "/{id}" + DepthFormatExtension(options.encoding.format);
  CreateDirectories(split.dir / folder);
  ProjectionOptions projection;
  projection.drop_on_person = true;
  projection.splat_radius_px = options.splat_radius_px;

  Progress progress("sparsify " + options.variant, static_cast<int64_t>(split.frames.size()));
  for (FrameRecord& frame : split.frames) {
    progress.Advance();
    frame.sparse_variants.erase(options.variant);
    if (!InPartition(frame, options.partition)) continue;
    ++summary.frames_considered;
    const auto loc = localized.find(frame.id);
    std::optional<Rigid3d> pose;
    if (pose_source == "localized") {
      if (loc == localized.end()) {
        ++summary.frames_not_in_poses;
        continue;
      }
      if (!loc->second.ok()) {
        ++summary.frames_failed;
        continue;
      }
      pose = loc->second.cam_from_world;
    } else {
      if (!frame.cam_from_world) {
        ++summary.frames_without_known_pose;
        continue;
      }
      pose = *frame.cam_from_world;
      if (options.rotate_deg > 0) {
        pose = OrientationNoisePose(*pose, options.rotate_deg, static_cast<uint64_t>(options.seed),
                                    frame.id);
      }
    }
    std::vector<std::string> support;
    if (loc != localized.end() && !loc->second.retrieved.empty()) {
      for (const std::string& id : loc->second.retrieved) support.push_back(id + ".png");
      ++summary.frames_with_retrieved_support;
    } else if (frame.cam_from_world) {
      support = NearestMapImages(model, *frame.cam_from_world, options.top_k);
      ++summary.frames_with_nearest_support;
    } else {
      ++summary.frames_without_known_pose;
      continue;
    }
    InstanceMask mask;
    bool has_mask = false;
    if (!frame.mask.empty()) {
      try {
        mask = ReadInstanceMask(split.Resolve(frame.mask));
        has_mask = mask.width == frame.camera.width && mask.height == frame.camera.height;
      } catch (const Error&) {
        has_mask = false;
      }
    }
    ProjectionStats stats;
    const DepthMap sparse = ProjectPointsToDepth(PointsSeenBy(model, support), *pose, frame.camera,
                                                 has_mask ? &mask : nullptr, projection, &stats);
    const std::string relative = ExpandIdPattern(pattern, frame.id);
    WriteDepth(split.Resolve(relative), sparse, options.encoding);
    frame.sparse_variants[options.variant] = relative;
    summary.points_written += stats.num_written;
    ++summary.frames_written;
  }
  progress.Finish();

  SparseVariant variant;
  variant.path_pattern = pattern;
  variant.source = pose_source == "localized" ? "localized_sfm" : "sfm";
  variant.scale = info.sparse_scale;
  variant.seed = options.rotate_deg > 0 ? options.seed : -1;
  variant.pose_source = options.rotate_deg > 0 ? "known_rotated" : pose_source;
  variant.pose_rotation_deg = options.rotate_deg;
  info.sparse_variants[options.variant] = variant;
  info.encodings[options.variant] = options.encoding;

  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = {{"from_model", model_dir.string()},
                        {"poses", options.poses.string()},
                        {"pose_source", variant.pose_source},
                        {"rotate_deg", StrCat(options.rotate_deg)},
                        {"seed", std::to_string(options.seed)},
                        {"partition", options.partition},
                        {"top_k", std::to_string(options.top_k)},
                        {"splat_radius_px", StrCat(options.splat_radius_px)},
                        {"variant", options.variant},
                        {"format", options.encoding.format}};
  provenance.AddInputHash("colmap_model", model_dir.string(), ColmapModelHash(model_dir));
  if (!options.poses.empty()) provenance.AddInputFile("poses", options.poses);
  provenance.notes.push_back(StrCat(
      "frames considered ", summary.frames_considered, ", written ", summary.frames_written,
      ", failed to localize ", summary.frames_failed, ", not in poses ",
      summary.frames_not_in_poses, ", without known pose ", summary.frames_without_known_pose));
  provenance.notes.push_back(StrCat("map points ", summary.filter.model_points,
                                    ", dropped on people ", summary.filter.dynamic_points_dropped,
                                    ", weak ", summary.filter.weak_points_dropped));
  provenance.WriteToDirectory(split.dir / folder);
  WriteSplit(split.dir, info, split.frames);
  return summary;
}

}  // namespace dnd
