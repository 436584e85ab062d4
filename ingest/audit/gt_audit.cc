#include "ingest/audit/gt_audit.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <optional>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/kapture/kapture_reader.h"
#include "ingest/kapture/undistortion.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

constexpr double kRelStep = 0.0005;
constexpr int kRelBins = 4000;  // |rel| up to 2
constexpr double kAbsStep_m = 1e-4;
constexpr int kAbsBins = 20000;  // up to 2 m

// The oracle of one image.
struct OracleEntry {
  std::string depth_path;  // relative to the oracle folder
  std::string mask_path;
  std::string camera_key;  // kapture sensor id, or "tum:<sequence>"
  std::map<int, double> speed_mps;
};

// Where the oracle lives and what it holds.
struct OracleIndex {
  fs::path root;    // the synth output folder
  fs::path oracle;  // root/oracle
  std::map<std::string, OracleEntry> by_key;
};

std::string KaptureKey(const std::string& sensor, int64_t timestamp_us) {
  return "kapture:" + sensor + "@" + std::to_string(timestamp_us);
}
std::string TumKey(const std::string& sequence, int64_t timestamp_us) {
  return "tum:" + sequence + "@" + std::to_string(timestamp_us);
}

std::string WithTiffExtension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) {
    return path + ".tiff";
  }
  return path.substr(0, dot) + ".tiff";
}

OracleIndex IndexOracle(const fs::path& dir) {
  OracleIndex index;
  if (fs::exists(dir / "oracle" / "people.jsonl")) {
    index.root = dir;
    index.oracle = dir / "oracle";
  } else if (fs::exists(dir / "people.jsonl")) {
    index.oracle = dir;
    index.root = dir.parent_path();
  } else {
    Fail(dir.string(), ": no oracle (expected oracle/people.jsonl of a `dnd synth` output)");
  }
  const fs::path people = index.oracle / "people.jsonl";
  std::ifstream in(people);
  Check(static_cast<bool>(in), people.string(), ": cannot open");
  std::string line;
  for (int64_t number = 1; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const std::string where = people.string() + ":" + std::to_string(number);
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(line);
    } catch (const std::exception&) {
      Fail(where, ": not valid JSON");
    }
    Check(j.is_object() && j.contains("timestamp_us") && j["timestamp_us"].is_number_integer() &&
              j.contains("sensor_id") && j["sensor_id"].is_string(),
          where, ": expected timestamp_us and sensor_id");
    const int64_t t = j["timestamp_us"].get<int64_t>();
    OracleEntry base;
    if (j.contains("people") && j["people"].is_array()) {
      for (const nlohmann::json& p : j["people"]) {
        if (!p.contains("id") || !p.contains("velocity_world")) continue;
        const nlohmann::json& v = p["velocity_world"];
        if (!v.is_array() || v.size() != 3) continue;
        const double speed =
            std::sqrt(std::pow(v[0].get<double>(), 2) + std::pow(v[1].get<double>(), 2) +
                      std::pow(v[2].get<double>(), 2));
        base.speed_mps[p["id"].get<int>()] = speed;
      }
    }
    if (j.contains("kapture_image") && j["kapture_image"].is_string()) {
      OracleEntry entry = base;
      const std::string image = j["kapture_image"].get<std::string>();
      entry.depth_path = "kapture/depth/" + WithTiffExtension(image);
      entry.mask_path = "kapture/masks/" + image;
      entry.camera_key = j["sensor_id"].get<std::string>();
      index.by_key[KaptureKey(entry.camera_key, t)] = entry;
    }
    if (j.contains("tum_sequence") && j["tum_sequence"].is_string() && j.contains("tum_image") &&
        j["tum_image"].is_string()) {
      OracleEntry entry = base;
      const std::string sequence = j["tum_sequence"].get<std::string>();
      const std::string image = j["tum_image"].get<std::string>();
      entry.depth_path = "tum/" + sequence + "/depth/" + WithTiffExtension(image);
      entry.mask_path = "tum/" + sequence + "/masks/" + image;
      entry.camera_key = "tum:" + sequence;
      index.by_key[TumKey(sequence, t)] = entry;
    }
  }
  Check(!index.by_key.empty(), people.string(), ": no image entries");
  return index;
}

// Raw (distorted) cameras of the oracle's images, read once.
class RawCameras {
 public:
  explicit RawCameras(const fs::path& root) : root_(root) {}

