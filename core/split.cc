#include "core/split.h"

#include <algorithm>
#include <cmath>

#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const json& Require(const json& object, const char* key, const std::string& source) {
  const auto it = object.find(key);
  if (it == object.end()) Fail(source, ": missing field '", key, "'");
  return *it;
}

std::string GetString(const json& object, const char* key, const std::string& source,
                      const std::string& fallback, bool required = false) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) {
    if (required) Fail(source, ": missing field '", key, "'");
    return fallback;
  }
  if (!it->is_string()) Fail(source, ": field '", key, "' must be a string");
  return it->get<std::string>();
}

int64_t GetInt(const json& object, const char* key, const std::string& source, int64_t fallback,
               bool required = false) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) {
    if (required) Fail(source, ": missing field '", key, "'");
    return fallback;
  }
  if (!it->is_number_integer()) Fail(source, ": field '", key, "' must be an integer");
  return it->get<int64_t>();
}

double GetDouble(const json& object, const char* key, const std::string& source, double fallback) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return fallback;
  if (!it->is_number()) Fail(source, ": field '", key, "' must be a number");
  return it->get<double>();
}

json Without(const json& object, const std::vector<std::string>& known) {
  json extra = json::object();
  for (auto it = object.begin(); it != object.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) == known.end()) extra[it.key()] = *it;
  }
  return extra;
}

const std::vector<std::string> kInfoKeys = {
    "schema_version", "dataset",       "gt_valid_range_m", "world_up",
    "camera_model",   "sparse_source", "sparse_scale",     "sparse_variants",
    "pose_source",    "mask_kind",     "mask_source",      "max_neighbor_dt_ns",
    "encodings",      "model",         "provenance",       "frame_count"};

const std::vector<std::string> kFrameKeys = {
    "id",        "sensor_id",  "sequence",      "index",          "timestamp_ns",
    "partition", "context_of", "camera",        "cam_from_world", "rgb",
    "sparse",    "gt",         "gt_confidence", "gt_reason",      "mask",
    "sparse_variants", "neighbors", "stats"};

}  // namespace

std::string PartitionName(Partition partition) {
  switch (partition) {
    case Partition::kTrain:
      return "train";
    case Partition::kTest:
      return "test";
    case Partition::kContext:
      return "context";
  }
  return "";
}

Partition PartitionFromName(const std::string& name) {
  if (name == "train") return Partition::kTrain;
  if (name == "test") return Partition::kTest;
  if (name == "context") return Partition::kContext;
  Fail("unknown partition '", name, "' (expected train, test or context)");
}

json CameraToJson(const Camera& camera) {
  return json{{"model", CameraModelName(camera.model)},
              {"width", camera.width},
              {"height", camera.height},
              {"params", camera.params}};
}

Camera CameraFromJson(const json& object, const std::string& source) {
  if (!object.is_object()) Fail(source, ": 'camera' must be an object");
  Camera camera;
  try {
    camera.model = CameraModelFromName(GetString(object, "model", source, "", true));
  } catch (const Error& error) {
    Fail(source, ": ", error.what());
  }
  camera.width = static_cast<int>(GetInt(object, "width", source, 0, true));
  camera.height = static_cast<int>(GetInt(object, "height", source, 0, true));
  const json& params = Require(object, "params", source);
  if (!params.is_array()) Fail(source, ": camera 'params' must be an array");
  for (const json& p : params) {
    if (!p.is_number()) Fail(source, ": camera 'params' must hold numbers");
    camera.params.push_back(p.get<double>());
  }
  const std::string problem = camera.Validate();
  if (!problem.empty()) Fail(source, ": ", problem);
  return camera;
}

json PoseToJson(const Rigid3d& pose) {
  return json{{"qw", pose.rotation.w()},    {"qx", pose.rotation.x()},
              {"qy", pose.rotation.y()},    {"qz", pose.rotation.z()},
              {"tx", pose.translation.x()}, {"ty", pose.translation.y()},
              {"tz", pose.translation.z()}};
}

