// Tests of the record surfaces of the ground truth's occlusion test (issue 12), on scenes built
// by hand: a person in front of a wall seen by a 2-degree ring LiDAR, a slanted floor, a depth
// map with a step, and the real HDL-32E fixture (rings without a ring field); and of the person
// size bound: a person close in front of the camera whose mask holds more wall points (seen by a
// LiDAR above the camera, over the person) than person points, and a person far away.
#include "ingest/kapture/lidar_surface.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "ingest/kapture/lidar_ground_truth.h"
#include "ingest/kapture/person_ground_truth.h"

namespace dnd {
namespace {

constexpr double kPi = 3.14159265358979323846;

using Clouds = std::vector<const WorldCloud*>;

// A LiDAR at the origin with spin axis z: returns the hit of the ray (elevation, azimuth in
// degrees) against a person (the plane x = 3 for |y| <= 0.3, |z| <= 0.6) in front of a wall
// (the plane x = 8).
Eigen::Vector3f CastPersonWall(double elevation_deg, double azimuth_deg) {
  const double e = elevation_deg * kPi / 180, a = azimuth_deg * kPi / 180;
  const Eigen::Vector3d ray(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e));
  const Eigen::Vector3d at_person = ray * (3.0 / ray.x());
  if (std::abs(at_person.y()) <= 0.3 && std::abs(at_person.z()) <= 0.6) {
    return at_person.cast<float>();
  }
  return (ray * (8.0 / ray.x())).cast<float>();
}

// Rings at -5, -3, ..., +5 degrees, azimuth -20..20 degrees in 0.2 degree steps.
LidarSweep PersonWallSweep(bool with_ring_field) {
  LidarSweep sweep;
  for (int ring = 0; ring < 6; ++ring) {
    for (int k = -100; k <= 100; ++k) {
      sweep.points.push_back(CastPersonWall(-5.0 + 2.0 * ring, 0.2 * k));
      if (with_ring_field) sweep.ring.push_back(static_cast<uint16_t>(ring));
    }
  }
  return sweep;
}

// A camera at the origin looking along +x (cam z = world x, cam x = -world y, cam y = -world z).
Rigid3d CameraLookingAlongX() {
  Eigen::Matrix3d r;
  r << 0, -1, 0, 0, 0, -1, 1, 0, 0;
  Rigid3d cam_from_world;
  cam_from_world.rotation = Eigen::Quaterniond(r);
  return cam_from_world;
}

Camera TestCamera() {
  Camera camera;
  camera.model = CameraModelId::kPinhole;
  camera.width = 640;
  camera.height = 480;
  camera.params = {512, 512, 320, 240};
  return camera;
}

// The world point at `depth_m` that the test camera sees at the centre of pixel (x, y).
Eigen::Vector3f PointAtPixel(int x, int y, double depth_m) {
  const double u = (x + 0.5 - 320) / 512, v = (y + 0.5 - 240) / 512;
  return Eigen::Vector3f(static_cast<float>(depth_m), static_cast<float>(-u * depth_m),
                         static_cast<float>(-v * depth_m));
}

// Instance `id` on the pixels x in [x0, x1), y in [y0, y1) of `mask`.
void FillRectangle(InstanceMask* mask, uint16_t id, int x0, int x1, int y0, int y1) {
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) mask->at(x, y) = id;
  }
}

GroundTruthProjectionOptions PlainOptions() {
  GroundTruthProjectionOptions options;
  options.occlusion_radius_px = 0;  // the surrounded test would see the person beside the wall
  return options;
}

TEST(LidarSurface, RingsFromFieldOrElevationsGiveTheSameMesh) {
  SweepMeshStats with_field, without_field;
  const SurfaceTriangles a = TriangulateSweep(PersonWallSweep(true), {}, &with_field);
  const SurfaceTriangles b = TriangulateSweep(PersonWallSweep(false), {}, &without_field);
  EXPECT_TRUE(with_field.rings_from_field);
  EXPECT_FALSE(without_field.rings_from_field);
  EXPECT_EQ(with_field.rings, 6);
  EXPECT_EQ(without_field.rings, 6);
  EXPECT_NEAR(with_field.azimuth_step_deg, 0.2, 1e-3);
  EXPECT_EQ(a.size(), b.size());
  EXPECT_GT(a.size(), 1000u);
}

TEST(LidarSurface, NoTriangleJoinsThePersonAndTheWall) {
  const LidarSweep sweep = PersonWallSweep(true);
  const SurfaceTriangles triangles = TriangulateSweep(sweep, {});
  int64_t on_person = 0;
  for (const auto& t : triangles) {
    std::set<bool> person;
    for (uint32_t i : t) person.insert(sweep.points[i].x() < 5.0f);
    EXPECT_EQ(person.size(), 1u) << "a triangle spans the person's silhouette";
    on_person += *person.begin() ? 1 : 0;
  }
  EXPECT_GT(on_person, 50);
}

