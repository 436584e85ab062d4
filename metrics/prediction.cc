#include "metrics/prediction.h"

#include <algorithm>
#include <set>

#include "core_io/depth_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

std::string PredictionKindName(PredictionKind kind) {
  switch (kind) {
    case PredictionKind::kMetricDepth:
      return "metric_depth";
    case PredictionKind::kRelativeDepth:
      return "relative_depth";
    case PredictionKind::kRelativeInverseDepth:
      return "relative_inverse_depth";
  }
  return "metric_depth";
}

PredictionKind PredictionKindFromName(const std::string& name, const std::string& source) {
  if (name == "metric_depth") return PredictionKind::kMetricDepth;
  if (name == "relative_depth") return PredictionKind::kRelativeDepth;
  if (name == "relative_inverse_depth") return PredictionKind::kRelativeInverseDepth;
  Fail(source, ": unknown prediction kind '", name,
       "' (expected metric_depth, relative_depth or relative_inverse_depth)");
}

nlohmann::json PredictionInfoToJson(const PredictionInfo& info) {
  nlohmann::json j;
  j["kind"] = PredictionKindName(info.kind);
  j["format"] = info.format;
  if (info.scale > 0) j["scale"] = info.scale;
  if (!info.method.empty()) j["method"] = info.method;
  if (!info.frame_ids.empty()) j["frame_ids"] = info.frame_ids;
  if (!info.split_hash.empty()) j["split_hash"] = info.split_hash;
  if (!info.file.empty()) j["file"] = info.file;
  return j;
}

PredictionInfo PredictionInfoFromJson(const nlohmann::json& j, const std::string& source) {
  if (!j.is_object()) Fail(source, ": must hold a JSON object");
  PredictionInfo info;
  try {
    if (!j.contains("kind")) {
      Fail(source,
           ": field 'kind' is missing (metric_depth, relative_depth or "
           "relative_inverse_depth)");
    }
    info.kind = PredictionKindFromName(j.at("kind").get<std::string>(), source);
    if (j.contains("format")) info.format = j.at("format").get<std::string>();
    if (j.contains("scale")) info.scale = j.at("scale").get<double>();
    if (j.contains("method")) info.method = j.at("method").get<std::string>();
    if (j.contains("frame_ids")) info.frame_ids = j.at("frame_ids").get<std::vector<std::string>>();
    if (j.contains("split_hash")) info.split_hash = j.at("split_hash").get<std::string>();
    if (j.contains("file")) info.file = j.at("file").get<std::string>();
  } catch (const nlohmann::json::exception& e) {
    Fail(source, ": mistyped field: ", e.what());
  }
  Check(info.scale >= 0, source, ": scale must be > 0, got ", info.scale);
  if (info.format != "auto") DepthFormatExtension(info.format);  // throws for unknown formats
  return info;
}

void WritePredictionInfo(const fs::path& dir, const PredictionInfo& info) {
  WriteFileAtomic(dir / kPredictionInfoFileName, PredictionInfoToJson(info).dump(2) + "\n");
}

namespace {

PredictionInfo ReadInfoFile(const fs::path& path) {
  const std::string text = ReadFileToString(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    Fail(path.string(), ": not valid JSON: ", e.what());
  }
  return PredictionInfoFromJson(j, path.string());
}

bool IsDepthExtension(const std::string& ext) {
  return ext == ".tiff" || ext == ".tif" || ext == ".exr" || ext == ".png" || ext == ".npy" ||
         ext == ".depth";
}

}  // namespace

PredictionSource PredictionSource::Open(const fs::path& path) {
  if (fs::is_directory(path)) {
    const fs::path info_path = path / kPredictionInfoFileName;
    if (!fs::exists(info_path)) {
      Fail(path.string(), ": prediction folder has no ", kPredictionInfoFileName,
           " (write {\"kind\": \"metric_depth\"} or relative_depth / relative_inverse_depth, "
           "and \"scale\" for PNG)");
    }
    PredictionInfo info = ReadInfoFile(info_path);
    if (!info.file.empty()) {
      const fs::path stack_path = path / info.file;
      if (ToLower(stack_path.extension().string()) != ".npy") {
        Fail(info_path.string(), ": file '", info.file,
             "' must name an (N, H, W) .npy stack in the folder");
      }
      if (!fs::is_regular_file(stack_path)) {
        Fail(info_path.string(), ": file '", info.file, "' names ", stack_path.string(),
             ", which does not exist");
      }
      PredictionSource source = OpenStack(stack_path, std::move(info), info_path);
      source.path_ = path;
      return source;
    }
    PredictionSource source;
    source.path_ = path;
    source.info_ = std::move(info);
    for (const fs::directory_entry& entry : fs::directory_iterator(path)) {
      std::error_code error;
      const bool regular = entry.is_regular_file(error);
      if (error) Fail(entry.path().string(), ": cannot read (", error.message(), ")");
      if (!regular) continue;
      const std::string ext = ToLower(entry.path().extension().string());
      if (!IsDepthExtension(ext)) continue;
      const std::string name = entry.path().filename().string();
      if (name.find(".tmp-") != std::string::npos) continue;  // an interrupted atomic write
      source.files_[entry.path().stem().string()].push_back(entry.path());
    }
    return source;
  }
  if (!fs::exists(path)) Fail(path.string(), ": prediction path does not exist");
  Check(ToLower(path.extension().string()) == ".npy", path.string(),
        ": a prediction must be a folder of depth files or one (N, H, W) .npy");
  fs::path info_path = path;
  info_path.replace_extension(".json");
  if (!fs::exists(info_path)) info_path = path.parent_path() / kPredictionInfoFileName;
  if (!fs::exists(info_path)) {
    Fail(path.string(), ": a prediction stack needs its metadata in ",
         fs::path(path).replace_extension(".json").string(), " or ",
         (path.parent_path() / kPredictionInfoFileName).string(), " (kind, frame_ids, split_hash)");
  }
  PredictionInfo info = ReadInfoFile(info_path);
  if (!info.file.empty() && fs::path(info.file).filename() != path.filename()) {
    Fail(info_path.string(), ": describes the stack '", info.file, "', not ",
         path.filename().string(), " (its frame_ids would not be this stack's)");
  }
  PredictionSource source = OpenStack(path, std::move(info), info_path);
  source.path_ = path;
  return source;
}

