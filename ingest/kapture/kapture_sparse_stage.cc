#include "ingest/kapture/kapture_sparse_stage.h"

#include <chrono>
#include <cmath>
#include <mutex>

#include "core/projection.h"
#include "core_io/depth_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd::kapture {

namespace fs = std::filesystem;

// Adds the points of `image` observed on `mask` to `dynamic`.
void CollectDynamicPoints(const ColmapImage& image, const InstanceMask& mask,
                          std::set<int64_t>* dynamic) {
  for (const ColmapPoint2D& p : image.points2d) {
    const int x = static_cast<int>(p.xy.x()), y = static_cast<int>(p.xy.y());
    if (p.point3d_id >= 0 && x >= 0 && y >= 0 && x < mask.width && y < mask.height &&
        mask.at(x, y) > 0) {
      dynamic->insert(p.point3d_id);
    }
  }
}

// Adds the points with short tracks or small triangulation angles to `dropped`; returns their
// number (points already in `dropped` are not counted).
int64_t DropWeakPoints(const ColmapModel& model, const KaptureIngestOptions& options,
                       std::set<int64_t>* dropped) {
  int64_t weak = 0;
  for (const auto& [id, point] : model.points3d) {
    if (dropped->count(id) != 0) continue;
    if (static_cast<int>(point.track.size()) < options.min_track_length ||
        MaxTriangulationAngleDeg(model, point) < options.min_triangulation_angle_deg) {
      dropped->insert(id);
      ++weak;
    }
  }
  return weak;
}

// Tracks and all points of `model` without the `dropped` points.
void TracksFromModel(const ColmapModel& model, const std::set<int64_t>& dropped,
                     SparseInputs* inputs) {
  for (const auto& [id, image] : model.images) {
    std::vector<Eigen::Vector3d>& track = inputs->tracks[image.name];
    for (const ColmapPoint2D& p : image.points2d) {
      if (p.point3d_id >= 0 && dropped.count(p.point3d_id) == 0) {
        track.push_back(model.points3d.at(p.point3d_id).xyz);
      }
    }
  }
  for (const auto& [id, point] : model.points3d) {
    if (dropped.count(id) == 0) inputs->all_points.push_back(point.xyz);
  }
}

// Runs COLMAP on the written rgb images (`frames`: the written frames in candidate order).
fs::path BuildModelWithColmap(const IngestContext& ctx,
                              const std::vector<const FrameRecord*>& frames,
                              KaptureIngestSummary* summary, Provenance* provenance) {
  const KaptureIngestOptions& options = ctx.options;
  std::vector<ColmapInputImage> images;
  for (const FrameRecord* frame : frames) {
    if (options.map_images == "train" && frame->partition != Partition::kTrain) continue;
    images.push_back(
        {frame->id + ".png", ctx.camera_index.at(frame->sensor_id), *frame->cam_from_world});
  }
  ColmapRunnerOptions colmap = options.colmap;
  if (!options.matcher.empty()) {
    colmap.matcher = options.matcher;
  } else {
    colmap.matcher = ctx.timed ? "sequential" : (images.size() <= 60 ? "exhaustive" : "spatial");
  }
  if (colmap.matcher == "spatial") {
    colmap.spatial_ignore_z =
        options.world_up && std::abs(std::abs(options.world_up->z()) - 1.0) < 1e-9;
  }
  colmap.num_threads = options.num_threads;
  ColmapRunResult result = BuildMetricModel(options.out / "rgb", ctx.colmap_cameras, images,
                                            options.out / "colmap", colmap);
  summary->colmap_seconds = result.seconds;
  for (const std::string& line : result.command_lines) provenance->commands.push_back(line);
  provenance->versions["colmap"] = result.info.version;
  provenance->notes.push_back("colmap: " + result.info.banner);
  for (const std::string& note : result.notes) summary->notes.push_back(note);
  summary->notes.push_back(StrCat("COLMAP (", colmap.matcher, " matching, ", images.size(),
                                  " images): ", result.num_points, " points in ", result.seconds,
                                  " s"));
  return result.model_dir;
}