  const Camera& Get(const std::string& key) {
    const auto it = cameras_.find(key);
    if (it != cameras_.end()) return it->second;
    if (key.rfind("tum:", 0) == 0) {
      const fs::path path = root_ / "tum" / key.substr(4) / "calibration.json";
      nlohmann::json j;
      try {
        j = nlohmann::json::parse(ReadFileToString(path));
      } catch (const nlohmann::json::exception&) {
        Fail(path.string(), ": not valid JSON");
      }
      return cameras_.emplace(key, CameraFromJson(j, path.string())).first->second;
    }
    if (!kapture_) kapture_ = std::make_unique<KaptureCapture>(ReadKapture(root_ / "kapture"));
    const KaptureSensor& sensor = kapture_->Sensor(key);
    Check(sensor.camera.has_value(), (root_ / "kapture").string(), ": sensor '", key,
          "' has no camera model");
    return cameras_.emplace(key, *sensor.camera).first->second;
  }

 private:
  fs::path root_;
  std::unique_ptr<KaptureCapture> kapture_;
  std::map<std::string, Camera> cameras_;
};

std::string BinName(const std::vector<double>& edges, size_t i) {
  auto format = [](double v) {
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%g", v);
    return std::string(buffer);
  };
  if (i + 1 < edges.size()) return format(edges[i]) + "-" + format(edges[i + 1]);
  return format(edges[i]) + "+";
}

size_t BinOf(const std::vector<double>& edges, double value) {
  size_t bin = 0;
  while (bin + 1 < edges.size() && value >= edges[bin + 1]) ++bin;
  return bin;
}

// Quantile of a histogram whose bin i covers [i * step, (i + 1) * step) after `offset` bins.
double HistQuantile(const std::vector<int64_t>& hist, double q, double step, double origin) {
  int64_t total = 0;
  for (int64_t n : hist) total += n;
  if (total == 0) return std::nan("");
  const double target = q * static_cast<double>(total);
  int64_t cumulative = 0;
  for (size_t i = 0; i < hist.size(); ++i) {
    if (hist[i] == 0) continue;
    if (static_cast<double>(cumulative + hist[i]) >= target) {
      const double inside = (target - static_cast<double>(cumulative)) / hist[i];
      return origin + (static_cast<double>(i) + inside) * step;
    }
    cumulative += hist[i];
  }
  return origin + static_cast<double>(hist.size()) * step;
}

double Share(int64_t part, int64_t whole) {
  return whole > 0 ? static_cast<double>(part) / static_cast<double>(whole) : std::nan("");
}

void Paint(RgbImage& image, int x, int y, uint8_t r, uint8_t g, uint8_t b) {
  image.at(x, y, 0) = r;
  image.at(x, y, 1) = g;
  image.at(x, y, 2) = b;
}

// Where each kind of bucket starts in OracleAudit::buckets.
struct BucketLayout {
  std::map<std::string, size_t> all_index;
  std::map<std::string, size_t> depth_first;
  size_t speed_first = 0;
};

// Appends the buckets: per region "all", then its depth bins; then the speed bins (F only).
BucketLayout AddBuckets(const OracleAuditOptions& options, OracleAudit* audit) {
  BucketLayout layout;
  for (const std::string region : {"F", "B"}) {
    AuditBucket all;
    all.region = region;
    all.bin_kind = "all";
    all.bin = "all";
    layout.all_index[region] = audit->buckets.size();
    audit->buckets.push_back(all);
    layout.depth_first[region] = audit->buckets.size();
    for (size_t i = 0; i < options.depth_bins_m.size(); ++i) {
      AuditBucket bucket;
      bucket.region = region;
      bucket.bin_kind = "depth";
      bucket.bin = BinName(options.depth_bins_m, i);
      audit->buckets.push_back(bucket);
    }
  }
  layout.speed_first = audit->buckets.size();
  for (size_t i = 0; i < options.speed_bins_mps.size(); ++i) {
    AuditBucket bucket;
    bucket.region = "F";
    bucket.bin_kind = "speed";
    bucket.bin = BinName(options.speed_bins_mps, i);
    audit->buckets.push_back(bucket);
  }
  return layout;
}

