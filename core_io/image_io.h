// Colour image and instance-mask I/O (OpenCV), plus conversions to cv::Mat.
#pragma once

#include <filesystem>

#include <opencv2/core.hpp>

#include "core/image.h"

namespace dnd {

// Reads an 8-bit colour image as RGB (grey and RGBA are converted; 16-bit is scaled to 8 bits).
// Throws dnd::Error naming the file when it is missing or cannot be decoded.
RgbImage ReadRgb(const std::filesystem::path& path);

// Throws dnd::Error naming the file when a .png does not end with its IEND chunk (truncated:
// libpng would print its own message to stderr before failing); other files pass.
void CheckPngComplete(const std::filesystem::path& path);

// Writes an RGB image atomically (format from the extension; PNG for .png).
void WriteRgb(const std::filesystem::path& path, const RgbImage& image);

// Reads a person mask: a 1-channel 16-bit PNG (8-bit accepted) with 0 = background and
// k = instance k. Throws dnd::Error naming the file.
InstanceMask ReadInstanceMask(const std::filesystem::path& path);

// ReadInstanceMask() into `*mask`, reusing the buffer it holds (a loop over masks of one size
// then allocates nothing); non-interlaced greyscale PNGs are decoded by core_io/png_gray.h,
// others by OpenCV, with the same values and errors.
void ReadInstanceMaskInto(const std::filesystem::path& path, InstanceMask* mask);

// Writes a mask atomically as a 16-bit PNG.
void WriteInstanceMask(const std::filesystem::path& path, const InstanceMask& mask);

// Returns (width, height) of an image file from its header, without decoding the pixels.
std::pair<int, int> ReadImageSize(const std::filesystem::path& path);

// Wraps image data as a cv::Mat that shares the memory (CV_8UC3 RGB, CV_32F, CV_16U).
cv::Mat AsCvMat(RgbImage& image);
cv::Mat AsCvMat(DepthMap& depth);
cv::Mat AsCvMat(InstanceMask& mask);

// Copies a cv::Mat into an image (CV_8UC3 expected in RGB order, CV_32FC1, CV_16UC1).
RgbImage RgbFromCvMat(const cv::Mat& mat);
DepthMap DepthFromCvMat(const cv::Mat& mat);
InstanceMask MaskFromCvMat(const cv::Mat& mat);

}  // namespace dnd
