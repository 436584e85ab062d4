#include "metrics/testing/synthetic_eval_data.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

// Uniform double in [0, 1) from the generator (portable: no std distributions).
double Uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double Normal(std::mt19937_64& rng) {
  const double u1 = std::max(Uniform(rng), 1e-300), u2 = Uniform(rng);
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

}  // namespace

SyntheticEvalImage MakeSyntheticEvalImage(int width, int height, int num_people,
                                          double hole_fraction, uint64_t seed) {
  std::mt19937_64 rng(seed);
  SyntheticEvalImage image;
  image.gt = DepthMap(width, height, 1, 0.0f);
  image.mask = InstanceMask(width, height, 1, 0);
  image.rgb = RgbImage(width, height, 3, 0);
  // Room: depth grows towards the image centre row (a corridor), 2..8 m.
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const double u = (x + 0.5) / width - 0.5, v = (y + 0.5) / height - 0.5;
      const double depth = 8.0 - 12.0 * std::max(std::abs(u), std::abs(v));
      image.gt.at(x, y) = static_cast<float>(std::clamp(depth, 2.0, 8.0));
      const uint8_t grey = static_cast<uint8_t>(60 + 20 * depth);
      for (int c = 0; c < 3; ++c) image.rgb.at(x, y, c) = grey;
    }
  }
  for (int k = 0; k < num_people; ++k) {
    const int w = std::max(2, static_cast<int>(width * (0.06 + 0.06 * Uniform(rng))));
    const int h = std::max(4, static_cast<int>(height * (0.3 + 0.3 * Uniform(rng))));
    const int x0 = static_cast<int>(Uniform(rng) * std::max(1, width - w));
    const int y0 = std::max(0, height - h - static_cast<int>(Uniform(rng) * height * 0.2));
    const double depth = 1.0 + 3.0 * Uniform(rng);
    const uint8_t colour[3] = {static_cast<uint8_t>(40 + 200 * Uniform(rng)),
                               static_cast<uint8_t>(40 + 200 * Uniform(rng)),
                               static_cast<uint8_t>(40 + 200 * Uniform(rng))};
    for (int y = y0; y < std::min(height, y0 + h); ++y) {
      for (int x = x0; x < std::min(width, x0 + w); ++x) {
        if (image.gt.at(x, y) <= depth) continue;  // behind what is already there
        image.gt.at(x, y) = static_cast<float>(depth + 0.01 * (x - x0) / w);
        image.mask.at(x, y) = static_cast<uint16_t>(k + 1);
        for (int c = 0; c < 3; ++c) image.rgb.at(x, y, c) = colour[c];
      }
    }
  }
  for (float& g : image.gt.data) {
    if (Uniform(rng) < hole_fraction) g = 0.0f;
  }
  return image;
}

DepthMap MakeNoisyPrediction(const DepthMap& gt, double log_sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  DepthMap pred = gt;
  for (int y = 0; y < gt.height; ++y) {
    float last = 1.0f;
    for (int x = 0; x < gt.width; ++x) {
      float& v = pred.at(x, y);
      if (v > 0) {
        last = v;
      } else {
        v = last;
      }
      v = static_cast<float>(v * std::exp(log_sigma * Normal(rng)));
    }
  }
  return pred;
}

DepthMap SampleSparse(const DepthMap& gt, int num_points, uint64_t seed) {
  std::vector<size_t> valid;
  for (size_t i = 0; i < gt.data.size(); ++i) {
    if (gt.data[i] > 0) valid.push_back(i);
  }
  std::mt19937_64 rng(seed);
  // Partial Fisher-Yates with the portable index mapping.
  const size_t n = std::min(valid.size(), static_cast<size_t>(std::max(0, num_points)));
  for (size_t i = 0; i < n; ++i) {
    const size_t j = i + static_cast<size_t>(Uniform(rng) * (valid.size() - i));
    std::swap(valid[i], valid[j]);
  }
  DepthMap sparse(gt.width, gt.height, 1, 0.0f);
  for (size_t i = 0; i < n; ++i) sparse.data[valid[i]] = gt.data[valid[i]];
  return sparse;
}

FrameRecord WriteSyntheticSplitFrame(const fs::path& dir, const SyntheticSplitFrame& frame,
                                     int64_t index, const DepthEncoding& encoding) {
  Check(!frame.gt.empty(), "WriteSyntheticSplit: frame ", frame.id, " has no ground truth");
  const std::string ext = DepthFormatExtension(encoding.format);
  FrameRecord record;
  record.id = frame.id;
  record.sensor_id = "cam0";
  record.sequence = "cam0";
  record.index = index;
  record.partition = frame.partition;
  const int w = frame.gt.width, h = frame.gt.height;
  record.camera = Camera::Pinhole(w, h, 0.8 * w, 0.8 * w, 0.5 * w, 0.5 * h);
  record.rgb = "rgb/" + frame.id + ".png";
  WriteRgb(dir / record.rgb, frame.rgb.empty() ? RgbImage(w, h, 3, 128) : frame.rgb);
  record.gt = "gt/" + frame.id + ext;
  WriteDepth(dir / record.gt, frame.gt, encoding);
  record.stats.num_gt = CountValidDepth(frame.gt);
  if (!frame.mask.empty()) {
    CreateDirectories(dir / "mask");
    record.mask = "mask/" + frame.id + ".png";
    WriteInstanceMask(dir / record.mask, frame.mask);
    int64_t person = 0;
    for (uint16_t id : frame.mask.data) person += id > 0 ? 1 : 0;
    record.stats.crowd_density = static_cast<double>(person) / frame.mask.data.size();
  }
  if (!frame.sparse.empty()) {
    CreateDirectories(dir / "sparse");
    record.sparse = "sparse/" + frame.id + ext;
    WriteDepth(dir / record.sparse, frame.sparse, encoding);
    record.stats.num_sparse = CountValidDepth(frame.sparse);
  }
  return record;
}

void WriteSyntheticSplitInfo(const fs::path& dir, const std::vector<FrameRecord>& records,
                             const std::array<double, 2>& gt_valid_range_m,
                             const DepthEncoding& encoding) {
  SplitInfo info;
  info.dataset = "synthetic_eval";
  info.gt_valid_range_m = gt_valid_range_m;
  info.encodings["gt"] = encoding;
  info.encodings["sparse"] = encoding;
  info.mask_kind = "instance";
  info.mask_source = "oracle";
  WriteSplit(dir, info, records);
}

void WriteSyntheticSplit(const fs::path& dir, const std::vector<SyntheticSplitFrame>& frames,
                         const std::array<double, 2>& gt_valid_range_m) {
  CreateDirectories(dir / "rgb");
  CreateDirectories(dir / "gt");
  std::vector<FrameRecord> records;
  for (const SyntheticSplitFrame& frame : frames) {
    records.push_back(WriteSyntheticSplitFrame(dir, frame, static_cast<int64_t>(records.size()),
                                               DefaultDepthEncoding()));
  }
  WriteSyntheticSplitInfo(dir, records, gt_valid_range_m, DefaultDepthEncoding());
}

}  // namespace dnd