// The split indices to audit: frames of the chosen partitions (never context), evenly spread
// when options.limit_frames caps them.
std::vector<size_t> SelectAuditFrames(const Split& split, const OracleAuditOptions& options) {
  std::vector<size_t> selected;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const FrameRecord& frame = split.frames[i];
    if (frame.partition == Partition::kContext) continue;
    const std::string name = PartitionName(frame.partition);
    if (std::find(options.partitions.begin(), options.partitions.end(), name) ==
        options.partitions.end()) {
      continue;
    }
    selected.push_back(i);
  }
  if (options.limit_frames > 0 && static_cast<int64_t>(selected.size()) > options.limit_frames) {
    std::vector<size_t> spread;
    for (int64_t k = 0; k < options.limit_frames; ++k) {
      spread.push_back(selected[static_cast<size_t>(k * static_cast<int64_t>(selected.size()) /
                                                    options.limit_frames)]);
    }
    selected.swap(spread);
  }
  return selected;
}

// The oracle image of a frame (by sensor or sequence and its microsecond time), or null.
const OracleEntry* FindOracleEntry(const OracleIndex& index, const FrameRecord& frame) {
  if (!frame.timestamp_ns || *frame.timestamp_ns % 1000 != 0) return nullptr;
  const int64_t t_us = *frame.timestamp_ns / 1000;
  for (const std::string& key : {KaptureKey(frame.sensor_id, t_us), TumKey(frame.sequence, t_us)}) {
    const auto it = index.by_key.find(key);
    if (it != index.by_key.end()) return &it->second;
  }
  return nullptr;
}

// Colours one audited pixel by its relative error: green within 5 %, red > 10 % too far,
// blue > 10 % too near, yellow between.
void PaintAuditPixel(RgbImage* picture, int x, int y, float value, float exact) {
  const double rel = (static_cast<double>(value) - exact) / exact;
  if (std::abs(rel) <= 0.05) {
    Paint(*picture, x, y, 0, 255, 0);
  } else if (rel > 0.10) {
    Paint(*picture, x, y, 255, 0, 0);
  } else if (rel < -0.10) {
    Paint(*picture, x, y, 0, 96, 255);
  } else {
    Paint(*picture, x, y, 255, 255, 0);
  }
}

}  // namespace

void OracleAuditOptions::Check() const {
  dnd::Check(kind == "gt" || kind == "sparse", "audit: kind must be gt or sparse, not '", kind,
             "'");
  dnd::Check(!partitions.empty(), "audit: no partition to audit");
  for (const std::string& p : partitions) {
    dnd::Check(p == "train" || p == "test", "audit: unknown partition '", p,
               "' (expected train or test)");
  }
  for (const std::vector<double>* edges : {&depth_bins_m, &speed_bins_mps}) {
    dnd::Check(!edges->empty() && edges->front() == 0.0,
               "audit: bin edges must start at 0 and increase");
    for (size_t i = 1; i < edges->size(); ++i) {
      dnd::Check((*edges)[i] > (*edges)[i - 1], "audit: bin edges must start at 0 and increase");
    }
  }
  dnd::Check(limit_frames >= 0, "audit: --limit-frames must be >= 0");
}

AuditBucket::AuditBucket()
    : rel_abs_hist(kRelBins + 1, 0), abs_hist(kAbsBins + 1, 0), signed_hist(2 * kAbsBins + 2, 0) {}

void AuditBucket::Add(float value_m, float exact_m) {
  ++covered;
  const double error = static_cast<double>(value_m) - exact_m;
  const double rel = error / exact_m;
  const double rel_abs = std::abs(rel);
  within_5 += rel_abs <= 0.05 ? 1 : 0;
  within_10 += rel_abs <= 0.10 ? 1 : 0;
  far_5 += rel > 0.05 ? 1 : 0;
  far_10 += rel > 0.10 ? 1 : 0;
  near_5 += rel < -0.05 ? 1 : 0;
  near_10 += rel < -0.10 ? 1 : 0;
  rel_abs_hist[std::min<size_t>(kRelBins, static_cast<size_t>(rel_abs / kRelStep))] += 1;
  abs_hist[std::min<size_t>(kAbsBins, static_cast<size_t>(std::abs(error) / kAbsStep_m))] += 1;
  const double shifted = error / kAbsStep_m + kAbsBins + 1;
  signed_hist[static_cast<size_t>(std::clamp(shifted, 0.0, 2.0 * kAbsBins + 1))] += 1;
}