// Fills the model reference and counters of `inputs` for the COLMAP model at `model_dir`.
void SetModelReference(const IngestContext& ctx, const fs::path& model_dir,
                       const ColmapModel& model, const std::set<int64_t>& dropped, int64_t weak,
                       SparseInputs* inputs, Provenance* provenance) {
  inputs->weak_points_dropped = weak;
  inputs->model_points = static_cast<int64_t>(model.points3d.size());
  inputs->dynamic_points_dropped = static_cast<int64_t>(dropped.size()) - weak;
  ModelReference reference;
  reference.path = RelativeOrAbsolute(model_dir, ctx.options.out);
  reference.sha256 = ColmapModelHash(model_dir);
  reference.kind = "sfm";
  inputs->reference = reference;
  provenance->AddInputHash("colmap_model", reference.path, reference.sha256);
  inputs->sparse_source = "sfm";
  inputs->model_kind = "sfm (COLMAP sparse, no dense MVS)";
}

// Tracks of the capture's own points3d/observations for the images `name_of_path` (record path
// -> image name).
void TracksFromKapture(const IngestContext& ctx,
                       const std::map<std::string, std::string>& name_of_path,
                       SparseInputs* inputs) {
  Check(!ctx.capture.points3d.empty(), ctx.options.input.string(),
        ": --sparse-source kapture needs reconstruction/points3d.txt");
  for (const KaptureObservation& observation : ctx.capture.observations) {
    for (const auto& [image_path, feature] : observation.features) {
      const auto it = name_of_path.find(image_path);
      if (it != name_of_path.end())
        inputs->tracks[it->second].push_back(ctx.capture.points3d[observation.point3d_id]);
    }
  }
  inputs->all_points = ctx.capture.points3d;
  inputs->sparse_source = "kapture_points3d";
  inputs->model_kind = "kapture points3d";
}

// Stage 3 of one written frame: sparse depth.
void WriteSparseDepth(const IngestContext& ctx, const SparseInputs& inputs, FrameWork& w) {
  FrameRecord& frame = w.frame;
  ProjectionOptions projection;
  projection.drop_on_person = true;
  const std::vector<Eigen::Vector3d>* points = &inputs.all_points;
  static const std::vector<Eigen::Vector3d> kEmpty;
  if (ctx.options.sparse_points == "track") {
    const auto it = inputs.tracks.find(frame.id + ".png");
    points = it == inputs.tracks.end() ? &kEmpty : &it->second;
  } else {
    projection.splat_radius_px = ctx.options.sparse_splat_radius_px;
  }
  ProjectionStats stats;
  const DepthMap sparse = ProjectPointsToDepth(*points, *frame.cam_from_world, frame.camera,
                                               w.has_mask ? &w.mask : nullptr, projection, &stats);
  frame.sparse = "sparse/" + frame.id + ctx.depth_ext;
  WriteDepth(ctx.options.out / frame.sparse, sparse, ctx.encoding);
  frame.stats.num_sparse = stats.num_written;
  frame.extra["sparse_stats"] = {
      {"input", stats.num_input},
      {"on_person", stats.num_on_person},
      {"occluded", stats.num_occluded},
      {"out_of_view", stats.num_out_of_view},
      {"density", static_cast<double>(stats.num_written) /
                      static_cast<double>(frame.camera.width * frame.camera.height)}};
  if (stats.num_written > 0) ++w.counters.with_sparse;
  if (stats.num_written > 100) ++w.counters.over_100_sparse;
  w.counters.sparse_points += stats.num_written;
}

// Copies the model's kind and point counts of `inputs` into `summary`.
void CopyModelCounts(const SparseInputs& inputs, KaptureIngestSummary* summary) {
  summary->model_points = inputs.model_points;
  summary->dynamic_points_dropped = inputs.dynamic_points_dropped;
  summary->weak_points_dropped = inputs.weak_points_dropped;
  summary->model_kind = inputs.model_kind;
}