Rigid3d PoseFromJson(const json& object, const std::string& source) {
  if (!object.is_object()) Fail(source, ": pose must be an object");
  double values[7];
  const char* keys[7] = {"qw", "qx", "qy", "qz", "tx", "ty", "tz"};
  for (int i = 0; i < 7; ++i) {
    const json& value = Require(object, keys[i], source);
    if (!value.is_number()) Fail(source, ": pose field '", keys[i], "' must be a number");
    values[i] = value.get<double>();
    if (!std::isfinite(values[i])) Fail(source, ": pose field '", keys[i], "' is not finite");
  }
  try {
    return Rigid3d::FromWxyz(values[0], values[1], values[2], values[3], values[4], values[5],
                             values[6]);
  } catch (const Error& error) {
    Fail(source, ": ", error.what());
  }
}

json SplitInfoToJson(const SplitInfo& info) {
  json out = info.extra.is_object() ? info.extra : json::object();
  out["schema_version"] = info.schema_version;
  out["dataset"] = info.dataset;
  out["gt_valid_range_m"] = {info.gt_valid_range_m[0], info.gt_valid_range_m[1]};
  if (info.world_up) {
    out["world_up"] = {info.world_up->x(), info.world_up->y(), info.world_up->z()};
  } else {
    out["world_up"] = nullptr;
  }
  out["camera_model"] = info.camera_model;
  out["sparse_source"] = info.sparse_source;
  out["sparse_scale"] = info.sparse_scale;
  json variants = json::object();
  for (const auto& [name, variant] : info.sparse_variants) {
    variants[name] = {{"path_pattern", variant.path_pattern},
                      {"source", variant.source},
                      {"scale", variant.scale},
                      {"num_points", variant.num_points},
                      {"seed", variant.seed},
                      {"derived_from", variant.derived_from}};
    if (!variant.pose_source.empty()) {
      variants[name]["pose_source"] = variant.pose_source;
      variants[name]["pose_rotation_deg"] = variant.pose_rotation_deg;
    }
  }
  out["sparse_variants"] = variants;
  out["pose_source"] = info.pose_source;
  out["mask_kind"] = info.mask_kind;
  out["mask_source"] = info.mask_source;
  out["max_neighbor_dt_ns"] =
      info.max_neighbor_dt_ns ? json(*info.max_neighbor_dt_ns) : json(nullptr);
  json encodings = json::object();
  for (const auto& [kind, encoding] : info.encodings) {
    encodings[kind] = {{"format", encoding.format}, {"scale", encoding.scale}};
  }
  out["encodings"] = encodings;
  if (info.model) {
    out["model"] = {
        {"path", info.model->path}, {"sha256", info.model->sha256}, {"kind", info.model->kind}};
  } else {
    out["model"] = nullptr;
  }
  out["provenance"] = info.provenance;
  out["frame_count"] = info.frame_count;
  return out;
}

