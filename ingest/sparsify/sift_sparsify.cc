#include "ingest/sparsify/sift_sparsify.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <utility>

#include <opencv2/features2d.hpp>
#include <opencv2/imgproc.hpp>

#include "core_io/image_io.h"
#include "util/error.h"

namespace dnd {

void SiftSparsifyOptions::Check() const {
  dnd::Check(max_keypoints >= 0, "SIFT sparsification: max_keypoints must be >= 0, got ",
             max_keypoints);
  dnd::Check(search_radius_px >= 0 && search_radius_px <= 50,
             "SIFT sparsification: search radius must be in [0, 50] px, got ", search_radius_px);
  dnd::Check(contrast_threshold > 0, "SIFT sparsification: contrast threshold must be > 0");
  dnd::Check(edge_threshold > 0, "SIFT sparsification: edge threshold must be > 0");
}

std::vector<KeypointPosition> DetectSiftKeypoints(const RgbImage& rgb,
                                                  const SiftSparsifyOptions& options) {
  options.Check();
  Check(!rgb.empty() && rgb.channels == 3, "SIFT sparsification: expected a 3-channel image");
  RgbImage copy = rgb;
  cv::Mat grey;
  cv::cvtColor(AsCvMat(copy), grey, cv::COLOR_RGB2GRAY);
  // nfeatures = 0: detect all, then choose deterministically below.
  cv::Ptr<cv::SIFT> sift =
      cv::SIFT::create(0, 3, options.contrast_threshold, options.edge_threshold, 1.6);
  std::vector<cv::KeyPoint> keypoints;
  sift->detect(grey, keypoints);
  std::vector<KeypointPosition> all;
  all.reserve(keypoints.size());
  for (const cv::KeyPoint& kp : keypoints) {
    // OpenCV puts the top-left pixel centre at (0, 0); COLMAP at (0.5, 0.5).
    all.push_back({kp.pt.x + 0.5, kp.pt.y + 0.5, kp.response});
  }
  std::sort(all.begin(), all.end(), [](const KeypointPosition& a, const KeypointPosition& b) {
    if (a.response != b.response) return a.response > b.response;
    if (a.y != b.y) return a.y < b.y;
    return a.x < b.x;
  });
  std::vector<KeypointPosition> out;
  std::set<std::pair<int, int>> taken;
  for (const KeypointPosition& kp : all) {
    if (options.max_keypoints > 0 && static_cast<int>(out.size()) >= options.max_keypoints) break;
    const std::pair<int, int> pixel(static_cast<int>(std::floor(kp.y)),
                                    static_cast<int>(std::floor(kp.x)));
    if (!taken.insert(pixel).second) continue;
    out.push_back(kp);
  }
  return out;
}

DepthMap SampleDepthAtKeypoints(const std::vector<KeypointPosition>& keypoints,
                                const DepthMap& depth, const InstanceMask* person_mask,
                                const SiftSparsifyOptions& options, SiftSparsifyStats* stats) {
  options.Check();
  if (person_mask != nullptr) {
    Check(person_mask->width == depth.width && person_mask->height == depth.height,
          "SIFT sparsification: mask is ", person_mask->width, "x", person_mask->height,
          " but depth is ", depth.width, "x", depth.height);
  }
  SiftSparsifyStats local;
  local.num_keypoints = static_cast<int64_t>(keypoints.size());
  DepthMap out(depth.width, depth.height, 1, 0.0f);
  const double r = options.search_radius_px;
  const int reach = static_cast<int>(std::ceil(r)) + 1;
  auto valid = [&](int x, int y) {
    const float d = depth.at(x, y);
    return std::isfinite(d) && d > 0;
  };
  for (const KeypointPosition& kp : keypoints) {
    const int cx = static_cast<int>(std::floor(kp.x));
    const int cy = static_cast<int>(std::floor(kp.y));
    double best = r * r + 1e-9;
    int bx = -1, by = -1;
    for (int y = std::max(0, cy - reach); y <= std::min(depth.height - 1, cy + reach); ++y) {
      for (int x = std::max(0, cx - reach); x <= std::min(depth.width - 1, cx + reach); ++x) {
        if (!valid(x, y)) continue;
        const double dx = x + 0.5 - kp.x, dy = y + 0.5 - kp.y;
        const double d2 = dx * dx + dy * dy;
        if (d2 < best) {
          best = d2;
          bx = x;
          by = y;
        }
      }
    }
    if (bx < 0) {
      ++local.num_no_depth;
      continue;
    }
    if (options.drop_on_person && person_mask != nullptr && person_mask->at(bx, by) > 0) {
      ++local.num_on_person;
      continue;
    }
    if (out.at(bx, by) > 0) {
      ++local.num_duplicate;
      continue;
    }
    out.at(bx, by) = depth.at(bx, by);
    ++local.num_written;
  }
  if (stats != nullptr) {
    local.num_detected = stats->num_detected;
    *stats = local;
  }
  return out;
}

DepthMap SparsifyAtSiftKeypoints(const RgbImage& rgb, const DepthMap& depth,
                                 const InstanceMask* person_mask,
                                 const SiftSparsifyOptions& options, SiftSparsifyStats* stats) {
  Check(rgb.width == depth.width && rgb.height == depth.height, "SIFT sparsification: image is ",
        rgb.width, "x", rgb.height, " but depth is ", depth.width, "x", depth.height);
  SiftSparsifyOptions all = options;
  all.max_keypoints = 0;
  // Count every detection for the statistics, then keep the strongest.
  std::vector<KeypointPosition> keypoints = DetectSiftKeypoints(rgb, all);
  const int64_t num_detected = static_cast<int64_t>(keypoints.size());
  if (options.max_keypoints > 0 && static_cast<int>(keypoints.size()) > options.max_keypoints) {
    keypoints.resize(options.max_keypoints);
  }
  SiftSparsifyStats local;
  local.num_detected = num_detected;
  DepthMap out = SampleDepthAtKeypoints(keypoints, depth, person_mask, options, &local);
  if (stats != nullptr) *stats = local;
  return out;
}

}  // namespace dnd
