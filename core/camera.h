// Camera models with COLMAP's ids, names and parameter order.
//
// Pixel convention (COLMAP's): the centre of the top-left pixel is (0.5, 0.5); pixel (x, y)
// covers [x, x + 1) x [y, y + 1). Sources with other conventions are converted explicitly at
// the boundary: see ConvertPrincipalPointFromOpenCv() and ConvertPrincipalPointFromNyuToolbox().
//
// Parameters per model (as COLMAP):
//   SIMPLE_PINHOLE  (id 0): f, cx, cy
//   PINHOLE         (id 1): fx, fy, cx, cy
//   SIMPLE_RADIAL   (id 2): f, cx, cy, k
//   RADIAL          (id 3): f, cx, cy, k1, k2
//   OPENCV          (id 4): fx, fy, cx, cy, k1, k2, p1, p2
//   OPENCV_FISHEYE  (id 5): fx, fy, cx, cy, k1, k2, k3, k4
//   FULL_OPENCV     (id 6): fx, fy, cx, cy, k1, k2, p1, p2, k3, k4, k5, k6
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace dnd {

// COLMAP camera model ids.
enum class CameraModelId {
  kSimplePinhole = 0,
  kPinhole = 1,
  kSimpleRadial = 2,
  kRadial = 3,
  kOpenCv = 4,
  kOpenCvFisheye = 5,
  kFullOpenCv = 6,
};

// Returns COLMAP's name of a model ("SIMPLE_PINHOLE", ...).
std::string CameraModelName(CameraModelId model);

// Parses COLMAP's model name (case-sensitive); throws dnd::Error for unknown names.
CameraModelId CameraModelFromName(const std::string& name);

// Returns the model for a COLMAP model id; throws dnd::Error for unknown ids.
CameraModelId CameraModelFromId(int id);

// Returns the number of parameters of a model.
int CameraModelNumParams(CameraModelId model);

// A camera: model, image size in pixels, parameters in COLMAP order.
struct Camera {
  CameraModelId model = CameraModelId::kPinhole;
  int width = 0;
  int height = 0;
  std::vector<double> params;

  // Creates a camera and checks the parameter count; throws dnd::Error when it is wrong.
  static Camera Create(CameraModelId model, int width, int height, std::vector<double> params);

  // Creates a PINHOLE camera.
  static Camera Pinhole(int width, int height, double fx, double fy, double cx, double cy);

  // Returns a message describing what is wrong ("" when the camera is valid).
  std::string Validate() const;

  // Returns the focal lengths in pixels (fx, fy; equal for single-focal models).
  double FocalX() const;
  double FocalY() const;
  // Returns the principal point in COLMAP's pixel convention.
  double PrincipalX() const;
  double PrincipalY() const;
  // Returns true for models without distortion (SIMPLE_PINHOLE, PINHOLE).
  bool IsPinhole() const;

  // Applies the model's distortion to normalised coordinates (x/z, y/z).
  Eigen::Vector2d Distort(const Eigen::Vector2d& normalized) const;
  // Inverts Distort() iteratively (Newton with a numeric Jacobian, as COLMAP).
  Eigen::Vector2d Undistort(const Eigen::Vector2d& distorted) const;

  // Projects normalised coordinates to pixel coordinates (with distortion).
  Eigen::Vector2d ImgFromCam(const Eigen::Vector2d& normalized) const;
  // Projects a 3D point in the camera frame (z > 0 in front) to pixel coordinates.
  Eigen::Vector2d ImgFromCam(const Eigen::Vector3d& point_in_cam) const;
  // Unprojects pixel coordinates to normalised coordinates (z = 1 ray).
  Eigen::Vector2d CamFromImg(const Eigen::Vector2d& pixel) const;

  // Returns this camera for an image of `new_width` x `new_height` (each axis scaled on its
  // own). When the axes scale differently, SIMPLE_PINHOLE becomes PINHOLE and SIMPLE_RADIAL /
  // RADIAL become OPENCV with the remaining coefficients 0.
  Camera Rescaled(int new_width, int new_height) const;

  // Returns the PINHOLE camera with the same focal lengths, principal point and size.
  Camera PinholePart() const;

  // Returns the principal point's parameter indices (cx, cy) in `params`.
  std::pair<int, int> PrincipalPointIndices() const;

  // Returns true when model, size and parameters are equal.
  bool operator==(const Camera& other) const;
};

// Converts a principal point from OpenCV / TUM / ROS (top-left pixel centre at (0, 0)) to
// COLMAP's convention: cx + 0.5, cy + 0.5 (319.5 becomes 320).
void ConvertPrincipalPointFromOpenCv(Camera* camera);

// Converts a principal point from COLMAP's convention back to OpenCV's: cx - 0.5, cy - 0.5.
void ConvertPrincipalPointToOpenCv(Camera* camera);

// Converts a principal point from the NYU toolbox (applied to 1-based MATLAB indices, so the
// top-left pixel centre is at (1, 1)) to COLMAP's convention: cx - 0.5, cy - 0.5.
void ConvertPrincipalPointFromNyuToolbox(Camera* camera);

}  // namespace dnd
