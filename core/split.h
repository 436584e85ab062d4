// The canonical split format (schema version 1): what every ingester writes and every
// evaluator, packer and trainer reads. Documented field by field in datasets.md.
//
// A split is a folder with:
//   split.json     SplitInfo (dataset-level facts and conventions)
//   frames.jsonl   one FrameRecord per line
//   rgb/<id>.png, sparse/<id>.<ext> (variants under sparse/<variant>/), gt/<id>.<ext>,
//   gt_confidence/<id>.<ext>, gt_reason/<id>.png, mask/<id>.png, provenance.json
// Paths in frames.jsonl are relative to the split folder and may point into a parent split
// ("../parent/rgb/x.png"), so a subset need not copy images.
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/camera.h"
#include "core/rigid3d.h"

namespace dnd {

// The schema version this build writes and reads.
inline constexpr int kSplitSchemaVersion = 1;

// Which role a frame plays.
enum class Partition { kTrain, kTest, kContext };

// Returns "train", "test" or "context".
std::string PartitionName(Partition partition);
// Parses "train", "test" or "context"; throws dnd::Error otherwise.
Partition PartitionFromName(const std::string& name);

// How depth files of one kind are encoded on disk.
struct DepthEncoding {
  // "tiff" (float32), "exr" (float32), "png16" (uint16 / scale), "npy" (float32, float16, or
  // uint16 / scale), "kapture_depth" (raw float32 little-endian).
  std::string format = "tiff";
  // For png16 and uint16 npy: stored value per metre (1000 = millimetres, 5000 = TUM, 256 =
  // KITTI). 0 for float formats.
  double scale = 0.0;
};

// A named sparse-depth variant (sweeps over sparse inputs).
struct SparseVariant {
  // Path pattern with "{id}" for the frame id, relative to the split, e.g.
  // "sparse/uniform_200_s0/{id}.tiff".
  std::string path_pattern;
  // Where its points come from (sfm | sfm+mvs | kinect_sift | uniform | localized_sfm | ...).
  std::string source;
  // "metric" or "relative".
  std::string scale = "metric";
  // Points per frame requested (-1 when not fixed).
  int64_t num_points = -1;
  // Seed of random subsampling (-1 when not random).
  int64_t seed = -1;
  // What it was derived from ("sparse", "gt", another variant), "" when original.
  std::string derived_from;
  // The pose its points were projected with: known | localized | known_rotated ("" unknown).
  std::string pose_source;
  // known_rotated: the angle in degrees the known pose was turned by (0 otherwise).
  double pose_rotation_deg = 0;
};

// The 3D model the sparse input was projected from.
struct ModelReference {
  std::string path;
  std::string sha256;
  // "sfm" or "sfm+mvs".
  std::string kind = "sfm";
};

// Dataset-level facts and conventions of a split (split.json).
struct SplitInfo {
  int schema_version = kSplitSchemaVersion;
  std::string dataset;
  // The ground-truth sensor's validity range in metres [min, max]; evaluation default.
  std::array<double, 2> gt_valid_range_m = {0.1, 100.0};
  // Unit up vector in world coordinates, or none when the world has no known up (chained poses).
  std::optional<Eigen::Vector3d> world_up;
  // The camera model every frame's files are written in (after undistortion), e.g. "PINHOLE".
  std::string camera_model = "PINHOLE";
  // Source and scale of the default `sparse` files.
  std::string sparse_source = "none";
  std::string sparse_scale = "metric";
  // Named sparse variants: name -> description.
  std::map<std::string, SparseVariant> sparse_variants;
  // known | localized | pnp_chain | none.
  std::string pose_source = "none";
  // instance | binary_components | none; and oracle | <segmenter name> | none.
  std::string mask_kind = "none";
  std::string mask_source = "none";
  // Largest time between temporal neighbours (ns); none when frames have no time.
  std::optional<int64_t> max_neighbor_dt_ns;
  // Encoding of each depth kind: keys "sparse", "gt", "gt_confidence" (and variant names).
  std::map<std::string, DepthEncoding> encodings;
  // The 3D model used for the sparse input, when there is one.
  std::optional<ModelReference> model;
  // Provenance of the split (command line, version, git hash, input hashes), as JSON.
  nlohmann::json provenance = nlohmann::json::object();
  // Number of lines in frames.jsonl.
  int64_t frame_count = 0;
  // Fields of split.json this build does not know, kept on rewrite (forward compatibility).
  nlohmann::json extra = nlohmann::json::object();
};

// Per-frame statistics; negative means unknown.
struct FrameStats {
  double crowd_density = -1;  // person pixels / all pixels
  int64_t num_people = -1;
  int64_t num_sparse = -1;  // valid pixels of the default sparse map
  int64_t num_gt = -1;      // valid ground-truth pixels
};

// One frame of a split (one line of frames.jsonl).
struct FrameRecord {
  // Unique, file-name safe id.
  std::string id;
  // The camera (kapture sensor id) the image comes from.
  std::string sensor_id;
  // One camera's stream; temporal neighbours share it.
  std::string sequence;
  // The original record index in that stream (never renumbered after skipped frames).
  int64_t index = 0;
  // Capture time; none for sequence-numbered captures.
  std::optional<int64_t> timestamp_ns;
  Partition partition = Partition::kTrain;
  // For context frames: the partition whose centre frames they serve.
  std::optional<Partition> context_of;
  // The camera of the written files.
  Camera camera;
  // Pose in metres; none when unknown.
  std::optional<Rigid3d> cam_from_world;
  // Paths relative to the split folder ("" when absent; rgb is required).
  std::string rgb;
  std::string sparse;
  std::string gt;
  std::string gt_confidence;
  // 16-bit PNG of per-pixel bits saying what the ground truth did there (datasets.md).
  std::string gt_reason;
  std::string mask;
  // Named sparse variants: name -> path.
  std::map<std::string, std::string> sparse_variants;
  // Ids of temporal neighbours (previous first), when the ingester recorded them.
  std::vector<std::string> neighbors;
  FrameStats stats;
  // Fields this build does not know, kept on rewrite.
  nlohmann::json extra = nlohmann::json::object();
  // Not serialised: |1 - |q|| of cam_from_world as read, before renormalisation (validate).
  double read_quaternion_norm_error = 0.0;
};

// A whole split: its folder, info and frames.
struct Split {
  std::filesystem::path dir;
  SplitInfo info;
  std::vector<FrameRecord> frames;

