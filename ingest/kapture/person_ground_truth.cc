#include "ingest/kapture/person_ground_truth.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "util/error.h"

namespace dnd {

void PersonGroundTruthOptions::Check() const {
  dnd::Check(cluster_gap_m > 0 && cluster_gap_rel >= 0,
             "person ground truth: cluster gaps must be positive");
  dnd::Check(min_cluster_points >= 1, "person ground truth: min cluster points must be >= 1");
  dnd::Check(min_cluster_share >= 0 && min_cluster_share <= 1,
             "person ground truth: min cluster share must be in [0, 1]");
  dnd::Check(band_m >= 0 && band_m <= 2, "person ground truth: band must be in [0, 2] m");
  dnd::Check(max_width_m >= 0 && max_height_m >= 0,
             "person ground truth: person size bounds must be >= 0 m");
}

std::map<uint16_t, PersonDepthRange> NearestPersonClusters(
    std::vector<std::pair<uint16_t, float>> instance_depths,
    const PersonGroundTruthOptions& options) {
  std::sort(instance_depths.begin(), instance_depths.end());
  std::map<uint16_t, PersonDepthRange> ranges;
  size_t begin = 0;
  while (begin < instance_depths.size()) {
    const uint16_t id = instance_depths[begin].first;
    size_t end = begin;
    while (end < instance_depths.size() && instance_depths[end].first == id) ++end;
    const size_t n = end - begin;
    const size_t needed = std::max<size_t>(
        static_cast<size_t>(options.min_cluster_points),
        static_cast<size_t>(std::ceil(options.min_cluster_share * static_cast<double>(n))));
    // Clusters in depth order; the first large enough one is the person.
    size_t cluster_begin = begin;
    for (size_t k = begin + 1; k <= end; ++k) {
      const bool cut =
          k == end || instance_depths[k].second - instance_depths[k - 1].second >
                          std::max(options.cluster_gap_m,
                                   options.cluster_gap_rel * instance_depths[k - 1].second);
      if (!cut) continue;
      if (k - cluster_begin >= std::min(needed, n)) {
        ranges[id] = {instance_depths[cluster_begin].second, instance_depths[k - 1].second};
        break;
      }
      cluster_begin = k;
    }
    begin = end;
  }
  return ranges;
}

std::map<uint16_t, float> PersonMaxDepths(const InstanceMask& mask, double focal_x_px,
                                          double focal_y_px,
                                          const PersonGroundTruthOptions& options) {
  struct Extent {
    int first_row = -1, last_row = -1, row = -1;
    int64_t row_count = 0, widest = 0;
  };
  std::map<uint16_t, Extent> extents;
  for (int y = 0; y < mask.height; ++y) {
    for (int x = 0; x < mask.width; ++x) {
      const uint16_t id = mask.at(x, y);
      if (id == 0) continue;
      Extent& e = extents[id];
      if (e.first_row < 0) e.first_row = y;
      e.last_row = y;
      if (e.row != y) {
        e.row = y;
        e.row_count = 0;
      }
      e.widest = std::max(e.widest, ++e.row_count);
    }
  }
  std::map<uint16_t, float> out;
  for (const auto& [id, e] : extents) {
    double depth = std::numeric_limits<double>::infinity();
    if (options.max_width_m > 0) {
      depth = std::min(depth, focal_x_px * options.max_width_m / static_cast<double>(e.widest));
    }
    if (options.max_height_m > 0) {
      depth = std::min(depth, focal_y_px * options.max_height_m /
                                  static_cast<double>(e.last_row - e.first_row + 1));
    }
    out[id] = static_cast<float>(depth);
  }
  return out;
}

NearestPersonMap ComputeNearestPerson(const InstanceMask& mask) {
  const int w = mask.width, h = mask.height;
  NearestPersonMap out;
  out.id = InstanceMask(w, h, 1, 0);
  constexpr int kFar = std::numeric_limits<int>::max() / 2;
  std::vector<int> d(mask.NumPixels(), kFar);
  for (size_t i = 0; i < mask.data.size(); ++i) {
    if (mask.data[i] != 0) {
      d[i] = 0;
      out.id.data[i] = mask.data[i];
    }
  }
  auto relax = [&](int x, int y, int nx, int ny, int cost) {
    if (nx < 0 || ny < 0 || nx >= w || ny >= h) return;
    const size_t i = static_cast<size_t>(y) * w + x, j = static_cast<size_t>(ny) * w + nx;
    if (d[j] + cost < d[i]) {
      d[i] = d[j] + cost;
      out.id.data[i] = out.id.data[j];
    }
  };
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      relax(x, y, x - 1, y, 3);
      relax(x, y, x - 1, y - 1, 4);
      relax(x, y, x, y - 1, 3);
      relax(x, y, x + 1, y - 1, 4);
    }
  }
  for (int y = h - 1; y >= 0; --y) {
    for (int x = w - 1; x >= 0; --x) {
      relax(x, y, x + 1, y, 3);
      relax(x, y, x + 1, y + 1, 4);
      relax(x, y, x, y + 1, 3);
      relax(x, y, x - 1, y + 1, 4);
    }
  }
  out.distance_px.resize(d.size());
  for (size_t i = 0; i < d.size(); ++i) {
    out.distance_px[i] = d[i] >= kFar ? std::numeric_limits<float>::infinity() : d[i] / 3.0f;
  }
  return out;
}

}  // namespace dnd
