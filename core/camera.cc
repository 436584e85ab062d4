#include "core/camera.h"

#include <Eigen/LU>

#include <algorithm>
#include <cmath>
#include <sstream>

#include "util/error.h"

namespace dnd {

namespace {

struct ModelInfo {
  CameraModelId id;
  const char* name;
  int num_params;
};

constexpr ModelInfo kModels[] = {
    {CameraModelId::kSimplePinhole, "SIMPLE_PINHOLE", 3},
    {CameraModelId::kPinhole, "PINHOLE", 4},
    {CameraModelId::kSimpleRadial, "SIMPLE_RADIAL", 4},
    {CameraModelId::kRadial, "RADIAL", 5},
    {CameraModelId::kOpenCv, "OPENCV", 8},
    {CameraModelId::kOpenCvFisheye, "OPENCV_FISHEYE", 8},
    {CameraModelId::kFullOpenCv, "FULL_OPENCV", 12},
};

const ModelInfo& Info(CameraModelId model) {
  for (const ModelInfo& info : kModels) {
    if (info.id == model) return info;
  }
  Fail("unknown camera model id ", static_cast<int>(model));
}

bool HasSingleFocal(CameraModelId model) {
  return model == CameraModelId::kSimplePinhole || model == CameraModelId::kSimpleRadial ||
         model == CameraModelId::kRadial;
}

}  // namespace

std::string CameraModelName(CameraModelId model) { return Info(model).name; }

CameraModelId CameraModelFromName(const std::string& name) {
  for (const ModelInfo& info : kModels) {
    if (name == info.name) return info.id;
  }
  Fail("unknown camera model '", name,
       "' (supported: SIMPLE_PINHOLE PINHOLE SIMPLE_RADIAL RADIAL OPENCV OPENCV_FISHEYE "
       "FULL_OPENCV)");
}

CameraModelId CameraModelFromId(int id) {
  for (const ModelInfo& info : kModels) {
    if (static_cast<int>(info.id) == id) return info.id;
  }
  Fail("unknown camera model id ", id);
}

int CameraModelNumParams(CameraModelId model) { return Info(model).num_params; }

Camera Camera::Create(CameraModelId model, int width, int height, std::vector<double> params) {
  Camera camera;
  camera.model = model;
  camera.width = width;
  camera.height = height;
  camera.params = std::move(params);
  const std::string problem = camera.Validate();
  if (!problem.empty()) Fail(problem);
  return camera;
}

Camera Camera::Pinhole(int width, int height, double fx, double fy, double cx, double cy) {
  return Create(CameraModelId::kPinhole, width, height, {fx, fy, cx, cy});
}

std::string Camera::Validate() const {
  const int expected = CameraModelNumParams(model);
  if (static_cast<int>(params.size()) != expected) {
    return StrCat("camera model ", CameraModelName(model), " needs ", expected, " parameters, got ",
                  params.size());
  }
  if (width <= 0 || height <= 0)
    return StrCat("camera size ", width, "x", height, " is not positive");
  for (double p : params) {
    if (!std::isfinite(p)) return "camera parameter is NaN or infinite";
  }
  if (FocalX() <= 0 || FocalY() <= 0) return "camera focal length is not positive";
  return "";
}

double Camera::FocalX() const { return params[0]; }
double Camera::FocalY() const { return HasSingleFocal(model) ? params[0] : params[1]; }
std::pair<int, int> Camera::PrincipalPointIndices() const {
  return HasSingleFocal(model) ? std::make_pair(1, 2) : std::make_pair(2, 3);
}
double Camera::PrincipalX() const { return params[PrincipalPointIndices().first]; }
double Camera::PrincipalY() const { return params[PrincipalPointIndices().second]; }
bool Camera::IsPinhole() const {
  return model == CameraModelId::kSimplePinhole || model == CameraModelId::kPinhole;
}

Eigen::Vector2d Camera::Distort(const Eigen::Vector2d& normalized) const {
  const double u = normalized.x();
  const double v = normalized.y();
  const double u2 = u * u, v2 = v * v, uv = u * v, r2 = u2 + v2;
  switch (model) {
    case CameraModelId::kSimplePinhole:
    case CameraModelId::kPinhole:
      return normalized;
    case CameraModelId::kSimpleRadial: {
      const double radial = params[3] * r2;
      return {u + u * radial, v + v * radial};
    }
    case CameraModelId::kRadial: {
      const double radial = params[3] * r2 + params[4] * r2 * r2;
      return {u + u * radial, v + v * radial};
    }
    case CameraModelId::kOpenCv: {
      const double k1 = params[4], k2 = params[5], p1 = params[6], p2 = params[7];
      const double radial = k1 * r2 + k2 * r2 * r2;
      return {u + u * radial + 2 * p1 * uv + p2 * (r2 + 2 * u2),
              v + v * radial + 2 * p2 * uv + p1 * (r2 + 2 * v2)};
    }
    case CameraModelId::kFullOpenCv: {
      const double k1 = params[4], k2 = params[5], p1 = params[6], p2 = params[7];
      const double k3 = params[8], k4 = params[9], k5 = params[10], k6 = params[11];
      const double r4 = r2 * r2, r6 = r4 * r2;
      const double radial = (1 + k1 * r2 + k2 * r4 + k3 * r6) / (1 + k4 * r2 + k5 * r4 + k6 * r6);
      return {u * radial + 2 * p1 * uv + p2 * (r2 + 2 * u2),
              v * radial + 2 * p2 * uv + p1 * (r2 + 2 * v2)};
    }
    case CameraModelId::kOpenCvFisheye: {
      const double k1 = params[4], k2 = params[5], k3 = params[6], k4 = params[7];
      const double r = std::sqrt(r2);
      if (r < 1e-15) return normalized;
      const double theta = std::atan(r);
      const double t2 = theta * theta, t4 = t2 * t2, t6 = t4 * t2, t8 = t4 * t4;
      const double thetad = theta * (1 + k1 * t2 + k2 * t4 + k3 * t6 + k4 * t8);
      return {u * thetad / r, v * thetad / r};
    }
  }
  return normalized;
}

Eigen::Vector2d Camera::Undistort(const Eigen::Vector2d& distorted) const {
  if (IsPinhole()) return distorted;
  // Newton iterations on f(x) = Distort(x) - distorted with a central-difference Jacobian.
  Eigen::Vector2d x = distorted;
  for (int iteration = 0; iteration < 100; ++iteration) {
    const Eigen::Vector2d residual = Distort(x) - distorted;
    if (residual.squaredNorm() < 1e-30) break;
    const double step_u = std::max(1e-10, std::abs(x.x()) * 1e-7);
    const double step_v = std::max(1e-10, std::abs(x.y()) * 1e-7);
    Eigen::Matrix2d jacobian;
    jacobian.col(0) =
        (Distort(x + Eigen::Vector2d(step_u, 0)) - Distort(x - Eigen::Vector2d(step_u, 0))) /
        (2 * step_u);
    jacobian.col(1) =
        (Distort(x + Eigen::Vector2d(0, step_v)) - Distort(x - Eigen::Vector2d(0, step_v))) /
        (2 * step_v);
    const Eigen::Vector2d delta = jacobian.partialPivLu().solve(residual);
    x -= delta;
    if (delta.squaredNorm() < 1e-30 * (1 + x.squaredNorm())) break;
  }
  return x;
}

Eigen::Vector2d Camera::ImgFromCam(const Eigen::Vector2d& normalized) const {
  const Eigen::Vector2d d = Distort(normalized);
  return {FocalX() * d.x() + PrincipalX(), FocalY() * d.y() + PrincipalY()};
}

Eigen::Vector2d Camera::ImgFromCam(const Eigen::Vector3d& point_in_cam) const {
  return ImgFromCam(
      Eigen::Vector2d(point_in_cam.x() / point_in_cam.z(), point_in_cam.y() / point_in_cam.z()));
}

Eigen::Vector2d Camera::CamFromImg(const Eigen::Vector2d& pixel) const {
  const Eigen::Vector2d distorted((pixel.x() - PrincipalX()) / FocalX(),
                                  (pixel.y() - PrincipalY()) / FocalY());
  return Undistort(distorted);
}

Camera Camera::Rescaled(int new_width, int new_height) const {
  Check(new_width > 0 && new_height > 0, "cannot rescale a camera to ", new_width, "x", new_height);
  const double sx = static_cast<double>(new_width) / width;
  const double sy = static_cast<double>(new_height) / height;
  const bool same_scale = std::abs(sx - sy) <= 1e-12 * std::max(sx, sy);
  Camera out = *this;
  out.width = new_width;
  out.height = new_height;
  if (HasSingleFocal(model) && !same_scale) {
    const double f = params[0], cx = params[1], cy = params[2];
    if (model == CameraModelId::kSimplePinhole) {
      out.model = CameraModelId::kPinhole;
      out.params = {f, f, cx, cy};
    } else {
      const double k1 = params[3];
      const double k2 = model == CameraModelId::kRadial ? params[4] : 0.0;
      out.model = CameraModelId::kOpenCv;
      out.params = {f, f, cx, cy, k1, k2, 0.0, 0.0};
    }
  }
  if (HasSingleFocal(out.model)) {
    out.params[0] *= sx;
    out.params[1] *= sx;
    out.params[2] *= sy;
  } else {
    out.params[0] *= sx;
    out.params[1] *= sy;
    out.params[2] *= sx;
    out.params[3] *= sy;
  }
  return out;
}

Camera Camera::PinholePart() const {
  return Pinhole(width, height, FocalX(), FocalY(), PrincipalX(), PrincipalY());
}

bool Camera::operator==(const Camera& other) const {
  return model == other.model && width == other.width && height == other.height &&
         params == other.params;
}

namespace {
void ShiftPrincipalPoint(Camera* camera, double delta) {
  const auto [ix, iy] = camera->PrincipalPointIndices();
  camera->params[ix] += delta;
  camera->params[iy] += delta;
}
}  // namespace

void ConvertPrincipalPointFromOpenCv(Camera* camera) { ShiftPrincipalPoint(camera, 0.5); }
void ConvertPrincipalPointToOpenCv(Camera* camera) { ShiftPrincipalPoint(camera, -0.5); }
void ConvertPrincipalPointFromNyuToolbox(Camera* camera) { ShiftPrincipalPoint(camera, -0.5); }

}  // namespace dnd
