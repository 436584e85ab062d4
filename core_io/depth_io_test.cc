#include "core_io/depth_io.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <thread>

#include <opencv2/imgcodecs.hpp>

#include "core_io/png_gray.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// Reads the png16 file `path` with ReadDepth(), which must take the fast path, and returns how
// many of its pixels differ from OpenCV's values / `scale`.
int64_t PixelsDifferingFromOpenCv(const fs::path& path, double scale) {
  const int64_t before = GrayPngFastDecodes();
  const DepthMap depth = ReadDepth(path, DepthEncoding{"png16", scale});
  EXPECT_EQ(GrayPngFastDecodes(), before + 1) << path;
  const cv::Mat mat = cv::imread(path.string(), cv::IMREAD_ANYDEPTH | cv::IMREAD_UNCHANGED);
  EXPECT_EQ(mat.type(), CV_16UC1);
  if (mat.type() != CV_16UC1 || depth.data.size() != mat.total()) return -1;
  int64_t differ = 0;
  for (int y = 0; y < mat.rows; ++y) {
    for (int x = 0; x < mat.cols; ++x) {
      differ += depth.at(x, y) != static_cast<float>(mat.at<uint16_t>(y, x) / scale) ? 1 : 0;
    }
  }
  return differ;
}

class DepthIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dnd_depth_io_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    depth_ = DepthMap(37, 23, 1, 0.0f);
    for (int y = 0; y < depth_.height; ++y) {
      for (int x = 0; x < depth_.width; ++x) {
        depth_.at(x, y) = ((x + y) % 7 == 0) ? 0.0f : 0.5f + 0.013f * x + 0.071f * y;
      }
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  void ExpectErrorNaming(const fs::path& path, const DepthEncoding& encoding, int w = 0,
                         int h = 0) {
    try {
      ReadDepth(path, encoding, w, h);
      ADD_FAILURE() << path << " was accepted";
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
    }
  }

  fs::path dir_;
  DepthMap depth_;
};

TEST_F(DepthIoTest, FloatFormatsRoundTripExactly) {
  for (const std::string format : {"tiff", "exr", "npy", "kapture_depth"}) {
    const fs::path path = dir_ / ("d" + DepthFormatExtension(format));
    WriteDepth(path, depth_, DepthEncoding{format, 0});
    const DepthMap back = ReadDepth(path, DepthEncoding{format, 0}, depth_.width, depth_.height);
    EXPECT_EQ(back.width, depth_.width) << format;
    EXPECT_EQ(back.data, depth_.data) << format;
    // "auto" picks the format from the extension.
    EXPECT_EQ(ReadDepth(path, DepthEncoding{"auto", 0}, depth_.width, depth_.height).data,
              depth_.data);
  }
}

TEST_F(DepthIoTest, ReadDepthIntoReusesTheBufferAndOverwritesItWhole) {
  const fs::path a = dir_ / "a.tiff", b = dir_ / "b.tiff";
  WriteDepth(a, depth_, DefaultDepthEncoding());
  DepthMap other = depth_;
  for (float& v : other.data) v = v * 2 + 1;
  WriteDepth(b, other, DefaultDepthEncoding());
  DepthMap read;
  ReadDepthInto(a, DepthEncoding{"auto", 0}, 0, 0, &read);
  EXPECT_EQ(read.data, depth_.data);
  const float* buffer = read.data.data();
  ReadDepthInto(b, DepthEncoding{"auto", 0}, depth_.width, depth_.height, &read);
  EXPECT_EQ(read.data.data(), buffer) << "a map of the same size is read into the same memory";
  EXPECT_EQ(read.data, other.data);
  // A larger buffer from before shrinks to the file's size.
  DepthMap large(100, 100, 1, 7.0f);
  ReadDepthInto(a, DepthEncoding{"tiff", 0}, 0, 0, &large);
  EXPECT_EQ(large.width, depth_.width);
  EXPECT_EQ(large.height, depth_.height);
  EXPECT_EQ(large.data, depth_.data);
}

