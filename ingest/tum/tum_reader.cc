#include "ingest/tum/tum_reader.h"

#include <algorithm>
#include <cmath>
#include <tuple>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

namespace {

// Calls `handle(fields, line_number)` for every non-comment line of `path`.
template <typename Handler>
void ForEachDataLine(const std::filesystem::path& path, Handler handle) {
  const std::vector<std::string> lines = ReadLines(path);
  for (size_t i = 0; i < lines.size(); ++i) {
    const std::string_view line = Trim(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    handle(SplitWhitespace(line), static_cast<int>(i + 1));
  }
}

int64_t ParseTimestamp(const std::string& text, const std::filesystem::path& path, int line) {
  const std::optional<int64_t> ns = ParseDecimalToNanoseconds(text, 1'000'000'000);
  if (!ns) Fail(path.string(), ":", line, ": malformed timestamp '", text, "'");
  return *ns;
}

void CheckIncreasing(int64_t previous, int64_t current, bool has_previous,
                     const std::filesystem::path& path, int line) {
  if (!has_previous) return;
  if (current == previous) {
    Fail(path.string(), ":", line, ": duplicate timestamp ",
         FormatNanosecondsAsSeconds(current, 6));
  }
  if (current < previous) {
    Fail(path.string(), ":", line, ": timestamps are not sorted (",
         FormatNanosecondsAsSeconds(current, 6), " after ", FormatNanosecondsAsSeconds(previous, 6),
         ")");
  }
}

}  // namespace

std::vector<TumListEntry> ReadTumFileList(const std::filesystem::path& path) {
  std::vector<TumListEntry> out;
  ForEachDataLine(path, [&](const std::vector<std::string>& fields, int line) {
    if (fields.size() != 2) {
      Fail(path.string(), ":", line, ": expected 'timestamp filename', got ", fields.size(),
           " fields");
    }
    TumListEntry entry;
    entry.timestamp_ns = ParseTimestamp(fields[0], path, line);
    entry.path = fields[1];
    entry.line = line;
    CheckIncreasing(out.empty() ? 0 : out.back().timestamp_ns, entry.timestamp_ns, !out.empty(),
                    path, line);
    out.push_back(entry);
  });
  return out;
}

std::vector<TumPoseEntry> ReadTumGroundtruth(const std::filesystem::path& path,
                                             int64_t* num_duplicates) {
  std::vector<TumPoseEntry> out;
  int64_t duplicates = 0;
  ForEachDataLine(path, [&](const std::vector<std::string>& fields, int line) {
    if (fields.size() != 8) {
      Fail(path.string(), ":", line, ": expected 'timestamp tx ty tz qx qy qz qw', got ",
           fields.size(), " fields");
    }
    TumPoseEntry entry;
    entry.timestamp_ns = ParseTimestamp(fields[0], path, line);
    double v[7];
    for (int k = 0; k < 7; ++k) {
      const std::optional<double> value = ParseDouble(fields[k + 1]);
      if (!value || !std::isfinite(*value)) {
        Fail(path.string(), ":", line, ": malformed number '", fields[k + 1], "'");
      }
      v[k] = *value;
    }
    // Scalar last: qx qy qz qw.
    const double qx = v[3], qy = v[4], qz = v[5], qw = v[6];
    if (QuaternionNormError(qw, qx, qy, qz) > 1e-3) {
      Fail(path.string(), ":", line, ": quaternion (qx qy qz qw) = (", qx, " ", qy, " ", qz, " ",
           qw, ") is not a unit quaternion");
    }
    entry.world_from_cam = Rigid3d::FromWxyz(qw, qx, qy, qz, v[0], v[1], v[2]);
    entry.line = line;
    if (!out.empty() && entry.timestamp_ns == out.back().timestamp_ns) {
      ++duplicates;
      return;
    }
    CheckIncreasing(out.empty() ? 0 : out.back().timestamp_ns, entry.timestamp_ns, !out.empty(),
                    path, line);
    out.push_back(entry);
  });
  if (num_duplicates != nullptr) *num_duplicates = duplicates;
  return out;
}

std::vector<std::pair<size_t, size_t>> AssociateTimestamps(const std::vector<int64_t>& first,
                                                           const std::vector<int64_t>& second,
                                                           const TumAssociationOptions& options) {
  Check(options.max_difference_ns > 0, "association: max difference must be > 0");
  std::vector<int64_t> shifted(second.size());
  for (size_t j = 0; j < second.size(); ++j) shifted[j] = second[j] + options.offset_ns;
  std::vector<size_t> order(second.size());
  for (size_t j = 0; j < order.size(); ++j) order[j] = j;
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return shifted[a] < shifted[b]; });
  std::vector<int64_t> sorted(order.size());
  for (size_t k = 0; k < order.size(); ++k) sorted[k] = shifted[order[k]];
  // Candidate pairs (difference, a, b) as associate.py builds them.
  std::vector<std::tuple<int64_t, int64_t, int64_t, size_t, size_t>> candidates;
  for (size_t i = 0; i < first.size(); ++i) {
    const int64_t a = first[i];
    auto it = std::upper_bound(sorted.begin(), sorted.end(), a - options.max_difference_ns);
    for (; it != sorted.end() && *it < a + options.max_difference_ns; ++it) {
      const size_t j = order[it - sorted.begin()];
      const int64_t diff = std::llabs(a - shifted[j]);
      if (diff < options.max_difference_ns) candidates.emplace_back(diff, a, second[j], i, j);
    }
  }
  std::sort(candidates.begin(), candidates.end());
  std::vector<bool> used_first(first.size(), false), used_second(second.size(), false);
  std::vector<std::pair<size_t, size_t>> matches;
  for (const auto& [diff, a, b, i, j] : candidates) {
    if (used_first[i] || used_second[j]) continue;
    used_first[i] = used_second[j] = true;
    matches.emplace_back(i, j);
  }
  std::sort(matches.begin(), matches.end());
  return matches;
}