namespace {

// Writes rgb/<id>.png of every frame (COLMAP's input: the model is built on the undistorted
// images) and runs COLMAP on them; returns the model folder.
fs::path BuildModelOnWrittenImages(IngestContext& ctx, KaptureIngestSummary* summary,
                                   Provenance* provenance) {
  CreateFrameFolders(ctx.options.out);
  const auto start = std::chrono::steady_clock::now();
  std::vector<FrameWork> work = IngestAllFrames(ctx, true, "images for COLMAP");
  summary->frames_seconds = SecondsSince(start);
  std::vector<const FrameRecord*> frames;
  for (const FrameWork& w : work) {
    CountStatus(w.status, summary);
    if (w.status == FrameStatus::kWritten) frames.push_back(&w.frame);
  }
  CheckSomeFrameWritten(ctx, *summary);
  return BuildModelWithColmap(ctx, frames, summary, provenance);
}

// Returns the points of `model` that an image observes on its person mask. The masks are read
// one at a time per thread (a 60k-image capture does not fit in memory at once); a bad mask
// counts as none, as in the frame stage.
std::set<int64_t> DynamicPoints(const IngestContext& ctx, const ColmapModel& model) {
  std::map<std::string, const Candidate*> by_name;
  for (const Candidate& c : ctx.candidates) by_name[c.id + ".png"] = &c;
  std::vector<const ColmapImage*> images;
  for (const auto& [id, image] : model.images) {
    if (by_name.count(image.name) != 0) images.push_back(&image);
  }
  std::set<int64_t> dropped;
  std::mutex mutex;
  RunParallel(
      images.size(), ctx.options.num_threads,
      [&](size_t i) {
        const Candidate& c = *by_name.at(images[i]->name);
        const Camera& raw = ctx.raw_cameras.at(c.sensor_id);
        InstanceMask mask;
        bool binary = false, missing = false;
        try {
          if (!ReadUndistortedMask(ctx, c, raw.width, raw.height, &mask, &binary, &missing))
            return;
        } catch (const Error&) {
          return;
        }
        std::set<int64_t> dynamic;
        CollectDynamicPoints(*images[i], mask, &dynamic);
        std::lock_guard<std::mutex> lock(mutex);
        dropped.insert(dynamic.begin(), dynamic.end());
      },
      "masks of model images");
  return dropped;
}

// Returns `model` without the `dropped` points; their observations are unset.
ColmapModel WithoutPoints(const ColmapModel& model, const std::set<int64_t>& dropped) {
  ColmapModel out = model;
  for (int64_t id : dropped) out.points3d.erase(id);
  for (auto& [id, image] : out.images) {
    for (ColmapPoint2D& p : image.points2d) {
      if (p.point3d_id >= 0 && dropped.count(p.point3d_id) != 0) p.point3d_id = -1;
    }
  }
  return out;
}

}  // namespace

StaticModel BuildStaticModel(IngestContext& ctx, KaptureIngestSummary* summary,
                             Provenance* provenance) {
  const KaptureIngestOptions& options = ctx.options;
  StaticModel result;
  if (options.sparse == "kapture") {
    Check(!ctx.capture.points3d.empty(), options.input.string(),
          ": --sparse-source kapture needs reconstruction/points3d.txt");
    result.inputs.sparse_source = "kapture_points3d";
    result.inputs.model_kind = "kapture points3d";
  }
  if (options.sparse != "colmap") return result;
  fs::path model_dir = options.colmap_model;
  if (model_dir.empty()) {
    model_dir = BuildModelOnWrittenImages(ctx, summary, provenance);
    result.wrote_rgb = true;
  } else {
    summary->notes.push_back("reused COLMAP model " + model_dir.string());
  }
  const ColmapModel model = ReadColmapModel(model_dir);
  std::set<int64_t> dropped;
  if (options.drop_dynamic_points) dropped = DynamicPoints(ctx, model);
  const int64_t weak = DropWeakPoints(model, options, &dropped);
  SetModelReference(ctx, model_dir, model, dropped, weak, &result.inputs, provenance);
  result.colmap = WithoutPoints(model, dropped);
  return result;
}

SparseInputs SparseInputsForFrames(const IngestContext& ctx, const ColmapModel* static_model,
                                   int64_t begin, int64_t end) {
  SparseInputs inputs;
  if (ctx.options.sparse == "colmap") {
    Check(static_model != nullptr, "SparseInputsForFrames: --sparse-source colmap needs the model");
    TracksFromModel(*static_model, {}, &inputs);
  } else if (ctx.options.sparse == "kapture") {
    std::map<std::string, std::string> name_of_path;
    for (int64_t k = begin; k < end; ++k) {
      const Candidate& c = ctx.candidates[ctx.order[k]];
      name_of_path[c.record->path] = c.id + ".png";
    }
    TracksFromKapture(ctx, name_of_path, &inputs);
  }
  return inputs;
}

void IngestFrameWithSparse(IngestContext& ctx, const SparseInputs& inputs, FrameWork& w,
                           bool rgb_written) {
  IngestFrame(ctx, w, false, rgb_written);
  if (w.status != FrameStatus::kWritten || ctx.options.sparse == "none") return;
  const auto start = std::chrono::steady_clock::now();
  WriteSparseDepth(ctx, inputs, w);
  w.sparse_seconds = SecondsSince(start);
}

}  // namespace dnd::kapture