TEST(LidarSurface, WallPointBetweenRingsBehindAPersonIsHidden) {
  const LidarSweep sweep = PersonWallSweep(true);
  WorldCloud lidar;
  lidar.points = sweep.points;
  lidar.triangles = TriangulateSweep(sweep, {});
  // Wall points taken at another time (say, before the person walked in), on the ray at
  // elevation 0 (between the rings at -1 and +1 degrees), behind the person and beside it.
  WorldCloud other;
  other.points = {Eigen::Vector3f(8, 0, 0), Eigen::Vector3f(8, 0.4f, 0.1f),
                  Eigen::Vector3f(8, 3.0f, 0)};
  GroundTruthProjectionOptions options;
  options.occlusion_radius_px = 0;  // only the z-buffers decide
  const Camera camera = TestCamera();
  const Rigid3d cam_from_world = CameraLookingAlongX();
  auto kept = [&](const GroundTruthImage& image, const Eigen::Vector3f& point) {
    const Eigen::Vector3d p = cam_from_world * point.cast<double>();
    const int x = static_cast<int>(512 * p.x() / p.z() + 320);
    const int y = static_cast<int>(512 * p.y() / p.z() + 240);
    const float z = image.depth.at(x, y);
    return z > 0 && std::abs(z - static_cast<float>(p.z())) < 1e-3f;
  };
  options.occlusion = "surface";
  const GroundTruthImage surface =
      ProjectGroundTruth(Clouds{&lidar, &other}, cam_from_world, camera, options);
  EXPECT_FALSE(kept(surface, other.points[0])) << "wall point behind the person was kept";
  EXPECT_TRUE(kept(surface, other.points[2])) << "wall point far beside the person was hidden";
  EXPECT_GE(surface.num_hidden_by_surface, 1);
  // The disc z-buffer alone sees the gap between the rings and keeps the wall point.
  options.occlusion = "disc";
  const GroundTruthImage disc = ProjectGroundTruth(Clouds{&lidar, &other}, cam_from_world, camera, options);
  EXPECT_TRUE(kept(disc, other.points[0]));
  // Every point of the person and of the open wall survives the surface test.
  int64_t person_kept = 0, person_total = 0;
  for (const Eigen::Vector3f& p : sweep.points) {
    if (p.x() > 5.0f) continue;
    ++person_total;
    person_kept += kept(surface, p) ? 1 : 0;
  }
  EXPECT_EQ(person_kept, person_total);
}

TEST(PersonGroundTruth, NearestClusterPerInstance) {
  PersonGroundTruthOptions options;
  // Instance 1: a person at 3.0-3.3 m and the wall at 8 m (more wall points than person);
  // instance 2: one noisy return at 1 m in front of a person at 5 m; instance 3: one point.
  std::vector<std::pair<uint16_t, float>> depths = {
      {1, 3.0f}, {1, 3.2f}, {1, 3.3f}, {1, 8.0f}, {1, 8.0f}, {1, 8.1f}, {1, 8.0f},
      {2, 1.0f}, {2, 5.0f}, {2, 5.1f}, {2, 5.2f}, {2, 5.0f}, {2, 5.1f}, {2, 5.2f},
      {2, 5.0f}, {2, 5.1f}, {2, 5.2f}, {2, 5.0f}, {2, 5.1f}, {3, 4.0f}};
  const std::map<uint16_t, PersonDepthRange> ranges = NearestPersonClusters(depths, options);
  ASSERT_EQ(ranges.size(), 3u);
  EXPECT_FLOAT_EQ(ranges.at(1).near_m, 3.0f);
  EXPECT_FLOAT_EQ(ranges.at(1).far_m, 3.3f);
  EXPECT_FLOAT_EQ(ranges.at(2).near_m, 5.0f);
  EXPECT_FLOAT_EQ(ranges.at(2).far_m, 5.2f);
  EXPECT_FLOAT_EQ(ranges.at(3).near_m, 4.0f);
}