PredictionSource PredictionSource::OpenStack(const fs::path& stack_path, PredictionInfo info,
                                             const fs::path& info_path) {
  PredictionSource source;
  source.info_ = std::move(info);
  source.is_stack_ = true;
  source.stack_ = ReadDepthStack(stack_path, source.info_.scale);
  const std::vector<std::string>& ids = source.info_.frame_ids;
  if (ids.size() != source.stack_.size()) {
    Fail(info_path.string(), ": frame_ids lists ", ids.size(), " ids but ", stack_path.string(),
         " holds ", source.stack_.size(), " slices");
  }
  for (size_t i = 0; i < ids.size(); ++i) {
    if (!source.stack_index_.emplace(ids[i], i).second) {
      Fail(info_path.string(), ": frame id '", ids[i], "' appears twice in frame_ids");
    }
  }
  return source;
}

PredictionSource PredictionSource::FromMemory(PredictionInfo info,
                                              std::map<std::string, DepthMap> depths) {
  PredictionSource source;
  source.info_ = std::move(info);
  source.info_.frame_ids.clear();
  source.info_.file.clear();
  source.is_stack_ = true;
  for (auto& [id, depth] : depths) {
    source.info_.frame_ids.push_back(id);
    source.stack_index_.emplace(id, source.stack_.size());
    source.stack_.push_back(std::move(depth));
  }
  return source;
}

PredictionSource PredictionSource::FromLoader(
    PredictionInfo info, const std::vector<std::string>& ids,
    std::function<DepthMap(const std::string& id)> load) {
  PredictionSource source = FromMemory(std::move(info), {});
  for (const std::string& id : ids) {
    if (source.stack_index_.emplace(id, 0).second) source.info_.frame_ids.push_back(id);
  }
  std::sort(source.info_.frame_ids.begin(), source.info_.frame_ids.end());
  source.load_ = std::move(load);
  return source;
}

bool PredictionSource::Has(const std::string& id) const {
  return is_stack_ ? stack_index_.count(id) > 0 : files_.count(id) > 0;
}

DepthMap PredictionSource::Load(const std::string& id, int width, int height) const {
  DepthMap depth;
  LoadInto(id, width, height, &depth);
  return depth;
}

void PredictionSource::LoadInto(const std::string& id, int width, int height,
                                DepthMap* depth) const {
  if (is_stack_) {
    auto it = stack_index_.find(id);
    if (it == stack_index_.end()) Fail(path_.string(), ": no prediction for frame '", id, "'");
    if (load_) {
      *depth = load_(id);
    } else {
      *depth = stack_[it->second];
    }
    return;
  }
  auto it = files_.find(id);
  if (it == files_.end()) Fail(path_.string(), ": no prediction for frame '", id, "'");
  if (it->second.size() > 1) {
    Fail(path_.string(), ": frame '", id, "' has ", it->second.size(), " prediction files (",
         it->second[0].filename().string(), ", ", it->second[1].filename().string(), "); keep one");
  }
  DepthEncoding encoding;
  encoding.format = info_.format;
  encoding.scale = info_.scale;
  const std::string format =
      info_.format == "auto" ? DepthFormatFromPath(it->second[0]) : info_.format;
  // Only kapture_depth needs the size; other formats are checked against it by the caller,
  // which may resize.
  if (format == "kapture_depth") {
    ReadDepthInto(it->second[0], encoding, width, height, depth);
  } else {
    ReadDepthInto(it->second[0], encoding, 0, 0, depth);
  }
}

std::vector<std::string> PredictionSource::Ids() const {
  std::vector<std::string> ids;
  if (is_stack_) {
    for (const auto& [id, index] : stack_index_) ids.push_back(id);
  } else {
    for (const auto& [id, files] : files_) ids.push_back(id);
  }
  return ids;
}

}  // namespace dnd