SplitInfo SplitInfoFromJson(const json& object, const std::string& source) {
  if (!object.is_object()) Fail(source, ": expected a JSON object");
  SplitInfo info;
  info.schema_version = static_cast<int>(GetInt(object, "schema_version", source, 0, true));
  if (info.schema_version != kSplitSchemaVersion) {
    Fail(source, ": unknown schema version ", info.schema_version, " (this build reads ",
         kSplitSchemaVersion, ")");
  }
  info.dataset = GetString(object, "dataset", source, "", true);
  const json& range = Require(object, "gt_valid_range_m", source);
  if (!range.is_array() || range.size() != 2 || !range[0].is_number() || !range[1].is_number()) {
    Fail(source, ": 'gt_valid_range_m' must be [min, max]");
  }
  info.gt_valid_range_m = {range[0].get<double>(), range[1].get<double>()};
  if (!(info.gt_valid_range_m[0] >= 0 && info.gt_valid_range_m[1] > info.gt_valid_range_m[0])) {
    Fail(source, ": 'gt_valid_range_m' must satisfy 0 <= min < max");
  }
  const auto up = object.find("world_up");
  if (up != object.end() && !up->is_null()) {
    if (!up->is_array() || up->size() != 3) Fail(source, ": 'world_up' must be [x, y, z] or null");
    Eigen::Vector3d v((*up)[0].get<double>(), (*up)[1].get<double>(), (*up)[2].get<double>());
    if (std::abs(v.norm() - 1.0) > 1e-6) Fail(source, ": 'world_up' is not a unit vector");
    info.world_up = v;
  }
  info.camera_model = GetString(object, "camera_model", source, "PINHOLE");
  info.sparse_source = GetString(object, "sparse_source", source, "none");
  info.sparse_scale = GetString(object, "sparse_scale", source, "metric");
  const auto variants = object.find("sparse_variants");
  if (variants != object.end() && variants->is_object()) {
    for (auto it = variants->begin(); it != variants->end(); ++it) {
      const std::string where = source + ": sparse_variants." + it.key();
      SparseVariant variant;
      variant.path_pattern = GetString(*it, "path_pattern", where, "", true);
      variant.source = GetString(*it, "source", where, "");
      variant.scale = GetString(*it, "scale", where, "metric");
      variant.num_points = GetInt(*it, "num_points", where, -1);
      variant.seed = GetInt(*it, "seed", where, -1);
      variant.derived_from = GetString(*it, "derived_from", where, "");
      variant.pose_source = GetString(*it, "pose_source", where, "");
      const auto rotation = it->find("pose_rotation_deg");
      if (rotation != it->end() && rotation->is_number())
        variant.pose_rotation_deg = rotation->get<double>();
      info.sparse_variants[it.key()] = variant;
    }
  }
  info.pose_source = GetString(object, "pose_source", source, "none");
  info.mask_kind = GetString(object, "mask_kind", source, "none");
  info.mask_source = GetString(object, "mask_source", source, "none");
  const auto dt = object.find("max_neighbor_dt_ns");
  if (dt != object.end() && !dt->is_null()) {
    if (!dt->is_number_integer()) Fail(source, ": 'max_neighbor_dt_ns' must be an integer");
    info.max_neighbor_dt_ns = dt->get<int64_t>();
  }
  const auto encodings = object.find("encodings");
  if (encodings != object.end() && encodings->is_object()) {
    for (auto it = encodings->begin(); it != encodings->end(); ++it) {
      const std::string where = source + ": encodings." + it.key();
      DepthEncoding encoding;
      encoding.format = GetString(*it, "format", where, "", true);
      encoding.scale = GetDouble(*it, "scale", where, 0.0);
      info.encodings[it.key()] = encoding;
    }
  }
  const auto model = object.find("model");
  if (model != object.end() && model->is_object()) {
    ModelReference reference;
    reference.path = GetString(*model, "path", source + ": model", "", true);
    reference.sha256 = GetString(*model, "sha256", source + ": model", "");
    reference.kind = GetString(*model, "kind", source + ": model", "sfm");
    info.model = reference;
  }
  const auto provenance = object.find("provenance");
  if (provenance != object.end()) info.provenance = *provenance;
  info.frame_count = GetInt(object, "frame_count", source, 0);
  info.extra = Without(object, kInfoKeys);
  return info;
}