TEST(PersonGroundTruth, WallSeenThroughAMovingPersonIsDroppedAndThePersonFilled) {
  // The person's mask (at the image time) is wider than where the sweep saw the person: the
  // sweep's wall points at |y| in (0.3, 0.45] fall on person pixels and no surface hides them.
  const LidarSweep sweep = PersonWallSweep(true);
  WorldCloud lidar;
  lidar.points = sweep.points;
  lidar.triangles = TriangulateSweep(sweep, {});
  const Camera camera = TestCamera();
  const Rigid3d cam_from_world = CameraLookingAlongX();
  InstanceMask mask(camera.width, camera.height, 1, 0);
  // Person pixels: |y| <= 0.45 m and |z| <= 0.25 m at x = 3 m (inside the rings at +-5 deg).
  const int x0 = static_cast<int>(320 - 512 * 0.45 / 3);
  const int x1 = static_cast<int>(320 + 512 * 0.45 / 3);
  const int y0 = static_cast<int>(240 - 512 * 0.25 / 3);
  const int y1 = static_cast<int>(240 + 512 * 0.25 / 3);
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) mask.at(x, y) = 7;
  }
  GroundTruthProjectionOptions options;
  options.occlusion_radius_px = 0;
  const GroundTruthImage plain = ProjectGroundTruth(Clouds{&lidar}, cam_from_world, camera, options);
  const GroundTruthImage person =
      ProjectGroundTruth(Clouds{&lidar}, cam_from_world, camera, options, false, &mask);
  int64_t plain_wall = 0, person_wall = 0, plain_covered = 0, person_covered = 0, total = 0;
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      ++total;
      plain_wall += plain.depth.at(x, y) > 5 ? 1 : 0;
      person_wall += person.depth.at(x, y) > 5 ? 1 : 0;
      plain_covered += plain.depth.at(x, y) > 0 ? 1 : 0;
      person_covered += person.depth.at(x, y) > 0 ? 1 : 0;
      if (person.depth.at(x, y) > 0 && person.depth.at(x, y) < 5) {
        ASSERT_NEAR(person.depth.at(x, y), 3.0, 0.05) << x << "," << y;
      }
    }
  }
  EXPECT_GT(plain_wall, 0);
  EXPECT_EQ(person_wall, 0);
  EXPECT_GE(person.num_person_dropped, plain_wall);
  // The fill covers the person between the rings whose points lie on the mask (-3..+3 degrees:
  // +-0.157 m of the mask's +-0.25 m) and |y| <= 0.3 of its 0.45 m: about 42 % of the mask.
  EXPECT_GT(person.num_person_filled, 10 * plain_covered);
  EXPECT_GT(person_covered, total * 38 / 100);
  EXPECT_EQ(person.reason.at(320, 240) & (kGtReasonPoint | kGtReasonPersonFilled) ? 1 : 0, 1);
}

TEST(PersonGroundTruth, MaxDepthsFromTheWidestRowAndTheRowsSpanned) {
  InstanceMask mask(640, 480, 1, 0);
  FillRectangle(&mask, 1, 10, 110, 10, 60);  // 100 px wide, 50 rows
  // Two legs of 10 px each, 200 rows: the gap between them does not count.
  FillRectangle(&mask, 2, 300, 310, 200, 400);
  FillRectangle(&mask, 2, 330, 340, 200, 400);
  PersonGroundTruthOptions options;
  const std::map<uint16_t, float> bounds = PersonMaxDepths(mask, 512, 512, options);
  ASSERT_EQ(bounds.size(), 2u);
  EXPECT_NEAR(bounds.at(1), 512 * options.max_width_m / 100, 1e-4);
  EXPECT_NEAR(bounds.at(2), 512 * options.max_height_m / 200, 1e-4);
  options.max_width_m = 0;
  options.max_height_m = 0;
  EXPECT_EQ(PersonMaxDepths(mask, 512, 512, options).at(1),
            std::numeric_limits<float>::infinity());
}

TEST(PersonGroundTruth, WallPointsOnACloseWidePersonAreDroppedAndThePersonKept) {
  // A person 1 m in front of the camera covers 300 x 200 px (at most 1.71 m away for a body
  // 1 m wide); the LiDAR returned 5 points from the person and, over its shoulders, 60 from the
  // wall at 6 m that land on the person's mask: 7.7 % person, below the 10 % cluster share.
  InstanceMask mask(640, 480, 1, 0);
  FillRectangle(&mask, 3, 170, 470, 140, 340);
  WorldCloud lidar;
  for (int k = 0; k < 5; ++k) lidar.points.push_back(PointAtPixel(180 + 10 * k, 150, 1.0));
  for (int k = 0; k < 60; ++k) {
    lidar.points.push_back(PointAtPixel(260 + 10 * (k % 20), 200 + 40 * (k / 20), 6.0));
  }
  const Camera camera = TestCamera();
  const Rigid3d cam_from_world = CameraLookingAlongX();
  GroundTruthProjectionOptions options = PlainOptions();
  const GroundTruthImage bounded =
      ProjectGroundTruth(Clouds{&lidar}, cam_from_world, camera, options, false, &mask);
  EXPECT_NEAR(bounded.depth.at(180, 150), 1.0, 1e-3) << "the person's own point was dropped";
  EXPECT_EQ(bounded.depth.at(260, 200), 0.0f) << "a wall point was kept on the person";
  EXPECT_NE(bounded.reason.at(260, 200) & kGtReasonPersonDropped, 0);
  EXPECT_EQ(bounded.num_person_dropped, 60);
  // Without the bound the wall is the instance's cluster: what the bound is for.
  options.person.max_width_m = 0;
  options.person.max_height_m = 0;
  const GroundTruthImage unbounded =
      ProjectGroundTruth(Clouds{&lidar}, cam_from_world, camera, options, false, &mask);
  EXPECT_EQ(unbounded.depth.at(180, 150), 0.0f);
  EXPECT_NEAR(unbounded.depth.at(260, 200), 6.0, 1e-3);
}