TEST_F(DepthIoTest, WritesAreByteIdenticalBetweenRuns) {
  const std::vector<std::string> formats = {"tiff", "exr", "png16", "npy", "kapture_depth"};
  for (int run = 0; run < 2; ++run) {
    for (const std::string& format : formats) {
      const DepthEncoding encoding{format, format == "png16" ? 1000.0 : 0.0};
      WriteDepth(dir_ / (std::to_string(run) + DepthFormatExtension(format)), depth_, encoding);
    }
    // A time stamp in a file header would change between the two runs.
    if (run == 0) std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  }
  for (const std::string& format : formats) {
    EXPECT_EQ(ReadFileToString(dir_ / ("0" + DepthFormatExtension(format))),
              ReadFileToString(dir_ / ("1" + DepthFormatExtension(format))))
        << format;
  }
}

TEST_F(DepthIoTest, Png16RoundTripsWithinHalfAStepAtEveryScale) {
  for (double scale : {1000.0, 5000.0, 256.0}) {
    const fs::path path = dir_ / ("d" + std::to_string(static_cast<int>(scale)) + ".png");
    WriteDepth(path, depth_, DepthEncoding{"png16", scale});
    const DepthMap back = ReadDepth(path, DepthEncoding{"png16", scale});
    ASSERT_EQ(back.data.size(), depth_.data.size());
    for (size_t i = 0; i < back.data.size(); ++i) {
      EXPECT_NEAR(back.data[i], depth_.data[i], 0.5 / scale + 1e-6) << scale;
      EXPECT_EQ(back.data[i] == 0.0f, depth_.data[i] == 0.0f);
    }
  }
  // Depth beyond 65535 / scale cannot be stored: written as "no value".
  DepthMap far(2, 1, 1, 20.0f);
  WriteDepth(dir_ / "far.png", far, DepthEncoding{"png16", 5000});
  EXPECT_EQ(ReadDepth(dir_ / "far.png", DepthEncoding{"png16", 5000}).data[0], 0.0f);
}

TEST_F(DepthIoTest, Png16FastPathGivesOpenCvsValuesAndKeepsItsErrors) {
  const fs::path path = dir_ / "d.png";
  WriteDepth(path, depth_, DepthEncoding{"png16", 1000.0});
  EXPECT_EQ(PixelsDifferingFromOpenCv(path, 1000.0), 0);
  // An 8-bit PNG decodes on the fast path but is still refused as depth.
  ASSERT_TRUE(cv::imwrite((dir_ / "eight.png").string(), cv::Mat(3, 4, CV_8UC1, cv::Scalar(9))));
  try {
    ReadDepth(dir_ / "eight.png", DepthEncoding{"png16", 1000.0});
    ADD_FAILURE() << "an 8-bit depth PNG was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("must be 16-bit"), std::string::npos) << error.what();
  }
}

TEST_F(DepthIoTest, NpyHalfAndUint16WithScale) {
  NpyArray half = MakeNpyArray(NpyDtype::kFloat16, {2, 3});
  NpyArray u16 = MakeNpyArray(NpyDtype::kUint16, {2, 3});
  for (int i = 0; i < 6; ++i) {
    half.MutableAs<uint16_t>()[i] = FloatToHalf(0.5f * (i + 1));
    u16.MutableAs<uint16_t>()[i] = static_cast<uint16_t>(1000 * i);
  }
  WriteNpy(dir_ / "half.npy", half);
  WriteNpy(dir_ / "u16.npy", u16);
  const DepthMap h = ReadDepth(dir_ / "half.npy", DepthEncoding{"npy", 0});
  EXPECT_EQ(h.width, 3);
  EXPECT_FLOAT_EQ(h.at(2, 1), 3.0f);
  const DepthMap u = ReadDepth(dir_ / "u16.npy", DepthEncoding{"npy", 1000});
  EXPECT_FLOAT_EQ(u.at(1, 1), 4.0f);
  ExpectErrorNaming(dir_ / "u16.npy", DepthEncoding{"npy", 0});  // uint16 needs a scale
}

