// A tiny training or test pack with known content, for the model's tests.
#pragma once

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "pack/pack_format.h"
#include "pack/pack_shard_writer.h"
#include "util/file_util.h"

namespace dnd {

// Writes a small pack in the documented format: n frames of w x h, frame i seeing a textured
// plane from x = 0.1 i, a person box in every frame, 40 sparse points per frame at 4 m, or,
// with far_m > 0, from 4 m at the left edge to far_m at the right, with the manifest's depth
// range fields [0.1, 80] m and the points' statistics.
inline void WriteTinyPack(const std::filesystem::path& dir, const std::string& partition, int n,
                          int w, int h, int source_w, int source_h, double far_m = -1) {
  PackManifest m;
  m.partition = partition;
  m.width = w;
  m.height = h;
  m.dataset = "tiny";
  m.split_dir = "tiny_split";
  m.split_sha256 = std::string(64, 'a');
  m.mask_kind = "instance";
  m.mask_source = "test";
  m.flow_method = "none";
  m.world_up = std::array<double, 3>{0, -1, 0};
  m.frames_per_shard = 4;
  m.centre_count = n;
  for (int i = 0; i < n; ++i) m.frame_ids.push_back("f" + std::to_string(i));
  auto sparse_depth = [&](int x) {
    return static_cast<float>(far_m > 0 ? 4.0 + (far_m - 4.0) * x / (w - 1) : 4.0);
  };
  PackShardWriter writer(dir, w, h, n, m.frames_per_shard);
  const double f = 0.9 * w;
  for (int i = 0; i < n; ++i) {
    PackFrameInfo info;
    info.is_centre = true;
    info.intrinsics = {f, f, w / 2.0, h / 2.0};
    info.source_size = {source_w, source_h};
    const bool train = partition == "train";
    info.neighbors = {train && i > 0 ? i - 1 : -1, train && i + 1 < n ? i + 1 : -1};
    for (int s = 0; s < 2; ++s) {
      if (info.neighbors[s] >= 0) info.tp_from_t[s][3] = s == 0 ? 0.1 : -0.1;
    }
    info.cam_up = {0, -1, 0};
    writer.SetFrameInfo(i, info);
  }
  std::vector<uint8_t> rgb(static_cast<size_t>(h) * w * 3);
  std::vector<uint8_t> mask(static_cast<size_t>(h) * w);
  for (int i = 0; i < n; ++i) {
    const double cx = 0.1 * i;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const double wx = cx + (x + 0.5 - w / 2.0) / f * 4.0;
        const double wy = (y + 0.5 - h / 2.0) / f * 4.0;
        uint8_t* p = rgb.data() + (static_cast<size_t>(y) * w + x) * 3;
        p[0] = static_cast<uint8_t>(128 + 100 * std::sin(6 * wx) * std::cos(5 * wy));
        p[1] = static_cast<uint8_t>(128 + 80 * std::sin(4 * wx + 3 * wy));
        p[2] = static_cast<uint8_t>(128 + 60 * std::cos(7 * wy));
        const bool person = y >= h / 4 && y < h / 2 && x >= w / 3 && x < w / 2;
        mask[static_cast<size_t>(y) * w + x] = person ? 1 : 0;
      }
    }
    std::vector<float> points;
    for (int k = 0; k < 40; ++k) {
      points.push_back(static_cast<float>((k * 7) % w));
      points.push_back(static_cast<float>((k * 13) % h));
      points.push_back(sparse_depth((k * 7) % w));
    }
    PackFrameArrays arrays;
    arrays.rgb = rgb.data();
    arrays.mask = mask.data();
    arrays.sparse_points = &points;
    writer.AddFrame(arrays);
  }
  const SparseDepthStats stats = writer.Finish();
  if (far_m > 0) {
    m.depth_valid_range_m = std::array<double, 2>{0.1, 80.0};
    m.sparse_depth_m = stats;
  }
  WriteFileAtomic(dir / kPackManifestFileName, PackManifestToJson(m));
}

}  // namespace dnd
