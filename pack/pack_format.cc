#include "pack/pack_format.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include <nlohmann/json.hpp>

#include "util/error.h"
#include "util/json_fields.h"
#include "util/string_util.h"

namespace dnd {

SparseDepthStats ComputeSparseDepthStats(std::vector<float> depths_m) {
  SparseDepthStats stats;
  stats.count = static_cast<int64_t>(depths_m.size());
  if (depths_m.empty()) return stats;
  std::sort(depths_m.begin(), depths_m.end());
  auto at = [&](double percent) {
    const double rank = percent / 100.0 * static_cast<double>(depths_m.size() - 1);
    const size_t below = static_cast<size_t>(std::floor(rank));
    const size_t above = std::min(below + 1, depths_m.size() - 1);
    const double t = rank - static_cast<double>(below);
    return (1.0 - t) * depths_m[below] + t * depths_m[above];
  };
  stats.p0 = at(0);
  stats.p1 = at(1);
  stats.p5 = at(5);
  stats.p50 = at(50);
  stats.p95 = at(95);
  stats.p99 = at(99);
  stats.p100 = at(100);
  return stats;
}

std::string PackShardFileName(const std::string& kind, int64_t shard) {
  char number[16];
  std::snprintf(number, sizeof(number), "%05lld", static_cast<long long>(shard));
  return kind + "_" + number + ".npy";
}

bool PackNameMentionsGt(const std::string& name) {
  const std::string lower = ToLower(name);
  return lower == "gt" || StartsWith(lower, "gt_") || StartsWith(lower, "gt.") ||
         StartsWith(lower, "gt-");
}

std::string PackManifestToJson(const PackManifest& manifest) {
  // ordered_json keeps the documented key order.
  nlohmann::ordered_json json;
  json["format"] = manifest.format;
  json["version"] = manifest.version;
  json["partition"] = manifest.partition;
  json["width"] = manifest.width;
  json["height"] = manifest.height;
  json["dataset"] = manifest.dataset;
  json["split_dir"] = manifest.split_dir;
  json["split_sha256"] = manifest.split_sha256;
  json["sparse_variant"] = manifest.sparse_variant;
  json["sparse_scale"] = manifest.sparse_scale;
  json["mask_kind"] = manifest.mask_kind;
  json["mask_source"] = manifest.mask_source;
  json["flow_method"] = manifest.flow_method;
  json["world_up"] = nullptr;
  if (manifest.world_up) json["world_up"] = *manifest.world_up;
  if (manifest.depth_valid_range_m) json["depth_valid_range_m"] = *manifest.depth_valid_range_m;
  if (manifest.sparse_depth_m) {
    const SparseDepthStats& s = *manifest.sparse_depth_m;
    nlohmann::ordered_json stats;
    stats["count"] = s.count;
    const std::pair<const char*, double> values[] = {{"p0", s.p0},   {"p1", s.p1},
                                                     {"p5", s.p5},   {"p50", s.p50},
                                                     {"p95", s.p95}, {"p99", s.p99},
                                                     {"p100", s.p100}};
    for (const auto& [key, value] : values) stats[key] = value;
    json["sparse_depth_m"] = std::move(stats);
  }
  json["frames_per_shard"] = manifest.frames_per_shard;
  json["frame_count"] = static_cast<int64_t>(manifest.frame_ids.size());
  json["centre_count"] = manifest.centre_count;
  json["frame_ids"] = manifest.frame_ids;
  return DumpJsonLine(json);
}

PackManifest PackManifestFromJson(const std::string& text, const std::string& source) {
  const nlohmann::json json = ParseJsonText(text, source);
  Check(json.is_object(), source, ": the manifest must be a JSON object");
  for (auto it = json.begin(); it != json.end(); ++it) {
    Check(!PackNameMentionsGt(it.key()), source, ": field '", it.key(),
          "' refers to ground truth; a pack never holds gt (the trainer must not read it)");
  }
  PackManifest manifest;
  manifest.format = RequireString(json, "format", source);
  Check(manifest.format == "dnd_pack", source, ": format '", manifest.format,
        "', expected 'dnd_pack'");
  manifest.version = static_cast<int>(RequireInt(json, "version", source));
  Check(manifest.version == kPackFormatVersion, source, ": pack format version ", manifest.version,
        ", this build reads version ", kPackFormatVersion);
  manifest.partition = RequireString(json, "partition", source);
  Check(manifest.partition == "train" || manifest.partition == "test", source, ": partition '",
        manifest.partition, "' must be train or test");
  manifest.width = static_cast<int>(RequireInt(json, "width", source));
  manifest.height = static_cast<int>(RequireInt(json, "height", source));
  Check(manifest.width > 0 && manifest.height > 0, source, ": width and height must be > 0");
  manifest.dataset = RequireString(json, "dataset", source);
  manifest.split_dir = RequireString(json, "split_dir", source);
  manifest.split_sha256 = RequireString(json, "split_sha256", source);
  manifest.sparse_variant = RequireString(json, "sparse_variant", source);
  manifest.sparse_scale = RequireString(json, "sparse_scale", source);
  manifest.mask_kind = RequireString(json, "mask_kind", source);
  manifest.mask_source = RequireString(json, "mask_source", source);
  manifest.flow_method = RequireString(json, "flow_method", source);
  const nlohmann::json& up = RequireField(json, "world_up", source);
  if (!up.is_null()) {
    Check(up.is_array() && up.size() == 3, source,
          ": world_up must be null or an array of 3 numbers");
    std::array<double, 3> v{};
    for (int i = 0; i < 3; ++i) v[i] = JsonToDouble(up[i], source, "world_up");
    manifest.world_up = v;
  }
  if (json.contains("depth_valid_range_m")) {
    const nlohmann::json& range = json["depth_valid_range_m"];
    Check(range.is_array() && range.size() == 2, source,
          ": depth_valid_range_m must be [min, max]");
    const std::array<double, 2> r = {JsonToDouble(range[0], source, "depth_valid_range_m"),
                                     JsonToDouble(range[1], source, "depth_valid_range_m")};
    Check(r[0] >= 0 && r[1] > r[0], source, ": depth_valid_range_m must satisfy 0 <= min < max");
    manifest.depth_valid_range_m = r;
  }
  if (json.contains("sparse_depth_m")) {
    const nlohmann::json& sparse = json["sparse_depth_m"];
    const std::string where = source + ": sparse_depth_m";
    SparseDepthStats s;
    s.count = RequireInt(sparse, "count", where);
    double* fields[] = {&s.p0, &s.p1, &s.p5, &s.p50, &s.p95, &s.p99, &s.p100};
    const char* names[] = {"p0", "p1", "p5", "p50", "p95", "p99", "p100"};
    for (int i = 0; i < 7; ++i) {
      *fields[i] = RequireDouble(sparse, names[i], where);
      Check(i == 0 || *fields[i] >= *fields[i - 1], source,
            ": sparse_depth_m percentiles must not decrease (", names[i], ")");
    }
    Check(s.count >= 0 && s.p0 >= 0, source, ": sparse_depth_m must hold a count and depths >= 0");
    manifest.sparse_depth_m = s;
  }
  manifest.frames_per_shard = RequireInt(json, "frames_per_shard", source);
  Check(manifest.frames_per_shard > 0, source, ": frames_per_shard must be > 0");
  manifest.centre_count = RequireInt(json, "centre_count", source);
  const nlohmann::json& ids = RequireField(json, "frame_ids", source);
  Check(ids.is_array(), source, ": frame_ids must be an array");
  for (const nlohmann::json& id : ids) {
    Check(id.is_string(), source, ": frame_ids must hold strings");
    manifest.frame_ids.push_back(id.get<std::string>());
  }
  const int64_t frame_count = RequireInt(json, "frame_count", source);
  Check(frame_count == static_cast<int64_t>(manifest.frame_ids.size()), source, ": frame_count ",
        frame_count, " but ", manifest.frame_ids.size(), " frame_ids");
  return manifest;
}

}  // namespace dnd
