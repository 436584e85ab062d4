#include "synth/scene.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "synth/people.h"
#include "synth/presets.h"

namespace dnd {
namespace {

// A single wall whose front face is the plane x = 5.
SceneLayout WallLayout() {
  SceneLayout layout;
  SceneBox wall;
  wall.center = Eigen::Vector3d(5.5, 0, 0);
  wall.size = Eigen::Vector3d(1, 40, 40);
  wall.material.kind = MaterialKind::kNoise;
  wall.kind = "wall";
  layout.boxes.push_back(wall);
  return layout;
}

// A camera at the origin whose optical axis is world +x, rotated by `yaw` about world z.
Rigid3d LookAlongX(double yaw) {
  Eigen::Matrix3d world_from_cam;
  // Camera x (right) = -world y, camera y (down) = -world z, camera z = world x.
  world_from_cam.col(0) = Eigen::Vector3d(0, -1, 0);
  world_from_cam.col(1) = Eigen::Vector3d(0, 0, -1);
  world_from_cam.col(2) = Eigen::Vector3d(1, 0, 0);
  world_from_cam =
      Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * world_from_cam;
  Rigid3d pose;
  pose.rotation = Eigen::Quaterniond(world_from_cam);
  return pose.Inverse();
}

TEST(SynthScene, PlaneDepthIsExactAtEveryPixel) {
  const SynthScene scene(WallLayout());
  const Camera camera = Camera::Pinhole(64, 48, 50, 50, 32, 24);
  const DepthMap depth = scene.RenderDepth(camera, LookAlongX(0), 0.0, true, 2);
  ASSERT_EQ(depth.width, 64);
  for (float z : depth.data) EXPECT_NEAR(z, 5.0f, 1e-6f);
  // Sub-pixel query in double precision.
  EXPECT_NEAR(scene.DepthAtPixel(camera, LookAlongX(0), Eigen::Vector2d(3.25, 40.75), 0, true), 5.0,
              1e-12);
}

TEST(SynthScene, TiltedPlaneDepthMatchesGeometry) {
  const SynthScene scene(WallLayout());
  const Camera camera = Camera::Create(CameraModelId::kOpenCv, 80, 60,
                                       {60, 61, 40.5, 29.5, -0.05, 0.01, 0.001, -0.001});
  const double yaw = 0.3;
  const Rigid3d cam_from_world = LookAlongX(yaw);
  const Rigid3d world_from_cam = cam_from_world.Inverse();
  for (const Eigen::Vector2d& pixel :
       {Eigen::Vector2d(0.5, 0.5), Eigen::Vector2d(40.0, 30.0), Eigen::Vector2d(79.9, 12.3)}) {
    const Eigen::Vector2d n = camera.CamFromImg(pixel);
    const Eigen::Vector3d ray_cam(n.x(), n.y(), 1);
    const Eigen::Vector3d d = world_from_cam.rotation * ray_cam;
    // Plane x = 5: the point is at s * d with s = 5 / d.x, and z = s (ray_cam.z = 1).
    const double expected_z = 5.0 / d.x();
    EXPECT_NEAR(scene.DepthAtPixel(camera, cam_from_world, pixel, 0, true), expected_z, 1e-9);
  }
  const DepthMap depth = scene.RenderDepth(camera, cam_from_world, 0.0, false, 1);
  const PixelRays rays = PixelRays::ForCamera(camera);
  for (int i : {0, 1234, 4799}) {
    const Eigen::Vector3d r = rays.directions[i].cast<double>();
    const Eigen::Vector3d d = world_from_cam.rotation * r;
    EXPECT_NEAR(depth.data[i], 5.0 / d.x() * r.z(), 1e-5);
  }
}

TEST(SynthScene, PersonOccludesWallAndCarriesItsId) {
  SceneLayout layout = WallLayout();
  PersonSpec person;
  person.id = 7;
  person.walking = false;
  person.stand_xy = Eigen::Vector2d(3, 0);
  layout.people.push_back(person);
  const SynthScene scene(layout);
  // A ray at torso height through the person.
  const RayHit hit =
      scene.CastRay(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(1, 0, 0), 0.5, false);
  ASSERT_TRUE(hit.hit);
  EXPECT_EQ(hit.person_id, 7);
  EXPECT_GT(hit.distance_m, 2.7);
  EXPECT_LT(hit.distance_m, 3.0);
  const RayHit wall =
      scene.CastRay(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(1, 0, 0), 0.5, true);
  ASSERT_TRUE(wall.hit);
  EXPECT_EQ(wall.person_id, 0);
  EXPECT_NEAR(wall.distance_m, 5.0, 1e-12);
  EXPECT_EQ(scene.PeopleAlongRay(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(1, 0, 0), 0.5),
            std::vector<int>{0});
  EXPECT_TRUE(
      scene.PeopleAlongRay(Eigen::Vector3d(0, 0, 1.2), Eigen::Vector3d(1, 1, 0), 0.5).empty());
}

TEST(SynthScene, RenderIsIndependentOfThreadCount) {
  const SceneLayout layout = MakePresetLayout("store", 3, 2.0, 10);
  const SynthScene scene(layout);
  const RigTrajectory trajectory = RigTrajectory::Sample(PresetRigPath(layout), 3.0, 0.01);
  const Camera camera = Camera::Pinhole(96, 72, 80, 80, 48, 36);
  Rigid3d cam_from_rig = LookAlongX(0);
  cam_from_rig.translation = cam_from_rig.rotation * Eigen::Vector3d(0, 0, -1.5);
  const Rigid3d cam_from_world = cam_from_rig * trajectory.WorldFromRig(1.05).Inverse();
  RenderSettings settings;
  settings.noise_seed = 42;
  RenderOutput one, two;
  settings.num_threads = 1;
  scene.Render(camera, cam_from_world, 1.05, settings, &one);
  settings.num_threads = 2;
  scene.Render(camera, cam_from_world, 1.05, settings, &two);
  EXPECT_EQ(one.rgb.data, two.rgb.data);
  EXPECT_EQ(one.depth.data, two.depth.data);
  EXPECT_EQ(one.mask.data, two.mask.data);
  // The store is textured: the image is not flat.
  int64_t distinct = 0;
  for (size_t i = 3; i < one.rgb.data.size(); i += 3)
    distinct += one.rgb.data[i] != one.rgb.data[i - 3];
  EXPECT_GT(distinct, 1000);
}

TEST(People, LimbsMoveRelativeToTheBody) {
  PersonSpec person;
  person.path = {Eigen::Vector2d(0, 0), Eigen::Vector2d(20, 0)};
  person.speed_mps = 1.2;
  const auto a = PersonPartsAt(person, 0.0);
  const auto b = PersonPartsAt(person, 0.35);
  // The body moved along the path.
  EXPECT_NEAR(b[kPartTorso].center.x() - a[kPartTorso].center.x(), 1.2 * 0.35, 0.02);
  // The feet moved by different amounts relative to the torso: non-rigid motion.
  const double left_a = a[kPartFootLeft].center.x() - a[kPartTorso].center.x();
  const double left_b = b[kPartFootLeft].center.x() - b[kPartTorso].center.x();
  const double right_a = a[kPartFootRight].center.x() - a[kPartTorso].center.x();
  const double right_b = b[kPartFootRight].center.x() - b[kPartTorso].center.x();
  EXPECT_GT(std::abs(left_b - left_a), 0.05);
  EXPECT_LT((left_b - left_a) * (right_b - right_a), 0.0);
  // Ping-pong: after the far end, the person walks back.
  const PersonState back = PersonStateAt(person, 20.0 / 1.2 + 2.0);
  EXPECT_NEAR(back.position.x(), 20 - 2.4, 1e-9);
  EXPECT_NEAR(std::abs(back.yaw_rad), 3.14159265358979, 1e-9);
}

}  // namespace
}  // namespace dnd