TEST_F(DepthIoTest, EmptyNpyArraysAreRefusedNamingTheFile) {
  // Shape (0, 4) once reached memcpy with a null pointer (UBSan; fuzz finding).
  for (const std::vector<int64_t>& shape : {std::vector<int64_t>{0, 4}, {4, 0}, {0, 0}}) {
    for (const NpyDtype dtype : {NpyDtype::kFloat32, NpyDtype::kFloat16}) {
      WriteNpy(dir_ / "empty.npy", MakeNpyArray(dtype, shape));
      ExpectErrorNaming(dir_ / "empty.npy", DepthEncoding{"npy", 0});
    }
  }
  WriteNpy(dir_ / "empty_maps.npy", MakeNpyArray(NpyDtype::kFloat32, {3, 0, 4}));
  EXPECT_THROW(ReadDepthStack(dir_ / "empty_maps.npy"), Error);
  WriteNpy(dir_ / "no_maps.npy", MakeNpyArray(NpyDtype::kFloat32, {0, 2, 4}));
  EXPECT_TRUE(ReadDepthStack(dir_ / "no_maps.npy").empty());
}

TEST_F(DepthIoTest, StacksRoundTrip) {
  std::vector<DepthMap> stack = {depth_, depth_, depth_};
  stack[1].at(3, 4) = 42.0f;
  WriteDepthStack(dir_ / "stack.npy", stack);
  const std::vector<DepthMap> back = ReadDepthStack(dir_ / "stack.npy");
  ASSERT_EQ(back.size(), 3u);
  EXPECT_FLOAT_EQ(back[1].at(3, 4), 42.0f);
  EXPECT_EQ(back[2].data, depth_.data);
  EXPECT_THROW(ReadDepthStack(dir_ / "missing.npy"), Error);
}

TEST_F(DepthIoTest, TruncatedEmptyAndWrongSizeFilesNameTheFile) {
  for (const std::string format : {"tiff", "exr", "png16", "npy", "kapture_depth"}) {
    const DepthEncoding encoding{format, format == "png16" ? 1000.0 : 0.0};
    const fs::path path = dir_ / ("good" + DepthFormatExtension(format));
    WriteDepth(path, depth_, encoding);
    const std::string bytes = ReadFileToString(path);
    const fs::path truncated = dir_ / ("truncated" + DepthFormatExtension(format));
    WriteFileAtomic(truncated, bytes.substr(0, bytes.size() / 2));
    const fs::path empty = dir_ / ("empty" + DepthFormatExtension(format));
    WriteFileAtomic(empty, "");
    SCOPED_TRACE(format);
    ExpectErrorNaming(truncated, encoding, depth_.width, depth_.height);
    ExpectErrorNaming(empty, encoding, depth_.width, depth_.height);
    ExpectErrorNaming(path, encoding, depth_.width + 1, depth_.height);  // wrong size
    ExpectErrorNaming(dir_ / ("missing" + DepthFormatExtension(format)), encoding, depth_.width,
                      depth_.height);
  }
  ExpectErrorNaming(dir_ / "good.depth", DepthEncoding{"kapture_depth", 0});  // no camera size
}

TEST(DepthIoFixture, RealTumDepthTakesTheFastPathWithOpenCvsValues) {
  // Written by another encoder than OpenCV's, in 15 IDAT chunks.
  const fs::path path = fs::path(DND_SHARED_DATA_DIR) / "tum" / "TUM_depth.png";
  if (!fs::exists(path)) GTEST_SKIP() << "fixture missing: " << path;
  EXPECT_EQ(PixelsDifferingFromOpenCv(path, 5000.0), 0);
}

TEST(DepthIoFixture, RealTumDepthDecodes) {
  const fs::path path = fs::path(DND_SHARED_DATA_DIR) / "tum" / "TUM_depth.png";
  if (!fs::exists(path)) GTEST_SKIP() << "fixture missing: " << path;
  const DepthMap depth = ReadDepth(path, DepthEncoding{"png16", 5000});
  int64_t valid = 0;
  float lo = 1e9f, hi = 0;
  for (float d : depth.data) {
    if (d > 0) {
      ++valid;
      lo = std::min(lo, d);
      hi = std::max(hi, d);
    }
  }
  EXPECT_EQ(valid, 248250);
  EXPECT_NEAR(lo, 1.464, 1e-4);
  EXPECT_NEAR(hi, 9.331, 1e-4);
}

}  // namespace
}  // namespace dnd
