// `dnd audit gt|sparse`: measures a split's ground truth (or sparse input) against exact depth
// wherever an oracle exists (every capture of `dnd synth`, kapture and TUM form).
//
// The oracle folder is a `dnd synth` output (DIR with DIR/oracle/, DIR/kapture/, DIR/tum/) or
// its oracle/ folder itself. A split frame is matched to the oracle image through
// oracle/people.jsonl: kapture frames by (sensor_id, timestamp), TUM frames by (sequence,
// rgb file name). The oracle's z-depth and instance mask are resampled into the split's camera
// with the nearest raw pixel (the same map as the rgb's undistortion), so that no depth is ever
// blended across an edge.
//
// Regions: F = pixels of an oracle person instance, B = the others; only pixels with an oracle
// depth count. Each region is summarised over all pixels, per oracle-depth bin and (F only) per
// person-speed bin (|velocity_world| of the instance at the image time). Relative error =
// (value - exact) / exact: positive = too far, negative = too near.
//
// AUDIT.json fields:
//   kind              "gt" | "sparse"
//   split, oracle     absolute paths
//   partition         the partitions audited ("train,test" by default)
//   frames            frames audited; frames_without_oracle, frames_without_value: skipped
//   depth_bins_m      lower edges of the depth bins (the last bin is open)
//   speed_bins_mps    lower edges of the speed bins
//   buckets           [{region "F"|"B", bin_kind "all"|"depth"|"speed", bin "0-5" ...,
//                       region_pixels, covered, coverage (covered / region_pixels),
//                       median_rel_abs, p90_rel_abs, median_abs_m, p90_abs_m,
//                       median_signed_m, within_5, within_10 (shares of covered),
//                       far_5, far_10, near_5, near_10 (shares of covered, > 5 % / 10 %)}]
//   images            folder of the per-frame PNGs (when written)
// Per-frame PNGs (images/<id>.png): the rgb at half brightness; covered pixels green (within
// 5 %), yellow (5-10 %), red (more than 10 % too far), blue (more than 10 % too near).
#pragma once

#include <nlohmann/json.hpp>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/split.h"

namespace dnd {

// Options of AuditAgainstOracle().
struct OracleAuditOptions {
  // "gt" audits frame.gt; "sparse" audits frame.sparse.
  std::string kind = "gt";
  // Partitions of the centre frames to audit (context frames never).
  std::vector<std::string> partitions = {"train", "test"};
  // Lower edges of the depth bins in metres, increasing, from 0.
  std::vector<double> depth_bins_m = {0, 5, 10, 20};
  // Lower edges of the person-speed bins in m/s, increasing, from 0.
  std::vector<double> speed_bins_mps = {0, 0.1, 0.5, 1.0, 1.3};
  // Audit at most this many frames (0 = all), spread evenly over the capture.
  int64_t limit_frames = 0;
  // Write one PNG per frame into this folder ("" = none).
  std::filesystem::path image_dir;

  // Throws dnd::Error when an option is out of range.
  void Check() const;
};

// Statistics of one (region, bin) bucket.
struct AuditBucket {
  std::string region;    // "F" or "B"
  std::string bin_kind;  // "all", "depth" or "speed"
  std::string bin;       // "all" or "<lo>-<hi>" / "<lo>+"
  int64_t region_pixels = 0;
  int64_t covered = 0;
  int64_t within_5 = 0, within_10 = 0;
  int64_t far_5 = 0, far_10 = 0, near_5 = 0, near_10 = 0;
  // Histograms: |relative error| in 0.0005 steps up to 2 (last bin: beyond); absolute error
  // in 0.1 mm steps up to 2 m (last bin: beyond); signed absolute error in 0.1 mm steps in
  // [-2 m, 2 m] (first and last bins: beyond).
  std::vector<int64_t> rel_abs_hist, abs_hist, signed_hist;

  AuditBucket();
  // Adds one covered pixel's value against the exact depth.
  void Add(float value_m, float exact_m);
  // Returns the bucket's summary as JSON (the fields of AUDIT.json's buckets).
  nlohmann::json ToJson() const;
};

// The result of an audit.
struct OracleAudit {
  std::string kind;
  int64_t frames = 0;
  int64_t frames_without_oracle = 0;
  int64_t frames_without_value = 0;
  std::vector<AuditBucket> buckets;

  // Returns the bucket of `region`, `bin_kind`, `bin`; throws dnd::Error when absent.
  const AuditBucket& Find(const std::string& region, const std::string& bin_kind,
                          const std::string& bin) const;
};

// Audits `split` against the oracle of `oracle_dir`. Throws dnd::Error naming the file when the
// oracle is missing or unreadable, or when no frame of the split matches it.
OracleAudit AuditAgainstOracle(const Split& split, const std::filesystem::path& oracle_dir,
                               const OracleAuditOptions& options);

// Returns AUDIT.json's contents for `audit`.
nlohmann::json OracleAuditToJson(const OracleAudit& audit, const Split& split,
                                 const std::filesystem::path& oracle_dir,
                                 const OracleAuditOptions& options);

// Returns the one-line summary of a region's "all" bucket, e.g.
// "F: coverage 3.20 % (1234 of 38562 px), within 10 % 95.1 %, far > 10 % 0.8 %, ...",
// ending with the median and 90th-percentile absolute and the median signed error in mm.
std::string AuditSummaryLine(const AuditBucket& bucket);

}  // namespace dnd