json FrameRecordToJson(const FrameRecord& frame) {
  json out = frame.extra.is_object() ? frame.extra : json::object();
  out["id"] = frame.id;
  out["sensor_id"] = frame.sensor_id;
  out["sequence"] = frame.sequence;
  out["index"] = frame.index;
  out["timestamp_ns"] = frame.timestamp_ns ? json(*frame.timestamp_ns) : json(nullptr);
  out["partition"] = PartitionName(frame.partition);
  if (frame.context_of) out["context_of"] = PartitionName(*frame.context_of);
  out["camera"] = CameraToJson(frame.camera);
  if (frame.cam_from_world) out["cam_from_world"] = PoseToJson(*frame.cam_from_world);
  out["rgb"] = frame.rgb;
  if (!frame.sparse.empty()) out["sparse"] = frame.sparse;
  if (!frame.gt.empty()) out["gt"] = frame.gt;
  if (!frame.gt_confidence.empty()) out["gt_confidence"] = frame.gt_confidence;
  if (!frame.gt_reason.empty()) out["gt_reason"] = frame.gt_reason;
  if (!frame.mask.empty()) out["mask"] = frame.mask;
  if (!frame.sparse_variants.empty()) out["sparse_variants"] = frame.sparse_variants;
  if (!frame.neighbors.empty()) out["neighbors"] = frame.neighbors;
  json stats = json::object();
  if (frame.stats.crowd_density >= 0) stats["crowd_density"] = frame.stats.crowd_density;
  if (frame.stats.num_people >= 0) stats["num_people"] = frame.stats.num_people;
  if (frame.stats.num_sparse >= 0) stats["num_sparse"] = frame.stats.num_sparse;
  if (frame.stats.num_gt >= 0) stats["num_gt"] = frame.stats.num_gt;
  out["stats"] = stats;
  return out;
}

FrameRecord FrameRecordFromJson(const json& object, const std::string& source) {
  if (!object.is_object()) Fail(source, ": expected a JSON object");
  FrameRecord frame;
  frame.id = GetString(object, "id", source, "", true);
  const std::string where = source + ": frame " + frame.id;
  frame.sensor_id = GetString(object, "sensor_id", where, "");
  frame.sequence = GetString(object, "sequence", where, "", true);
  frame.index = GetInt(object, "index", where, 0, true);
  const auto ts = object.find("timestamp_ns");
  if (ts != object.end() && !ts->is_null()) {
    if (!ts->is_number_integer()) Fail(where, ": 'timestamp_ns' must be an integer");
    frame.timestamp_ns = ts->get<int64_t>();
  }
  try {
    frame.partition = PartitionFromName(GetString(object, "partition", where, "", true));
    const std::string context_of = GetString(object, "context_of", where, "");
    if (!context_of.empty()) frame.context_of = PartitionFromName(context_of);
  } catch (const Error& error) {
    Fail(where, ": ", error.what());
  }
  frame.camera = CameraFromJson(Require(object, "camera", where), where);
  const auto pose = object.find("cam_from_world");
  if (pose != object.end() && !pose->is_null()) {
    frame.cam_from_world = PoseFromJson(*pose, where + ": cam_from_world");
    frame.read_quaternion_norm_error =
        QuaternionNormError((*pose)["qw"].get<double>(), (*pose)["qx"].get<double>(),
                            (*pose)["qy"].get<double>(), (*pose)["qz"].get<double>());
  }
  frame.rgb = GetString(object, "rgb", where, "", true);
  frame.sparse = GetString(object, "sparse", where, "");
  frame.gt = GetString(object, "gt", where, "");
  frame.gt_confidence = GetString(object, "gt_confidence", where, "");
  frame.gt_reason = GetString(object, "gt_reason", where, "");
  frame.mask = GetString(object, "mask", where, "");
  const auto variants = object.find("sparse_variants");
  if (variants != object.end() && variants->is_object()) {
    for (auto it = variants->begin(); it != variants->end(); ++it) {
      if (!it->is_string()) Fail(where, ": sparse_variants values must be paths");
      frame.sparse_variants[it.key()] = it->get<std::string>();
    }
  }
  const auto neighbors = object.find("neighbors");
  if (neighbors != object.end() && neighbors->is_array()) {
    for (const json& id : *neighbors) {
      if (!id.is_string()) Fail(where, ": 'neighbors' must hold frame ids");
      frame.neighbors.push_back(id.get<std::string>());
    }
  }
  const auto stats = object.find("stats");
  if (stats != object.end() && stats->is_object()) {
    frame.stats.crowd_density = GetDouble(*stats, "crowd_density", where, -1);
    frame.stats.num_people = GetInt(*stats, "num_people", where, -1);
    frame.stats.num_sparse = GetInt(*stats, "num_sparse", where, -1);
    frame.stats.num_gt = GetInt(*stats, "num_gt", where, -1);
  }
  frame.extra = Without(object, kFrameKeys);
  return frame;
}