nlohmann::json AuditBucket::ToJson() const {
  nlohmann::json j;
  j["region"] = region;
  j["bin_kind"] = bin_kind;
  j["bin"] = bin;
  j["region_pixels"] = region_pixels;
  j["covered"] = covered;
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  j["coverage"] = number(Share(covered, region_pixels));
  j["median_rel_abs"] = number(HistQuantile(rel_abs_hist, 0.5, kRelStep, 0));
  j["p90_rel_abs"] = number(HistQuantile(rel_abs_hist, 0.9, kRelStep, 0));
  j["median_abs_m"] = number(HistQuantile(abs_hist, 0.5, kAbsStep_m, 0));
  j["p90_abs_m"] = number(HistQuantile(abs_hist, 0.9, kAbsStep_m, 0));
  j["median_signed_m"] =
      number(HistQuantile(signed_hist, 0.5, kAbsStep_m, -(kAbsBins + 1) * kAbsStep_m));
  j["within_5"] = number(Share(within_5, covered));
  j["within_10"] = number(Share(within_10, covered));
  j["far_5"] = number(Share(far_5, covered));
  j["far_10"] = number(Share(far_10, covered));
  j["near_5"] = number(Share(near_5, covered));
  j["near_10"] = number(Share(near_10, covered));
  return j;
}

const AuditBucket& OracleAudit::Find(const std::string& region, const std::string& bin_kind,
                                     const std::string& bin) const {
  for (const AuditBucket& bucket : buckets) {
    if (bucket.region == region && bucket.bin_kind == bin_kind && bucket.bin == bin) return bucket;
  }
  Fail("audit: no bucket ", region, " ", bin_kind, " ", bin);
}

OracleAudit AuditAgainstOracle(const Split& split, const fs::path& oracle_dir,
                               const OracleAuditOptions& options) {
  options.Check();
  const OracleIndex index = IndexOracle(oracle_dir);
  RawCameras raw_cameras(index.root);
  std::map<std::string, std::unique_ptr<Undistorter>> undistorters;

  OracleAudit audit;
  audit.kind = options.kind;
  const BucketLayout layout = AddBuckets(options, &audit);

  const std::vector<size_t> selected = SelectAuditFrames(split, options);
  if (!options.image_dir.empty()) CreateDirectories(options.image_dir);
  Progress progress("audit " + options.kind, static_cast<int64_t>(selected.size()));
  for (size_t i : selected) {
    progress.Advance();
    const FrameRecord& frame = split.frames[i];
    const std::string& relative = options.kind == "gt" ? frame.gt : frame.sparse;
    if (relative.empty()) {
      ++audit.frames_without_value;
      continue;
    }
    const OracleEntry* entry = FindOracleEntry(index, frame);
    if (entry == nullptr) {
      ++audit.frames_without_oracle;
      continue;
    }
    const Camera& raw = raw_cameras.Get(entry->camera_key);
    std::unique_ptr<Undistorter>& undistorter =
        undistorters[entry->camera_key + "|" + CameraToJson(frame.camera).dump()];
    if (!undistorter) undistorter = std::make_unique<Undistorter>(raw, frame.camera);
    const fs::path depth_path = index.oracle / entry->depth_path;
    const fs::path mask_path = index.oracle / entry->mask_path;
    const DepthMap exact =
        undistorter->Depth(ReadDepth(depth_path, DepthEncoding()), depth_path.string());
    const InstanceMask mask = undistorter->Mask(ReadInstanceMask(mask_path), mask_path.string());
    const std::string kind = options.kind == "gt" ? "gt" : "sparse";
    const auto encoding = split.info.encodings.find(kind);
    const DepthMap value =
        ReadDepth(split.Resolve(relative),
                  encoding != split.info.encodings.end() ? encoding->second : DepthEncoding(),
                  frame.camera.width, frame.camera.height);
    Check(value.width == exact.width && value.height == exact.height, frame.id, ": ", kind,
          " is ", value.width, "x", value.height, " but the oracle resamples to ", exact.width, "x",
          exact.height);
    RgbImage picture;
    if (!options.image_dir.empty()) {
      picture = ReadRgb(split.Resolve(frame.rgb));
      for (uint8_t& v : picture.data) v = static_cast<uint8_t>(v / 2);
    }
    ++audit.frames;
    for (int y = 0; y < exact.height; ++y) {
      for (int x = 0; x < exact.width; ++x) {
        const float o = exact.at(x, y);
        if (!(o > 0) || !std::isfinite(o)) continue;
        const int id = mask.at(x, y);
        const std::string region = id > 0 ? "F" : "B";
        AuditBucket& all = audit.buckets[layout.all_index.at(region)];
        AuditBucket& depth_bin =
            audit.buckets[layout.depth_first.at(region) + BinOf(options.depth_bins_m, o)];
        AuditBucket* speed_bin = nullptr;
        if (id > 0) {
          const auto speed = entry->speed_mps.find(id);
          if (speed != entry->speed_mps.end()) {
            speed_bin = &audit.buckets[layout.speed_first + BinOf(options.speed_bins_mps, speed->second)];
          }
        }
        ++all.region_pixels;
        ++depth_bin.region_pixels;
        if (speed_bin != nullptr) ++speed_bin->region_pixels;
        const float v = value.at(x, y);
        if (!(v > 0) || !std::isfinite(v)) continue;
        all.Add(v, o);
        depth_bin.Add(v, o);
        if (speed_bin != nullptr) speed_bin->Add(v, o);
        if (!picture.empty() && picture.width == exact.width && picture.height == exact.height) {
          PaintAuditPixel(&picture, x, y, v, o);
        }
      }
    }
    if (!picture.empty()) WriteRgb(options.image_dir / (frame.id + ".png"), picture);
  }
  progress.Finish();
  Check(audit.frames > 0, split.dir.string(), ": no frame of the split has both a ", options.kind,
        " file and an oracle image in ", oracle_dir.string(), " (", audit.frames_without_oracle,
        " without oracle, ", audit.frames_without_value, " without ", options.kind, ")");
  return audit;
}

