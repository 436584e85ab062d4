#include "ingest/nyu/nyu_raw.h"

#include <cctype>
#include <cmath>
#include <limits>

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/string_util.h"

namespace dnd {

std::optional<NyuRawFileName> ParseNyuRawFileName(const std::string& file_name) {
  if (file_name.size() < 5 || file_name[1] != '-') return std::nullopt;
  const char kind = file_name[0];
  if (kind != 'r' && kind != 'd' && kind != 'a') return std::nullopt;
  const size_t dot = file_name.rfind('.');
  if (dot == std::string::npos) return std::nullopt;
  const std::string ext = file_name.substr(dot);
  if ((kind == 'r' && ext != ".ppm") || (kind == 'd' && ext != ".pgm") ||
      (kind == 'a' && ext != ".dump")) {
    return std::nullopt;
  }
  const std::vector<std::string> parts = SplitAndTrim(file_name.substr(2, dot - 2), '-');
  if (parts.size() != 2) return std::nullopt;
  const std::optional<int64_t> ts = ParseDecimalToNanoseconds(parts[0], 1'000'000'000);
  const std::optional<int64_t> counter = ParseInt64(parts[1]);
  if (!ts || !counter || *ts < 0) return std::nullopt;
  return NyuRawFileName{kind, *ts, *counter};
}

Image<uint16_t> ReadPgm16(const std::filesystem::path& path, bool little_endian) {
  const std::string bytes = ReadFileToString(path);
  const std::string name = path.string();
  size_t pos = 0;
  auto next_token = [&]() -> std::string {
    while (pos < bytes.size()) {
      if (bytes[pos] == '#') {
        while (pos < bytes.size() && bytes[pos] != '\n') ++pos;
      } else if (std::isspace(static_cast<unsigned char>(bytes[pos]))) {
        ++pos;
      } else {
        break;
      }
    }
    const size_t start = pos;
    while (pos < bytes.size() && !std::isspace(static_cast<unsigned char>(bytes[pos]))) ++pos;
    return bytes.substr(start, pos - start);
  };
  if (next_token() != "P5") Fail(name, ": not a binary PGM (expected magic P5)");
  const std::optional<int64_t> width = ParseInt64(next_token());
  const std::optional<int64_t> height = ParseInt64(next_token());
  const std::optional<int64_t> maxval = ParseInt64(next_token());
  if (!width || !height || !maxval || *width <= 0 || *height <= 0 || *width > 100000 ||
      *height > 100000 || *maxval <= 0 || *maxval > 65535) {
    Fail(name, ": malformed PGM header");
  }
  ++pos;  // the single whitespace after maxval
  const size_t sample = *maxval > 255 ? 2 : 1;
  const size_t needed = static_cast<size_t>(*width) * *height * sample;
  if (bytes.size() < pos + needed) {
    Fail(name, ": truncated PGM (", bytes.size() - std::min(bytes.size(), pos), " data bytes, ",
         needed, " expected)");
  }
  Image<uint16_t> out(static_cast<int>(*width), static_cast<int>(*height), 1);
  const unsigned char* data = reinterpret_cast<const unsigned char*>(bytes.data()) + pos;
  for (size_t i = 0; i < out.data.size(); ++i) {
    if (sample == 1) {
      out.data[i] = data[i];
    } else {
      const uint16_t a = data[2 * i], b = data[2 * i + 1];
      out.data[i] =
          little_endian ? static_cast<uint16_t>(a | (b << 8)) : static_cast<uint16_t>((a << 8) | b);
    }
  }
  return out;
}

DepthMap NyuDisparityToDepth(const Image<uint16_t>& raw) {
  DepthMap out(raw.width, raw.height, 1, 0.0f);
  for (size_t i = 0; i < raw.data.size(); ++i) {
    const uint16_t d = raw.data[i];
    if (d >= kNyuInvalidDisparity) continue;
    const double depth = kNyuDepthParam1 / (kNyuDepthParam2 - d);
    if (depth > 0 && depth <= kNyuMaxDepthM) out.data[i] = static_cast<float>(depth);
  }
  return out;
}

DepthMap ReadNyuRawDepth(const std::filesystem::path& path) {
  const Image<uint16_t> raw = ReadPgm16(path, /*little_endian=*/true);
  for (uint16_t v : raw.data) {
    if (v > kNyuInvalidDisparity) {
      Fail(path.string(), ": sample ", v,
           " exceeds 2047: not an NYU raw disparity dump (or its byte order is not little-endian)");
    }
  }
  return NyuDisparityToDepth(raw);
}

NyuCalibration NyuToolboxCalibration() {
  // camera_params.m of the NYU Depth v2 toolbox (MATLAB, 1-based pixel coordinates).
  NyuCalibration c;
  c.rgb_camera_distorted = Camera::Create(
      CameraModelId::kFullOpenCv, 640, 480,
      {5.1885790117450188e+02, 5.1946961112127485e+02, 3.2558244941119034e+02,
       2.5373616633400465e+02, 2.0796615318809061e-01, -5.8613825163911781e-01,
       7.2231363135888329e-04, 1.0479627195765181e-03, 4.9856986684705107e-01, 0, 0, 0});
  c.depth_camera = Camera::Create(
      CameraModelId::kFullOpenCv, 640, 480,
      {5.8262448167737955e+02, 5.8269103270988637e+02, 3.1304475870804731e+02,
       2.3844389626620386e+02, -9.9897236553084481e-02, 3.9065324602765344e-01,
       1.9290592870229277e-03, -1.9422022475975055e-03, -5.1031725053400578e-01, 0, 0, 0});
  ConvertPrincipalPointFromNyuToolbox(&c.rgb_camera_distorted);
  ConvertPrincipalPointFromNyuToolbox(&c.depth_camera);
  c.rgb_camera = c.rgb_camera_distorted.PinholePart();
  // The toolbox: R = inv(R0') with R0 = -reshape(L, [3 3]) (column-major), T = [t_x; t_z; t_y]
  // (its own names), P = R * P_depth + T, then (X/Z, Y/Z) projected. R is minus a rotation, so
  // P is the colour-camera point negated; negating both sides gives the rotation inv(M') with
  // M = reshape(L, [3 3]) and the translation -T.
  const double l[9] = {9.9997798940829263e-01,  5.0518419386157446e-03, 4.3011152014118693e-03,
                       -5.0359919480810989e-03, 9.9998051861143999e-01, -3.6879781309514218e-03,
                       -4.3196624923060242e-03, 3.6662365748484798e-03, 9.9998394948385538e-01};
  Eigen::Matrix3d m_transposed;  // M' = rows (l0 l1 l2), (l3 l4 l5), (l6 l7 l8)
  m_transposed << l[0], l[1], l[2], l[3], l[4], l[5], l[6], l[7], l[8];
  const Eigen::Matrix3d rotation = m_transposed.inverse();
  const double t_x = 2.5031875059141302e-02, t_z = -2.9342312935846411e-04,
               t_y = 6.6238747008330102e-04;
  // Orthonormalise (the published matrix is orthonormal to ~1e-8).
  c.rgb_from_depth.rotation = Eigen::Quaterniond(rotation).normalized();
  c.rgb_from_depth.translation = -Eigen::Vector3d(t_x, t_z, t_y);
  return c;
}

NyuDepthRegistration::NyuDepthRegistration(const NyuCalibration& calibration)
    : calibration_(calibration) {
  const Camera& depth_camera = calibration_.depth_camera;
  rays_.resize(static_cast<size_t>(depth_camera.width) * depth_camera.height);
  for (int y = 0; y < depth_camera.height; ++y) {
    for (int x = 0; x < depth_camera.width; ++x) {
      rays_[static_cast<size_t>(y) * depth_camera.width + x] =
          depth_camera.CamFromImg(Eigen::Vector2d(x + 0.5, y + 0.5));
    }
  }
  const Camera& rgb = calibration_.rgb_camera_distorted;
  const cv::Matx33d k(rgb.FocalX(), 0, rgb.PrincipalX() - 0.5, 0, rgb.FocalY(),
                      rgb.PrincipalY() - 0.5, 0, 0, 1);
  const std::vector<double> distortion = {rgb.params[4], rgb.params[5], rgb.params[6],
                                          rgb.params[7], rgb.params[8]};
  cv::Mat map_x, map_y;
  cv::initUndistortRectifyMap(k, distortion, cv::noArray(), k, cv::Size(rgb.width, rgb.height),
                              CV_32FC1, map_x, map_y);
  map_x_.assign(map_x.begin<float>(), map_x.end<float>());
  map_y_.assign(map_y.begin<float>(), map_y.end<float>());
}

DepthMap NyuDepthRegistration::Register(const DepthMap& depth) const {
  const Camera& depth_camera = calibration_.depth_camera;
  const Camera& rgb = calibration_.rgb_camera;
  Check(depth.width == depth_camera.width && depth.height == depth_camera.height,
        "NYU registration: depth is ", depth.width, "x", depth.height, ", expected ",
        depth_camera.width, "x", depth_camera.height);
  DepthMap out(rgb.width, rgb.height, 1, 0.0f);
  const Eigen::Matrix3d rotation = calibration_.rgb_from_depth.rotation.toRotationMatrix();
  const Eigen::Vector3d& translation = calibration_.rgb_from_depth.translation;
  for (size_t i = 0; i < depth.data.size(); ++i) {
    const float z = depth.data[i];
    if (!(z > 0)) continue;
    const Eigen::Vector3d p_depth(rays_[i].x() * z, rays_[i].y() * z, z);
    const Eigen::Vector3d p = rotation * p_depth + translation;
    if (p.z() <= 0) continue;
    const Eigen::Vector2d pixel = rgb.ImgFromCam(p);
    const double fx = std::floor(pixel.x()), fy = std::floor(pixel.y());
    if (fx < 0 || fy < 0 || fx >= rgb.width || fy >= rgb.height) continue;
    float& target = out.at(static_cast<int>(fx), static_cast<int>(fy));
    const float pz = static_cast<float>(p.z());
    if (target == 0 || pz < target) target = pz;
  }
  return out;
}

RgbImage NyuDepthRegistration::UndistortRgb(const RgbImage& rgb) const {
  const Camera& camera = calibration_.rgb_camera;
  Check(rgb.width == camera.width && rgb.height == camera.height, "NYU undistortion: image is ",
        rgb.width, "x", rgb.height, ", expected ", camera.width, "x", camera.height);
  RgbImage copy = rgb;
  const cv::Mat map_x(camera.height, camera.width, CV_32FC1, const_cast<float*>(map_x_.data()));
  const cv::Mat map_y(camera.height, camera.width, CV_32FC1, const_cast<float*>(map_y_.data()));
  cv::Mat out;
  cv::remap(AsCvMat(copy), out, map_x, map_y, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return RgbFromCvMat(out);
}

}  // namespace dnd
