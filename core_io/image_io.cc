#include "core_io/image_io.h"

#include <OpenImageIO/imageio.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core_io/png_gray.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {
// Throws the truncated-PNG error for `path` unless `bytes` (the file, or at least its last 12
// bytes) ends with the 12-byte IEND chunk: length 0, "IEND", CRC ae 42 60 82.
void CheckPngTail(const fs::path& path, const std::string& bytes) {
  static const char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', '\xae', '\x42', '\x60', '\x82'};
  if (bytes.size() < 12 || std::memcmp(bytes.data() + bytes.size() - 12, kIend, 12) != 0) {
    Fail(path.string(), ": truncated or corrupt PNG (it does not end with an IEND chunk)");
  }
}

// Reads the whole file into `*bytes` (reusing its buffer); false when it cannot be opened as a
// regular file.
bool ReadFileInto(const fs::path& path, std::string* bytes) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  struct stat info;
  if (::fstat(fd, &info) != 0 || !S_ISREG(info.st_mode)) {
    ::close(fd);
    return false;
  }
  bytes->resize(static_cast<size_t>(info.st_size));
  size_t done = 0;
  while (done < bytes->size()) {
    const ssize_t got = ::read(fd, bytes->data() + done, bytes->size() - done);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    done += static_cast<size_t>(got);
  }
  ::close(fd);
  if (done != bytes->size()) Fail(path.string(), ": read ", done, " of ", bytes->size(), " bytes");
  return true;
}

// A per-thread buffer for whole files, kept between calls.
std::string& ThreadFileBuffer() {
  thread_local std::string buffer;
  return buffer;
}

void CheckExists(const fs::path& path, const char* what) {
  const int64_t size = FileSizeOrMinusOne(path);
  if (size < 0) Fail(path.string(), ": ", what, " does not exist");
  if (size == 0) Fail(path.string(), ": ", what, " is empty (0 bytes)");
  CheckPngComplete(path);
}
}  // namespace

void CheckPngComplete(const fs::path& path) {
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension != ".png") return;
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  std::string tail(12, '\0');
  if (!in || in.tellg() < 12 || !in.seekg(-12, std::ios::end) || !in.read(tail.data(), 12)) {
    tail.clear();
  }
  CheckPngTail(path, tail);
}

RgbImage ReadRgb(const fs::path& path) {
  CheckExists(path, "image");
  cv::Mat mat = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  if (mat.empty()) Fail(path.string(), ": cannot decode image (truncated or corrupt?)");
  if (mat.depth() == CV_16U) mat.convertTo(mat, CV_8U, 1.0 / 257.0);
  if (mat.depth() != CV_8U) Fail(path.string(), ": unsupported image bit depth");
  cv::Mat rgb;
  if (mat.channels() == 1) {
    cv::cvtColor(mat, rgb, cv::COLOR_GRAY2RGB);
  } else if (mat.channels() == 3) {
    cv::cvtColor(mat, rgb, cv::COLOR_BGR2RGB);
  } else if (mat.channels() == 4) {
    cv::cvtColor(mat, rgb, cv::COLOR_BGRA2RGB);
  } else {
    Fail(path.string(), ": unsupported channel count ", mat.channels());
  }
  return RgbFromCvMat(rgb);
}

void WriteRgb(const fs::path& path, const RgbImage& image) {
  Check(image.channels == 3, path.string(), ": WriteRgb needs 3 channels");
  RgbImage copy = image;
  cv::Mat bgr;
  cv::cvtColor(AsCvMat(copy), bgr, cv::COLOR_RGB2BGR);
  WriteViaTemporary(path, [&](const fs::path& tmp) {
    if (!cv::imwrite(tmp.string(), bgr)) Fail(path.string(), ": image write failed");
  });
}

InstanceMask ReadInstanceMask(const fs::path& path) {
  InstanceMask mask;
  ReadInstanceMaskInto(path, &mask);
  return mask;
}

void ReadInstanceMaskInto(const fs::path& path, InstanceMask* mask) {
  std::string extension = path.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".png") {
    // One read of the file: its size, its IEND chunk and the fast decode.
    std::string& bytes = ThreadFileBuffer();
    if (!ReadFileInto(path, &bytes)) Fail(path.string(), ": mask does not exist");
    if (bytes.empty()) Fail(path.string(), ": mask is empty (0 bytes)");
    CheckPngTail(path, bytes);
    if (DecodeGrayPng(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), mask)) return;
  } else {
    CheckExists(path, "mask");
  }
  cv::Mat mat = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_UNCHANGED);
  if (mat.empty()) Fail(path.string(), ": cannot decode mask (truncated or corrupt?)");
  if (mat.channels() != 1) {
    Fail(path.string(), ": mask must have one channel, got ", mat.channels());
  }
  if (mat.depth() == CV_8U) mat.convertTo(mat, CV_16U);
  if (mat.depth() != CV_16U) Fail(path.string(), ": mask must be 8- or 16-bit");
  *mask = MaskFromCvMat(mat);
}

void WriteInstanceMask(const fs::path& path, const InstanceMask& mask) {
  InstanceMask copy = mask;
  const cv::Mat mat = AsCvMat(copy);
  WriteViaTemporary(path, [&](const fs::path& tmp) {
    if (!cv::imwrite(tmp.string(), mat)) Fail(path.string(), ": mask write failed");
  });
}

std::pair<int, int> ReadImageSize(const fs::path& path) {
  CheckExists(path, "image");
  auto input = OIIO::ImageInput::open(path.string());
  if (!input) Fail(path.string(), ": cannot open as an image: ", OIIO::geterror());
  const auto size = std::make_pair(input->spec().width, input->spec().height);
  input->close();
  return size;
}

cv::Mat AsCvMat(RgbImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC3, image.data.data());
}
cv::Mat AsCvMat(DepthMap& depth) {
  return cv::Mat(depth.height, depth.width, CV_32FC1, depth.data.data());
}
cv::Mat AsCvMat(InstanceMask& mask) {
  return cv::Mat(mask.height, mask.width, CV_16UC1, mask.data.data());
}

RgbImage RgbFromCvMat(const cv::Mat& mat) {
  Check(mat.type() == CV_8UC3, "RgbFromCvMat: expected CV_8UC3");
  RgbImage image(mat.cols, mat.rows, 3);
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(&image.at(0, y), mat.ptr<uint8_t>(y), static_cast<size_t>(mat.cols) * 3);
  }
  return image;
}

DepthMap DepthFromCvMat(const cv::Mat& mat) {
  Check(mat.type() == CV_32FC1, "DepthFromCvMat: expected CV_32FC1");
  DepthMap depth(mat.cols, mat.rows, 1);
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(&depth.at(0, y), mat.ptr<float>(y), static_cast<size_t>(mat.cols) * 4);
  }
  return depth;
}

InstanceMask MaskFromCvMat(const cv::Mat& mat) {
  Check(mat.type() == CV_16UC1, "MaskFromCvMat: expected CV_16UC1");
  InstanceMask mask(mat.cols, mat.rows, 1);
  for (int y = 0; y < mat.rows; ++y) {
    std::memcpy(&mask.at(0, y), mat.ptr<uint16_t>(y), static_cast<size_t>(mat.cols) * 2);
  }
  return mask;
}

}  // namespace dnd