bool TumCalibration::HasDistortion() const {
  for (double d : distortion) {
    if (d != 0.0) return true;
  }
  return false;
}

TumCalibration TumPublishedCalibration(const std::string& sequence_name) {
  const std::string name = ToLower(sequence_name);
  auto has = [&](const char* a, const char* b) {
    return name.find(a) != std::string::npos || name.find(b) != std::string::npos;
  };
  // Published at the TUM RGB-D benchmark's "file formats" page (colour camera; the depth
  // images are registered to it). OpenCV pixel convention; converted below.
  TumCalibration out;
  if (has("freiburg1", "fr1")) {
    out.name = "fr1";
    out.camera = Camera::Pinhole(640, 480, 517.3, 516.5, 318.6, 255.3);
    out.distortion = {0.2624, -0.9531, -0.0054, 0.0026, 1.1633};
  } else if (has("freiburg2", "fr2")) {
    out.name = "fr2";
    out.camera = Camera::Pinhole(640, 480, 520.9, 521.0, 325.1, 249.7);
    out.distortion = {0.2312, -0.7849, -0.0033, -0.0001, 0.9172};
  } else if (has("freiburg3", "fr3")) {
    out.name = "fr3";
    out.camera = Camera::Pinhole(640, 480, 535.4, 539.2, 320.1, 247.6);
    out.distortion = {0, 0, 0, 0, 0};
  } else {
    Fail("sequence '", sequence_name,
         "': cannot tell fr1/fr2/fr3 from its name (expected 'freiburg1', 'freiburg2' or "
         "'freiburg3'); pass --camera FILE");
  }
  ConvertPrincipalPointFromOpenCv(&out.camera);
  return out;
}

DepthMap ReadTumDepth(const std::filesystem::path& path) {
  DepthEncoding encoding;
  encoding.format = "png16";
  encoding.scale = kTumDepthScale;
  return ReadDepth(path, encoding);
}

}  // namespace dnd
