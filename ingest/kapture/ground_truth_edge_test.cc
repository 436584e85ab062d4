// The ground truth's edge test (GroundTruthProjectionOptions::edge_min_points): a pixel beside a
// discontinuity of the record surfaces keeps its depth only when enough points agree on it. The
// scene: a square 2 m away in front of a wall at 4 m, sampled once per pixel by a record whose
// sensor sits at the camera, so every point lands on its own pixel's centre.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdlib>
#include <vector>

#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/kapture/lidar_surface.h"

namespace dnd {
namespace {

constexpr int kX0 = 20, kX1 = 40, kY0 = 14, kY1 = 34;  // the square's pixels: [x0, x1) x [y0, y1)

bool InSquare(int x, int y) { return x >= kX0 && x < kX1 && y >= kY0 && y < kY1; }

// Pixels within one pixel (8-neighbourhood) of the square's outline, inside or outside.
bool BesideOutline(int x, int y) {
  bool inside = false, outside = false;
  for (int dy = -1; dy <= 1; ++dy) {
    for (int dx = -1; dx <= 1; ++dx) (InSquare(x + dx, y + dy) ? inside : outside) = true;
  }
  return inside && outside;
}

struct EdgeScene {
  Camera camera = Camera::Pinhole(64, 48, 50, 50, 32, 24);
  WorldCloud cloud;

  EdgeScene() {
    DepthMap depth(camera.width, camera.height, 1, 4.0f);
    for (int y = kY0; y < kY1; ++y) {
      for (int x = kX0; x < kX1; ++x) depth.at(x, y) = 2.0f;
    }
    cloud.points = DepthMapToWorld(depth, camera, Rigid3d());
    cloud.triangles = TriangulateDepthGrid(depth, SurfaceMeshOptions());
  }

  GroundTruthImage Project(const std::vector<const WorldCloud*>& clouds, int min_points) const {
    GroundTruthProjectionOptions options;
    options.edge_min_points = min_points;
    return ProjectGroundTruth(clouds, Rigid3d(), camera, options);
  }
};

TEST(GroundTruthEdge, SinglePointsBesideASurfaceEdgeAreDropped) {
  const EdgeScene scene;
  const GroundTruthImage gt = scene.Project({&scene.cloud}, 2);
  int64_t dropped = 0;
  for (int y = 0; y < scene.camera.height; ++y) {
    for (int x = 0; x < scene.camera.width; ++x) {
      const bool edge_dropped = (gt.reason.at(x, y) & kGtReasonEdgeDropped) != 0;
      dropped += edge_dropped ? 1 : 0;
      if (edge_dropped) {
        EXPECT_TRUE(BesideOutline(x, y)) << x << "," << y;
        EXPECT_EQ(gt.depth.at(x, y), 0.0f);
        EXPECT_EQ(gt.confidence.at(x, y), 0.0f);
      }
      // Away from the outline every pixel keeps its point's depth.
      const bool far_from_edge = x >= kX0 + 2 && x < kX1 - 2 && y >= kY0 + 2 && y < kY1 - 2;
      if (far_from_edge) {
        EXPECT_EQ(gt.depth.at(x, y), 2.0f) << x << "," << y;
      }
    }
  }
  // The square's outline is 76 pixels long.
  EXPECT_GE(dropped, 50);
  EXPECT_EQ(gt.depth.at(5, 5), 4.0f);
  EXPECT_EQ(gt.num_edge_dropped, dropped);
}

TEST(GroundTruthEdge, TwoAgreeingPointsOrTheTestOffKeepEdgePixels) {
  const EdgeScene scene;
  const GroundTruthImage alone = scene.Project({&scene.cloud}, 2);
  // The same surface sampled by two records: two agreeing points on every pixel.
  const GroundTruthImage twice = scene.Project({&scene.cloud, &scene.cloud}, 2);
  const GroundTruthImage off = scene.Project({&scene.cloud}, 0);
  EXPECT_GT(alone.num_edge_dropped, 0);
  EXPECT_EQ(twice.num_edge_dropped, 0);
  EXPECT_EQ(off.num_edge_dropped, 0);
  for (size_t k = 0; k < alone.depth.data.size(); ++k) {
    if ((alone.reason.data[k] & kGtReasonEdgeDropped) == 0) continue;
    EXPECT_GT(twice.depth.data[k], 0.0f);
    EXPECT_GT(off.depth.data[k], 0.0f);
  }
}

}  // namespace
}  // namespace dnd