  // Returns the absolute path of a frame-relative path.
  std::filesystem::path Resolve(const std::string& relative) const;
  // Returns the index of the frame with `id`, or -1.
  int64_t FindFrame(const std::string& id) const;
  // Returns the temporal neighbours of frame `i`: the recorded `neighbors` when present,
  // otherwise the previous and next frame of the same sequence by index that lie within
  // max_neighbor_dt_ns. Returns frame indices; -1 marks a missing side.
  std::array<int64_t, 2> Neighbors(size_t i) const;

 private:
  mutable std::map<std::string, int64_t> id_to_index_;
  mutable std::map<std::string, std::vector<size_t>> sequence_order_;
};

// Converts split.json contents to and from JSON.
nlohmann::json SplitInfoToJson(const SplitInfo& info);
// Throws dnd::Error naming `source` for missing or mistyped fields and unknown schema versions.
SplitInfo SplitInfoFromJson(const nlohmann::json& json, const std::string& source);

// Converts one frames.jsonl line to and from JSON.
nlohmann::json FrameRecordToJson(const FrameRecord& frame);
// Throws dnd::Error naming `source` (file:line) for missing or mistyped fields.
FrameRecord FrameRecordFromJson(const nlohmann::json& json, const std::string& source);

// Converts a camera to and from the `camera` object {model, width, height, params}.
nlohmann::json CameraToJson(const Camera& camera);
Camera CameraFromJson(const nlohmann::json& json, const std::string& source);

// Converts a pose to and from {qw, qx, qy, qz, tx, ty, tz} (the quaternion is renormalised on
// read; ReadSplit keeps the raw norm error for validation in `quaternion_norm_error`).
nlohmann::json PoseToJson(const Rigid3d& pose);
Rigid3d PoseFromJson(const nlohmann::json& json, const std::string& source);

// Reads split.json and frames.jsonl of `dir`; throws dnd::Error naming the file and line.
Split ReadSplit(const std::filesystem::path& dir);

// Throws dnd::Error "<dir>/frames.jsonl: duplicate frame id 'X' (records N and M)" when two
// frames share an id (`dnd validate` lists them instead; the commands that use a split refuse).
void CheckUniqueFrameIds(const Split& split);

// Writes split.json and frames.jsonl atomically (frames.jsonl first, split.json last, so a
// folder with a split.json is complete); sets info.frame_count.
void WriteSplit(const std::filesystem::path& dir, SplitInfo info,
                const std::vector<FrameRecord>& frames);

// Returns the SHA-256 of a split's frames.jsonl (identifies its image set and files).
std::string SplitHash(const std::filesystem::path& dir);

// Returns `pattern` with every "{id}" replaced by `id`.
std::string ExpandIdPattern(const std::string& pattern, const std::string& id);

}  // namespace dnd