fs::path Split::Resolve(const std::string& relative) const {
  return (dir / relative).lexically_normal();
}

int64_t Split::FindFrame(const std::string& id) const {
  if (id_to_index_.size() != frames.size()) {
    id_to_index_.clear();
    for (size_t i = 0; i < frames.size(); ++i) id_to_index_.emplace(frames[i].id, i);
  }
  const auto it = id_to_index_.find(id);
  return it == id_to_index_.end() ? -1 : it->second;
}

std::array<int64_t, 2> Split::Neighbors(size_t i) const {
  const FrameRecord& frame = frames[i];
  std::array<int64_t, 2> out = {-1, -1};
  if (!frame.neighbors.empty()) {
    for (size_t k = 0; k < frame.neighbors.size() && k < 2; ++k) {
      out[k] = FindFrame(frame.neighbors[k]);
    }
    return out;
  }
  if (sequence_order_.empty()) {
    for (size_t k = 0; k < frames.size(); ++k) sequence_order_[frames[k].sequence].push_back(k);
    for (auto& [name, order] : sequence_order_) {
      std::stable_sort(order.begin(), order.end(),
                       [&](size_t a, size_t b) { return frames[a].index < frames[b].index; });
    }
  }
  const std::vector<size_t>& order = sequence_order_.at(frame.sequence);
  const auto pos = std::find(order.begin(), order.end(), i) - order.begin();
  auto within = [&](size_t other) {
    if (!info.max_neighbor_dt_ns || !frame.timestamp_ns || !frames[other].timestamp_ns) {
      return true;
    }
    return std::llabs(*frames[other].timestamp_ns - *frame.timestamp_ns) <=
           *info.max_neighbor_dt_ns;
  };
  if (pos > 0 && within(order[pos - 1])) out[0] = static_cast<int64_t>(order[pos - 1]);
  if (pos + 1 < static_cast<std::ptrdiff_t>(order.size()) && within(order[pos + 1])) {
    out[1] = static_cast<int64_t>(order[pos + 1]);
  }
  return out;
}

namespace {

// The folders that frames.jsonl paths may point into: the split itself and the parent splits
// that split.json's `parent_split.path` declares (a subset's parent, its parent, ...; 8 levels).
std::vector<fs::path> AllowedPathRoots(const fs::path& dir, const json& info_json) {
  std::vector<fs::path> roots;
  fs::path current = fs::absolute(dir).lexically_normal();
  json info = info_json;
  for (int level = 0; level < 8; ++level) {
    roots.push_back(current);
    const auto parent = info.is_object() ? info.find("parent_split") : info.end();
    if (!info.is_object() || parent == info.end() || !parent->is_object()) break;
    const auto path = parent->find("path");
    if (path == parent->end() || !path->is_string()) break;
    current = (current / path->get<std::string>()).lexically_normal();
    info = json();
    std::error_code error;
    if (fs::is_regular_file(current / "split.json", error)) {
      info = json::parse(ReadFileToString(current / "split.json"), nullptr, false);
    }
  }
  return roots;
}

// Throws dnd::Error naming `where` when `relative` is absolute or leaves every allowed root.
void CheckPathInside(const std::string& field, const std::string& relative,
                     const fs::path& dir, const std::vector<fs::path>& roots,
                     const std::string& where) {
  if (relative.empty()) return;
  const fs::path path(relative);
  if (!path.is_absolute()) {
    const fs::path resolved = (roots.front() / path).lexically_normal();
    for (const fs::path& root : roots) {
      const fs::path inside = resolved.lexically_relative(root);
      if (!inside.empty() && *inside.begin() != "..") return;
    }
  }
  Fail(where, ": ", field, " '", relative, "' points outside the split ", dir.string(),
       roots.size() > 1 ? " and the parent splits its split.json declares" : "",
       " (paths must be relative and stay inside)");
}

// Checks every path of a frame record against the allowed roots.
void CheckFramePaths(const FrameRecord& frame, const fs::path& dir,
                     const std::vector<fs::path>& roots, const std::string& where) {
  const std::pair<const char*, const std::string*> fields[] = {
      {"rgb", &frame.rgb},          {"sparse", &frame.sparse},
      {"gt", &frame.gt},            {"gt_confidence", &frame.gt_confidence},
      {"gt_reason", &frame.gt_reason}, {"mask", &frame.mask}};
  for (const auto& [name, value] : fields) CheckPathInside(name, *value, dir, roots, where);
  for (const auto& [name, value] : frame.sparse_variants) {
    CheckPathInside("sparse_variants." + name, value, dir, roots, where);
  }
}

}  // namespace

