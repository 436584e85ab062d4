// `dnd ingest kapture`: a kapture capture -> a canonical split (core/split.h).
//
// Per selected camera record: the image is undistorted to the split's PINHOLE camera (rgb
// bilinear, masks nearest) and written as rgb/<id>.png; the person mask from --masks DIR
// (<DIR>/<image path relative to records_data, extension .png>) as mask/<id>.png; ground truth
// from LiDAR or depth records as gt/<id>.tiff with gt_confidence/<id>.tiff (points per pixel
// that agree); the sparse input as sparse/<id>.tiff, projected with ProjectPointsToDepth() from
// the metric COLMAP model (built by ingest/colmap/colmap_runner.h on the written images, or
// reused with --colmap-model) or from the capture's own points3d/observations.
// Frame ids are <sensor>_<index> with the record's index in its sensor's time-ordered stream.
// Frames without a pose or with missing/empty/unreadable images are counted and skipped.
//
// --stage all (default) is the model stage, the frames of all candidates and the merge in one
// process, with the same functions as the sharded stages below but without the shard files:
// stage 2 (BuildStaticModel in kapture_sparse_stage.h) reads one mask per thread at a time and
// each frame's mask is released once its sparse depth is written, so memory stays flat in the
// number of frames (only the frame records are kept for frames.jsonl).
// Sharded runs (job arrays, e.g. Slurm):
//   --stage model         once: reads the capture, selects the frames, and for --sparse colmap
//                         writes rgb/<id>.png of every frame (COLMAP's input: the model is built
//                         on the undistorted images), builds or reuses the COLMAP model, finds
//                         the points to drop (seen on a person mask, short track, small
//                         triangulation angle) and writes the remaining ones as the binary model
//                         shards/static_model/. Writes the plan shards/plan.json last.
//   --stage frames --shard I/N   on many machines: the frames are the full candidate list in
//                         processing order (time order across cameras, the order of
//                         --stage all), which is independent of N; shard I takes the
//                         contiguous block of positions [I*M/N, (I+1)*M/N) of the M candidates
//                         (blocks, not index % N, so that the LiDAR sweeps shared by neighbouring
//                         frames are read once per shard). Writes each frame's rgb, mask, gt,
//                         gt_confidence and sparse files, then its done marker
//                         shards/frames/<id>.json, then the shard record
//                         shards/shard_I_of_N.json. A rerun reuses a frame whose marker belongs
//                         to the same plan and whose files all exist with the recorded sizes;
//                         anything else (no marker: a killed run; a deleted or truncated file) is
//                         redone. Skipped frames (no pose, missing or unreadable image) have no
//                         marker and are checked again.
//   --stage merge         once: reads every shard record of the plan (fails naming the missing
//                         ones), sums the counters (LiDAR/depth record counters are the union
//                         over records, as in --stage all) and writes frames.jsonl, then
//                         split.json last.
// The options of all stages must be equal (except --stage, --shard, --threads); the plan
// records them and frames/merge fail naming the options that differ.
// Each stage run holds a UnitLock (util/unit_lock.h) on its unit of work, so the same stage or
// shard started twice on one --out refuses while different shards run at once:
// <out>/ingest_all.lock, shards/model.lock, shards/shard_I_of_N.lock, shards/merge.lock.
//
// File formats (JSON, written atomically):
//   shards/plan.json      {"format": "dnd-kapture-plan-1", "plan_id": sha256 of options +
//                         candidate ids + model hashes, "options": {...} (every option but
//                         --stage, --shard, --threads), "num_candidates": M,
//                         "candidate_ids_sha256", "sparse_source", "model": {path, sha256,
//                         kind} or null, "static_model_sha256" (colmap), "model_kind",
//                         "model_points", "dynamic_points_dropped",
//                         "weak_points_dropped", "colmap_seconds", "notes": [...],
//                         "provenance": {...} of the model stage}
//   shards/frames/<id>.json  {"plan_id", "entry": ENTRY}
//   shards/shard_I_of_N.json {"format": "dnd-kapture-shard-1", "plan_id", "shard": I,
//                         "num_shards": N, "begin", "end" (positions), "frames_reused",
//                         "frames_seconds", "gt_load_seconds", "gt_project_seconds",
//                         "entries": [ENTRY...], "provenance": {...}}
//   ENTRY                 {"position", "candidate" (index in the candidate list), "status"
//                         (written | no_pose | missing_image | unreadable_image), "notes", and
//                         for written frames "frame" (the frames.jsonl record), "files"
//                         {relative path: size in bytes}, "has_mask", "mask_binary", "counters"
//                         {masks_written, masks_missing, masks_bad, with_gt,
//                         gt_points_projected, with_sparse, over_100_sparse, sparse_points},
//                         "gt_records" [[record index, status 0 loaded | 1 missing/empty |
//                         2 unreadable, points, points without pose]...]}
#pragma once

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>

#include "ingest/kapture/kapture_ingest_options.h"
#include "util/provenance.h"

namespace dnd {

// Runs the ingest stage options.stage (the whole ingest for "all"); the split (all, merge) is
// written via WriteSplit with provenance.json into options.out. `provenance` is filled further
// (commands, versions, notes) and written (into the stage records for model and frames).
KaptureIngestSummary IngestKapture(const KaptureIngestOptions& options, Provenance provenance);

// Returns a file-name safe form of a sensor id ([A-Za-z0-9._-], others become '_').
std::string SafeSensorName(const std::string& sensor_id);

}  // namespace dnd
