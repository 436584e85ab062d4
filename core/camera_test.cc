#include "core/camera.h"

#include <gtest/gtest.h>

#include "util/error.h"

namespace dnd {
namespace {

std::vector<Camera> AllModels() {
  return {
      Camera::Create(CameraModelId::kSimplePinhole, 640, 480, {500, 320, 240}),
      Camera::Create(CameraModelId::kPinhole, 640, 480, {500, 510, 321, 239}),
      Camera::Create(CameraModelId::kSimpleRadial, 640, 480, {500, 320, 240, -0.05}),
      Camera::Create(CameraModelId::kRadial, 640, 480, {500, 320, 240, -0.05, 0.01}),
      Camera::Create(CameraModelId::kOpenCv, 640, 480,
                     {500, 505, 320, 240, -0.1, 0.02, 0.001, -0.0005}),
      Camera::Create(CameraModelId::kOpenCvFisheye, 640, 480,
                     {300, 300, 320, 240, 0.05, -0.01, 0.002, -0.0003}),
      // The M1X Basler camera's FULL_OPENCV parameters.
      Camera::Create(CameraModelId::kFullOpenCv, 2048, 1536,
                     {1740.6, 1741.7, 1039.7, 774.2, -0.124, 0.062, 0.0004, -0.0002, -0.009, 0.1,
                      0.01, 0.002}),
  };
}

TEST(Camera, ProjectUnprojectRoundTripsForEveryModel) {
  for (const Camera& camera : AllModels()) {
    for (double fy = 0.05; fy < 1.0; fy += 0.1) {
      for (double fx = 0.05; fx < 1.0; fx += 0.1) {
        const Eigen::Vector2d pixel(fx * camera.width, fy * camera.height);
        const Eigen::Vector2d normalized = camera.CamFromImg(pixel);
        const Eigen::Vector2d back = camera.ImgFromCam(normalized);
        EXPECT_NEAR((back - pixel).norm(), 0.0, 1e-6)
            << CameraModelName(camera.model) << " at " << pixel.transpose();
        // And through a 3D point at 4 m.
        const Eigen::Vector3d point(normalized.x() * 4, normalized.y() * 4, 4);
        EXPECT_NEAR((camera.ImgFromCam(point) - pixel).norm(), 0.0, 1e-6);
      }
    }
  }
}

TEST(Camera, DistortionModelsMatchHandComputedValues) {
  const Camera radial = Camera::Create(CameraModelId::kSimpleRadial, 100, 100, {100, 50, 50, 0.1});
  // u = 0.2, v = 0: r2 = 0.04, radial factor 1 + 0.004 -> x = 100 * 0.2008 + 50.
  EXPECT_NEAR(radial.ImgFromCam(Eigen::Vector2d(0.2, 0)).x(), 70.08, 1e-9);
  const Camera opencv =
      Camera::Create(CameraModelId::kOpenCv, 100, 100, {100, 100, 50, 50, 0, 0, 0.01, 0});
  // Tangential p1 only: du = 2 p1 u v, dv = p1 (r2 + 2 v2).
  const Eigen::Vector2d d = opencv.Distort(Eigen::Vector2d(0.1, 0.2));
  EXPECT_NEAR(d.x(), 0.1 + 2 * 0.01 * 0.02, 1e-12);
  EXPECT_NEAR(d.y(), 0.2 + 0.01 * (0.05 + 2 * 0.04), 1e-12);
  const Camera fisheye =
      Camera::Create(CameraModelId::kOpenCvFisheye, 100, 100, {100, 100, 50, 50, 0, 0, 0, 0});
  EXPECT_NEAR(fisheye.Distort(Eigen::Vector2d(1, 0)).x(), M_PI / 4, 1e-12);
}

TEST(Camera, RescaleKeepsModelWhenUniformAndConvertsWhenNot) {
  const Camera simple = Camera::Create(CameraModelId::kSimplePinhole, 640, 480, {500, 320, 240});
  const Camera half = simple.Rescaled(320, 240);
  EXPECT_EQ(half.model, CameraModelId::kSimplePinhole);
  EXPECT_DOUBLE_EQ(half.params[0], 250);
  EXPECT_DOUBLE_EQ(half.params[1], 160);
  const Camera squashed = simple.Rescaled(320, 480);
  EXPECT_EQ(squashed.model, CameraModelId::kPinhole);
  EXPECT_EQ(squashed.params, (std::vector<double>{250, 500, 160, 240}));
  const Camera radial = Camera::Create(CameraModelId::kRadial, 640, 480, {500, 320, 240, 0.1, 0.2});
  const Camera radial_squashed = radial.Rescaled(640, 240);
  EXPECT_EQ(radial_squashed.model, CameraModelId::kOpenCv);
  EXPECT_EQ(radial_squashed.params, (std::vector<double>{500, 250, 320, 120, 0.1, 0.2, 0, 0}));
  const Camera simple_radial =
      Camera::Create(CameraModelId::kSimpleRadial, 640, 480, {500, 320, 240, 0.1});
  EXPECT_EQ(simple_radial.Rescaled(320, 480).params,
            (std::vector<double>{250, 500, 160, 240, 0.1, 0, 0, 0}));
  // A rescaled camera sees the same ray at the rescaled pixel (COLMAP pixel centres scale).
  const Camera opencv = AllModels()[4];
  const Camera small = opencv.Rescaled(256, 192);
  const Eigen::Vector2d ray(0.1, -0.2);
  const Eigen::Vector2d big = opencv.ImgFromCam(ray);
  const Eigen::Vector2d little = small.ImgFromCam(ray);
  EXPECT_NEAR(little.x(), big.x() * 256 / 640, 1e-9);
  EXPECT_NEAR(little.y(), big.y() * 192 / 480, 1e-9);
}

TEST(Camera, PixelCentreConversions) {
  // OpenCV / TUM / ROS: top-left pixel centre at (0, 0): 319.5 becomes 320.
  Camera camera = Camera::Pinhole(640, 480, 525, 525, 319.5, 239.5);
  ConvertPrincipalPointFromOpenCv(&camera);
  EXPECT_DOUBLE_EQ(camera.PrincipalX(), 320.0);
  EXPECT_DOUBLE_EQ(camera.PrincipalY(), 240.0);
  // The optical axis then hits the centre of the image in COLMAP's convention.
  EXPECT_NEAR(camera.ImgFromCam(Eigen::Vector2d(0, 0)).x(), 640 / 2.0, 1e-12);
  ConvertPrincipalPointToOpenCv(&camera);
  EXPECT_DOUBLE_EQ(camera.PrincipalX(), 319.5);
  // NYU toolbox: cx applies to 1-based MATLAB indices, so subtract 0.5.
  Camera nyu = Camera::Create(CameraModelId::kSimpleRadial, 640, 480, {518.86, 325.58, 253.74, 0});
  ConvertPrincipalPointFromNyuToolbox(&nyu);
  EXPECT_DOUBLE_EQ(nyu.params[1], 325.08);
  EXPECT_DOUBLE_EQ(nyu.params[2], 253.24);
}

TEST(Camera, RejectsBadParameters) {
  EXPECT_THROW(Camera::Create(CameraModelId::kPinhole, 640, 480, {1, 2, 3}), Error);
  EXPECT_THROW(Camera::Create(CameraModelId::kPinhole, 0, 480, {1, 1, 2, 3}), Error);
  EXPECT_THROW(Camera::Create(CameraModelId::kPinhole, 10, 10, {-1, 1, 2, 3}), Error);
  EXPECT_THROW(CameraModelFromName("FOV"), Error);
  EXPECT_EQ(CameraModelFromName("FULL_OPENCV"), CameraModelId::kFullOpenCv);
  EXPECT_EQ(static_cast<int>(CameraModelFromId(6)), 6);
}

}  // namespace
}  // namespace dnd