Split ReadSplit(const fs::path& dir) {
  Split split;
  split.dir = dir;
  const fs::path info_path = dir / "split.json";
  if (!fs::exists(info_path)) Fail(info_path.string(), ": missing (not a split folder?)");
  json info_json;
  try {
    info_json = json::parse(ReadFileToString(info_path));
  } catch (const json::exception& error) {
    Fail(info_path.string(), ": invalid JSON: ", error.what());
  }
  split.info = SplitInfoFromJson(info_json, info_path.string());
  const fs::path frames_path = dir / "frames.jsonl";
  if (!fs::exists(frames_path)) Fail(frames_path.string(), ": missing");
  const std::vector<std::string> lines = ReadLines(frames_path);
  std::vector<fs::path> roots;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (lines[i].find_first_not_of(" \t") == std::string::npos) continue;
    const std::string where = frames_path.string() + ":" + std::to_string(i + 1);
    json object;
    try {
      object = json::parse(lines[i]);
    } catch (const json::exception& error) {
      Fail(where, ": invalid JSON: ", error.what());
    }
    split.frames.push_back(FrameRecordFromJson(object, where));
    if (roots.empty()) roots = AllowedPathRoots(dir, info_json);
    CheckFramePaths(split.frames.back(), dir, roots, where);
  }
  return split;
}

void CheckUniqueFrameIds(const Split& split) {
  std::map<std::string, size_t> first;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const auto [it, inserted] = first.emplace(split.frames[i].id, i);
    if (!inserted) {
      Fail((split.dir / "frames.jsonl").string(), ": duplicate frame id '", split.frames[i].id,
           "' (records ", it->second + 1, " and ", i + 1, ")");
    }
  }
}

void WriteSplit(const fs::path& dir, SplitInfo info, const std::vector<FrameRecord>& frames) {
  CreateDirectories(dir);
  std::string text;
  for (const FrameRecord& frame : frames) text += FrameRecordToJson(frame).dump() + "\n";
  info.frame_count = static_cast<int64_t>(frames.size());
  // Remove a stale split.json first so that a crash between the two writes never leaves a
  // split.json that describes other frames.
  std::error_code ignored;
  fs::remove(dir / "split.json", ignored);
  WriteFileAtomic(dir / "frames.jsonl", text);
  WriteFileAtomic(dir / "split.json", SplitInfoToJson(info).dump(2) + "\n");
}

std::string SplitHash(const fs::path& dir) { return Sha256File(dir / "frames.jsonl"); }

std::string ExpandIdPattern(const std::string& pattern, const std::string& id) {
  std::string out = pattern;
  size_t pos = 0;
  while ((pos = out.find("{id}", pos)) != std::string::npos) {
    out.replace(pos, 4, id);
    pos += id.size();
  }
  return out;
}

}  // namespace dnd
