#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "benchmark/baselines/completion.h"

namespace dnd {

DepthMap DelaunayLinearFill(const DepthMap& sparse) {
  const int w = sparse.width, h = sparse.height;
  std::vector<cv::Point2f> points;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (sparse.at(x, y) > 0) points.emplace_back(x + 0.5f, y + 0.5f);
    }
  }
  DepthMap out = NearestNeighbourFill(sparse);  // outside the hull, and the fallback
  if (points.size() < 3) return out;
  cv::Subdiv2D subdiv(cv::Rect(0, 0, w, h));
  subdiv.insert(points);
  std::vector<cv::Vec6f> triangles;
  subdiv.getTriangleList(triangles);
  auto inside = [&](float x, float y) { return x >= 0 && y >= 0 && x <= w && y <= h; };
  for (const cv::Vec6f& t : triangles) {
    const float ax = t[0], ay = t[1], bx = t[2], by = t[3], cx = t[4], cy = t[5];
    // Triangles touching Subdiv2D's virtual outer vertices are not part of the hull.
    if (!inside(ax, ay) || !inside(bx, by) || !inside(cx, cy)) continue;
    const double da = sparse.at(static_cast<int>(ax), static_cast<int>(ay));
    const double db = sparse.at(static_cast<int>(bx), static_cast<int>(by));
    const double dc = sparse.at(static_cast<int>(cx), static_cast<int>(cy));
    const double area =
        (bx - ax) * static_cast<double>(cy - ay) - (cx - ax) * static_cast<double>(by - ay);
    if (std::abs(area) < 1e-9) continue;
    const int x0 = std::max(0, static_cast<int>(std::floor(std::min({ax, bx, cx}) - 0.5f)));
    const int x1 = std::min(w - 1, static_cast<int>(std::ceil(std::max({ax, bx, cx}) - 0.5f)));
    const int y0 = std::max(0, static_cast<int>(std::floor(std::min({ay, by, cy}) - 0.5f)));
    const int y1 = std::min(h - 1, static_cast<int>(std::ceil(std::max({ay, by, cy}) - 0.5f)));
    for (int y = y0; y <= y1; ++y) {
      const double py = y + 0.5;
      for (int x = x0; x <= x1; ++x) {
        const double px = x + 0.5;
        // Barycentric coordinates of the pixel centre.
        const double wa = ((bx - px) * (cy - py) - (cx - px) * (by - py)) / area;
        const double wb = ((cx - px) * (ay - py) - (ax - px) * (cy - py)) / area;
        const double wc = 1.0 - wa - wb;
        if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
        out.at(x, y) = static_cast<float>(wa * da + wb * db + wc * dc);
      }
    }
  }
  return out;
}

}  // namespace dnd
