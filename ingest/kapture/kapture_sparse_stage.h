// Stages 2 and 3 of a kapture ingest: the 3D points that sparse depth projects (a COLMAP model
// built or reused, without the points seen on people and the weak ones; or the capture's own
// points3d), and the sparse depth of one frame. Internal to ingest/kapture/.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/split.h"
#include "ingest/colmap/colmap_model.h"
#include "ingest/kapture/kapture_frame_stage.h"
#include "ingest/kapture/kapture_ingest_context.h"
#include "util/provenance.h"

namespace dnd::kapture {

// The 3D points that sparse depth projects.
struct SparseInputs {
  std::string sparse_source = "none";
  // image name (<id>.png) -> world points of its track; and all points.
  std::map<std::string, std::vector<Eigen::Vector3d>> tracks;
  std::vector<Eigen::Vector3d> all_points;
  std::optional<ModelReference> reference;
  int64_t model_points = 0;
  int64_t dynamic_points_dropped = 0;
  int64_t weak_points_dropped = 0;
  std::string model_kind;
};

// Adds the points of `image` observed on `mask` to `dynamic`.
void CollectDynamicPoints(const ColmapImage& image, const InstanceMask& mask,
                          std::set<int64_t>* dynamic);

// Adds the points with short tracks or small triangulation angles to `dropped`; returns their
// number (points already in `dropped` are not counted).
int64_t DropWeakPoints(const ColmapModel& model, const KaptureIngestOptions& options,
                       std::set<int64_t>* dropped);

// Tracks and all points of `model` without the `dropped` points.
void TracksFromModel(const ColmapModel& model, const std::set<int64_t>& dropped,
                     SparseInputs* inputs);

// Runs COLMAP on the written rgb images (`frames`: the written frames in candidate order).
std::filesystem::path BuildModelWithColmap(const IngestContext& ctx,
                                           const std::vector<const FrameRecord*>& frames,
                                           KaptureIngestSummary* summary, Provenance* provenance);

// Fills the model reference and counters of `inputs` for the COLMAP model at `model_dir`.
void SetModelReference(const IngestContext& ctx, const std::filesystem::path& model_dir,
                       const ColmapModel& model, const std::set<int64_t>& dropped, int64_t weak,
                       SparseInputs* inputs, Provenance* provenance);

// Tracks of the capture's own points3d/observations for the images `name_of_path` (record path
// -> image name).
void TracksFromKapture(const IngestContext& ctx,
                       const std::map<std::string, std::string>& name_of_path,
                       SparseInputs* inputs);

// Stage 3 of one written frame: sparse depth.
void WriteSparseDepth(const IngestContext& ctx, const SparseInputs& inputs, FrameWork& w);

// Copies the model's kind and point counts of `inputs` into `summary`.
void CopyModelCounts(const SparseInputs& inputs, KaptureIngestSummary* summary);

// What stage 2 (BuildStaticModel) found.
struct StaticModel {
  // The model's reference, kind and counters (no points: see SparseInputsForFrames).
  SparseInputs inputs;
  // --sparse colmap: the model without the dropped points (their observations unset).
  std::optional<ColmapModel> colmap;
  // Whether stage 2 wrote rgb/<id>.png of every frame (COLMAP's input).
  bool wrote_rgb = false;
};

// Stage 2, streaming: for --sparse colmap builds the COLMAP model (after writing rgb/<id>.png of
// every frame, its input) or reuses --colmap-model, then drops the points that an image observes
// on its person mask (each mask read from --masks and undistorted, one per thread in memory) and
// the weak ones; for --sparse kapture checks that the capture has points3d. Adds the image pass's
// frame counts and seconds, COLMAP's seconds and the stage's notes to `summary`. Used by
// --stage all and --stage model alike.
StaticModel BuildStaticModel(IngestContext& ctx, KaptureIngestSummary* summary,
                             Provenance* provenance);

// Returns the points that sparse depth projects for the frames at positions [begin, end): the
// tracks and points of `static_model` (--sparse colmap) or of the capture's points3d (--sparse
// kapture); nothing for --sparse none.
SparseInputs SparseInputsForFrames(const IngestContext& ctx, const ColmapModel* static_model,
                                   int64_t begin, int64_t end);

// Stages 1 and 3 of one frame: IngestFrame (`rgb_written` as there), then the frame's sparse
// depth when it was written and --sparse is not none (w.sparse_seconds: the time that took).
void IngestFrameWithSparse(IngestContext& ctx, const SparseInputs& inputs, FrameWork& w,
                           bool rgb_written = false);

}  // namespace dnd::kapture