nlohmann::json OracleAuditToJson(const OracleAudit& audit, const Split& split,
                                 const fs::path& oracle_dir, const OracleAuditOptions& options) {
  nlohmann::json j;
  j["kind"] = audit.kind;
  j["split"] = fs::absolute(split.dir).lexically_normal().string();
  j["oracle"] = fs::absolute(oracle_dir).lexically_normal().string();
  j["partition"] = Join(options.partitions, ",");
  j["frames"] = audit.frames;
  j["frames_without_oracle"] = audit.frames_without_oracle;
  j["frames_without_value"] = audit.frames_without_value;
  j["depth_bins_m"] = options.depth_bins_m;
  j["speed_bins_mps"] = options.speed_bins_mps;
  j["buckets"] = nlohmann::json::array();
  for (const AuditBucket& bucket : audit.buckets) j["buckets"].push_back(bucket.ToJson());
  if (!options.image_dir.empty()) j["images"] = options.image_dir.string();
  return j;
}

std::string AuditSummaryLine(const AuditBucket& bucket) {
  char buffer[640];
  std::snprintf(buffer, sizeof(buffer),
                "%s: coverage %.2f %% (%lld of %lld px), within 5 %% %.1f %%, within 10 %% %.1f "
                "%%, far > 10 %% %.2f %%, near > 10 %% %.2f %%, median |rel| %.4f, p90 |rel| "
                "%.4f, median |error| %.2f mm, p90 |error| %.2f mm, median signed %+.2f mm",
                bucket.region.c_str(), 100.0 * Share(bucket.covered, bucket.region_pixels),
                static_cast<long long>(bucket.covered),
                static_cast<long long>(bucket.region_pixels),
                100.0 * Share(bucket.within_5, bucket.covered),
                100.0 * Share(bucket.within_10, bucket.covered),
                100.0 * Share(bucket.far_10, bucket.covered),
                100.0 * Share(bucket.near_10, bucket.covered),
                HistQuantile(bucket.rel_abs_hist, 0.5, kRelStep, 0),
                HistQuantile(bucket.rel_abs_hist, 0.9, kRelStep, 0),
                1e3 * HistQuantile(bucket.abs_hist, 0.5, kAbsStep_m, 0),
                1e3 * HistQuantile(bucket.abs_hist, 0.9, kAbsStep_m, 0),
                1e3 * HistQuantile(bucket.signed_hist, 0.5, kAbsStep_m,
                                   -(kAbsBins + 1) * kAbsStep_m));
  return buffer;
}

}  // namespace dnd