TEST(PersonGroundTruth, PointsOfAFarNarrowPersonAreKept) {
  // A person 6 m away covers 60 x 150 px (0.70 x 1.76 m, at most 7.5 m away for 2.2 m): its
  // points are kept under the bound.
  InstanceMask mask(640, 480, 1, 0);
  FillRectangle(&mask, 4, 300, 360, 200, 350);
  WorldCloud lidar;
  for (int k = 0; k < 12; ++k) {
    lidar.points.push_back(PointAtPixel(305 + 10 * (k % 6), 220 + 40 * (k / 6), 6.0));
  }
  const GroundTruthImage gt = ProjectGroundTruth(Clouds{&lidar}, CameraLookingAlongX(),
                                                 TestCamera(), PlainOptions(), false, &mask);
  EXPECT_EQ(gt.num_person_dropped, 0);
  EXPECT_NEAR(gt.depth.at(305, 220), 6.0, 1e-3);
  EXPECT_NEAR(gt.depth.at(355, 260), 6.0, 1e-3);
}

TEST(LidarSurface, SlantedFloorAccumulatedOverSweepsKeepsItsPoints) {
  // A floor 1 m below the LiDAR, seen by rings at -15..-9 degrees, from two sweeps whose
  // azimuths and elevations differ (accumulation while the rig moves). The rings at -11 and -9
  // degrees are 22 % apart in range, beyond the 10-degree edge angle: two of three ring pairs
  // are joined (800 triangles).
  WorldCloud clouds[2];
  for (int s = 0; s < 2; ++s) {
    LidarSweep sweep;
    for (int ring = 0; ring < 4; ++ring) {
      for (int k = -100; k <= 100; ++k) {
        const double e = (-15.0 + 2.0 * ring + 0.7 * s) * kPi / 180;
        const double a = (0.2 * k + 0.1 * s) * kPi / 180;
        const Eigen::Vector3d ray(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a),
                                  std::sin(e));
        sweep.points.push_back((ray * (-1.0 / ray.z())).cast<float>());
        sweep.ring.push_back(static_cast<uint16_t>(ring));
      }
    }
    clouds[s].points = sweep.points;
    clouds[s].triangles = TriangulateSweep(sweep, {});
    EXPECT_EQ(clouds[s].triangles.size(), 800u);
  }
  GroundTruthProjectionOptions options;
  options.occlusion_radius_px = 0;
  const GroundTruthImage image = ProjectGroundTruth(Clouds{&clouds[0], &clouds[1]},
                                                    CameraLookingAlongX(), TestCamera(), options);
  EXPECT_GT(image.num_in_view, 1000);
  EXPECT_EQ(image.num_hidden_by_surface, 0);
}

TEST(LidarSurface, DepthGridBreaksAtSteps) {
  DepthMap depth(8, 4, 1, 2.0f);
  for (int y = 0; y < 4; ++y) {
    for (int x = 4; x < 8; ++x) depth.at(x, y) = 5.0f;
  }
  depth.at(0, 0) = 0.0f;  // a hole
  const SurfaceTriangles triangles = TriangulateDepthGrid(depth, {});
  // Left block 4x4 with one hole: 3x3 cells, 18 triangles less the one at the hole;
  // right block 4x4: 3x3 cells = 18; none across the step.
  EXPECT_EQ(triangles.size(), 17u + 18u);
}

TEST(LidarSurface, RealHdl32SweepWithoutRingFieldFindsItsRings) {
  const std::filesystem::path found =
      std::filesystem::path(DND_SHARED_DATA_DIR) / "lidar" / "251370668.pcd";
  if (!std::filesystem::exists(found)) GTEST_SKIP() << found << " is absent";
  const LidarSweep sweep = ReadPcdSweep(found);
  ASSERT_TRUE(sweep.ring.empty());
  SweepMeshStats stats;
  const SurfaceTriangles triangles = TriangulateSweep(sweep, {}, &stats);
  // An HDL-32E has 32 lasers, 1.33 degrees apart.
  EXPECT_GE(stats.rings, 28);
  EXPECT_LE(stats.rings, 40);
  EXPECT_GT(triangles.size(), sweep.points.size() / 2);
}

}  // namespace
}  // namespace dnd
