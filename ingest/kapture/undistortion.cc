#include "ingest/kapture/undistortion.h"

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <set>

#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

Camera TargetPinholeCamera(const Camera& raw, int max_width) {
  Camera target = raw.PinholePart();
  if (max_width > 0 && raw.width > max_width) {
    const int height =
        std::max(1, static_cast<int>(std::lround(raw.height * double(max_width) / raw.width)));
    target = target.Rescaled(max_width, height);
  }
  return target;
}

namespace {

// Resamples an image with the nearest neighbour through remap maps (0 outside).
template <typename ImageT>
cv::Mat RemapNearest(const ImageT& raw, const cv::Mat& map_x, const cv::Mat& map_y) {
  ImageT copy = raw;
  cv::Mat out;
  cv::remap(AsCvMat(copy), out, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT,
            cv::Scalar(0));
  return out;
}

}  // namespace

Undistorter::Undistorter(const Camera& raw, const Camera& target) : raw_(raw), target_(target) {
  identity_ = raw.IsPinhole() && raw.PinholePart() == target;
  if (identity_) return;
  map_x_.create(target.height, target.width, CV_32F);
  map_y_.create(target.height, target.width, CV_32F);
  const double fx = target.FocalX(), fy = target.FocalY();
  const double cx = target.PrincipalX(), cy = target.PrincipalY();
  for (int y = 0; y < target.height; ++y) {
    for (int x = 0; x < target.width; ++x) {
      // COLMAP centres: pixel (x, y) is centred at (x + 0.5, y + 0.5); OpenCV's remap samples
      // at integer centres, hence the -0.5 on the raw side.
      const Eigen::Vector2d normalized((x + 0.5 - cx) / fx, (y + 0.5 - cy) / fy);
      const Eigen::Vector2d pixel = raw.ImgFromCam(normalized);
      map_x_.at<float>(y, x) = static_cast<float>(pixel.x() - 0.5);
      map_y_.at<float>(y, x) = static_cast<float>(pixel.y() - 0.5);
    }
  }
}

RgbImage Undistorter::Rgb(const RgbImage& raw, const std::string& source) const {
  Check(raw.width == raw_.width && raw.height == raw_.height, source, ": image is ", raw.width, "x",
        raw.height, " but its camera is ", raw_.width, "x", raw_.height);
  if (identity_) return raw;
  RgbImage copy = raw;
  cv::Mat out;
  cv::remap(AsCvMat(copy), out, map_x_, map_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT,
            cv::Scalar(0, 0, 0));
  return RgbFromCvMat(out);
}

InstanceMask Undistorter::Mask(const InstanceMask& raw, const std::string& source) const {
  Check(raw.width == raw_.width && raw.height == raw_.height, source, ": mask is ", raw.width, "x",
        raw.height, " but its camera is ", raw_.width, "x", raw_.height);
  if (identity_) return raw;
  return MaskFromCvMat(RemapNearest(raw, map_x_, map_y_));
}

DepthMap Undistorter::Depth(const DepthMap& raw, const std::string& source) const {
  Check(raw.width == raw_.width && raw.height == raw_.height, source, ": depth map is ", raw.width,
        "x", raw.height, " but its camera is ", raw_.width, "x", raw_.height);
  if (identity_) return raw;
  return DepthFromCvMat(RemapNearest(raw, map_x_, map_y_));
}

MaskMode MaskModeFromName(const std::string& name) {
  if (name == "auto") return MaskMode::kAuto;
  if (name == "instance") return MaskMode::kInstance;
  if (name == "binary") return MaskMode::kBinary;
  Fail("unknown mask kind '", name, "' (expected auto, instance or binary)");
}

InstanceMask ReadPersonMask(const std::filesystem::path& path, int width, int height, MaskMode mode,
                            bool* was_binary) {
  if (FileSizeOrMinusOne(path) <= 0) Fail(path.string(), ": mask is missing or empty");
  InstanceMask mask = ReadInstanceMask(path);
  Check(mask.width == width && mask.height == height, path.string(), ": mask is ", mask.width, "x",
        mask.height, " but the raw image is ", width, "x", height);
  bool binary = mode == MaskMode::kBinary;
  if (mode == MaskMode::kAuto) {
    uint16_t first = 0;
    binary = true;
    for (uint16_t v : mask.data) {
      if (v == 0) continue;
      if (first == 0) {
        first = v;
      } else if (v != first) {
        binary = false;
        break;
      }
    }
  }
  if (was_binary != nullptr) *was_binary = binary;
  if (!binary) return mask;
  cv::Mat foreground(height, width, CV_8U);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) foreground.at<uint8_t>(y, x) = mask.at(x, y) > 0 ? 1 : 0;
  }
  cv::Mat labels;
  const int count = cv::connectedComponents(foreground, labels, 8, CV_32S);
  Check(count - 1 <= 65535, path.string(), ": more than 65535 connected components");
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) mask.at(x, y) = static_cast<uint16_t>(labels.at<int32_t>(y, x));
  }
  return mask;
}

CrowdStats ComputeCrowdStats(const InstanceMask& mask) {
  CrowdStats stats;
  if (mask.NumPixels() == 0) return stats;
  std::set<uint16_t> ids;
  int64_t person = 0;
  for (uint16_t v : mask.data) {
    if (v == 0) continue;
    ++person;
    ids.insert(v);
  }
  stats.crowd_density = static_cast<double>(person) / static_cast<double>(mask.NumPixels());
  stats.num_people = static_cast<int64_t>(ids.size());
  return stats;
}

}  // namespace dnd
