#include "core_io/png_gray.h"

#include <unistd.h>
#include <zlib.h>

#include <cstdlib>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

void PutBigEndian32(std::string* out, uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out->push_back(static_cast<char>(v >> shift));
}

void PutChunk(std::string* png, const char* type, const std::string& data) {
  PutBigEndian32(png, static_cast<uint32_t>(data.size()));
  const std::string body = std::string(type, 4) + data;
  png->append(body);
  PutBigEndian32(png, static_cast<uint32_t>(
                          crc32(0, reinterpret_cast<const Bytef*>(body.data()), body.size())));
}

uint8_t PaethPredictor(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return static_cast<uint8_t>(a);
  return static_cast<uint8_t>(pb <= pc ? b : c);
}

// A greyscale PNG of `values` (bit depth 8 or 16), row y filtered with filters[y % size], the
// image data split into IDAT chunks of at most `idat_bytes`; `extra` is an ancillary chunk
// type put before the image data ("" for none); the header claims `declared_height` rows
// when it is > 0.
std::string MakePng(const std::vector<uint16_t>& values, int width, int height, int bit_depth,
                    const std::vector<int>& filters, size_t idat_bytes, const char* extra = "",
                    int declared_height = 0) {
  const int bpp = bit_depth / 8;
  const size_t stride = static_cast<size_t>(width) * bpp;
  std::vector<uint8_t> raw(stride * height);
  for (size_t i = 0; i < values.size(); ++i) {
    if (bpp == 2) {
      raw[2 * i] = static_cast<uint8_t>(values[i] >> 8);
      raw[2 * i + 1] = static_cast<uint8_t>(values[i]);
    } else {
      raw[i] = static_cast<uint8_t>(values[i]);
    }
  }
  std::string filtered;
  for (int y = 0; y < height; ++y) {
    const int filter = filters[y % filters.size()];
    filtered.push_back(static_cast<char>(filter));
    const uint8_t* row = raw.data() + y * stride;
    for (size_t i = 0; i < stride; ++i) {
      const int a = i >= static_cast<size_t>(bpp) ? row[i - bpp] : 0;
      const int b = y > 0 ? row[i - stride] : 0;
      const int c = (y > 0 && i >= static_cast<size_t>(bpp)) ? row[i - stride - bpp] : 0;
      const int predictor[5] = {0, a, b, (a + b) / 2, PaethPredictor(a, b, c)};
      // Filter types past 4 do not exist: their rows are written unfiltered.
      filtered.push_back(static_cast<char>(row[i] - (filter <= 4 ? predictor[filter] : 0)));
    }
  }
  uLongf packed_size = compressBound(filtered.size());
  std::string packed(packed_size, '\0');
  EXPECT_EQ(compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size,
                      reinterpret_cast<const Bytef*>(filtered.data()), filtered.size(), 6),
            Z_OK);
  packed.resize(packed_size);
  std::string png = "\x89PNG\r\n\x1a\n";
  std::string header;
  PutBigEndian32(&header, width);
  PutBigEndian32(&header, declared_height > 0 ? declared_height : height);
  header += std::string{static_cast<char>(bit_depth), 0, 0, 0, 0};
  PutChunk(&png, "IHDR", header);
  if (*extra != '\0') PutChunk(&png, extra, "x");
  for (size_t at = 0; at < packed.size(); at += idat_bytes) {
    PutChunk(&png, "IDAT", packed.substr(at, idat_bytes));
  }
  PutChunk(&png, "IEND", "");
  return png;
}

std::vector<uint16_t> RandomValues(size_t n, int bit_depth, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<uint16_t> values(n);
  const uint32_t max_value = bit_depth == 16 ? 65535 : 255;
  for (size_t i = 0; i < n; ++i) {
    // Runs of equal values (as in masks) between random ones.
    values[i] = (i % 7 < 3 && i > 0) ? values[i - 1] : static_cast<uint16_t>(rng() % (max_value + 1));
  }
  return values;
}

bool Decode(const std::string& png, InstanceMask* out) {
  return DecodeGrayPng(reinterpret_cast<const uint8_t*>(png.data()), png.size(), out);
}

// What OpenCV's libpng path gives for the same bytes, as ReadInstanceMask converts it.
std::vector<uint16_t> DecodeWithOpenCv(const std::string& png) {
  const std::vector<uint8_t> bytes(png.begin(), png.end());
  cv::Mat mat = cv::imdecode(bytes, cv::IMREAD_ANYDEPTH | cv::IMREAD_UNCHANGED);
  EXPECT_FALSE(mat.empty());
  if (mat.depth() == CV_8U) mat.convertTo(mat, CV_16U);
  return MaskFromCvMat(mat).data;
}

TEST(PngGrayTest, EveryFilterAndBitDepthMatchesLibpng) {
  for (int bit_depth : {8, 16}) {
    for (int filter = 0; filter <= 4; ++filter) {
      const int width = 37, height = 11;
      const std::vector<uint16_t> values = RandomValues(width * height, bit_depth, 7 + filter);
      const std::string png = MakePng(values, width, height, bit_depth, {filter}, 1 << 20);
      InstanceMask out;
      ASSERT_TRUE(Decode(png, &out)) << "bit depth " << bit_depth << ", filter " << filter;
      EXPECT_EQ(out.width, width);
      EXPECT_EQ(out.height, height);
      EXPECT_EQ(out.data, values) << "bit depth " << bit_depth << ", filter " << filter;
      EXPECT_EQ(out.data, DecodeWithOpenCv(png));
    }
  }
}

TEST(PngGrayTest, MixedFiltersAndSplitImageData) {
  const int width = 64, height = 40;
  const std::vector<uint16_t> values = RandomValues(width * height, 16, 3);
  const std::string png =
      MakePng(values, width, height, 16, {4, 1, 0, 3, 2, 4, 4}, 100, "tEXt");
  InstanceMask out;
  ASSERT_TRUE(Decode(png, &out));
  EXPECT_EQ(out.data, values);
}

TEST(PngGrayTest, LeavesOtherFilesToLibpng) {
  const int width = 16, height = 8;
  const std::vector<uint16_t> values = RandomValues(width * height, 16, 5);
  const std::string good = MakePng(values, width, height, 16, {2}, 1 << 20);
  InstanceMask out;
  out.width = 3;
  // A chunk this path does not know (tRNS changes what libpng returns).
  EXPECT_FALSE(Decode(MakePng(values, width, height, 16, {2}, 1 << 20, "tRNS"), &out));
  // A bad CRC in the image data.
  std::string bad_crc = good;
  bad_crc[bad_crc.size() - 12 - 1] ^= 0x55;
  EXPECT_FALSE(Decode(bad_crc, &out));
  // Image data that inflates to less, or more, than the image.
  EXPECT_FALSE(Decode(MakePng(values, width, height, 16, {2}, 1 << 20, "", height + 1), &out));
  EXPECT_FALSE(Decode(MakePng(values, width, height, 16, {2}, 1 << 20, "", height - 1), &out));
  // A header promising far more than its image data can inflate to.
  EXPECT_FALSE(Decode(MakePng(values, width, height, 16, {2}, 1 << 20, "", 60000), &out));
  // Truncated.
  EXPECT_FALSE(Decode(good.substr(0, good.size() - 20), &out));
  // Colour.
  const cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  std::vector<uint8_t> colour_png;
  ASSERT_TRUE(cv::imencode(".png", colour, colour_png));
  EXPECT_FALSE(DecodeGrayPng(colour_png.data(), colour_png.size(), &out));
  EXPECT_EQ(out.width, 3) << "a refused file leaves the output alone";
}

TEST(PngGrayTest, RejectsUnknownFilterType) {
  const int width = 8, height = 2;
  const std::vector<uint16_t> values(width * height, 9);
  InstanceMask out;
  EXPECT_TRUE(Decode(MakePng(values, width, height, 8, {4}, 1 << 20), &out));
  EXPECT_FALSE(Decode(MakePng(values, width, height, 8, {5}, 1 << 20), &out));
}

TEST(PngGrayTest, ReadInstanceMaskUsesTheFastPathAndReusesTheBuffer) {
  const fs::path dir = fs::temp_directory_path() / ("dnd_png_gray_" + std::to_string(getpid()));
  CreateDirectories(dir);
  InstanceMask mask(120, 90, 1);
  for (size_t i = 0; i < mask.data.size(); ++i) {
    mask.data[i] = static_cast<uint16_t>((i / 50) % 3 == 0 ? 0 : 1 + (i / 1000) % 700);
  }
  WriteInstanceMask(dir / "a.png", mask);
  const int64_t before = GrayPngFastDecodes();
  InstanceMask read;
  ReadInstanceMaskInto(dir / "a.png", &read);
  EXPECT_EQ(GrayPngFastDecodes(), before + 1) << "OpenCV's 16-bit PNG took the fast path";
  EXPECT_EQ(read.data, mask.data);
  const uint16_t* buffer = read.data.data();
  ReadInstanceMaskInto(dir / "a.png", &read);
  EXPECT_EQ(read.data.data(), buffer) << "the second read reuses the buffer";
  EXPECT_EQ(read.data, mask.data);
  // 8-bit masks are widened as before.
  const cv::Mat eight(5, 6, CV_8UC1, cv::Scalar(4));
  ASSERT_TRUE(cv::imwrite((dir / "b.png").string(), eight));
  EXPECT_EQ(ReadInstanceMask(dir / "b.png").data, std::vector<uint16_t>(30, 4));
  // Files it refuses keep their errors.
  const cv::Mat colour(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  ASSERT_TRUE(cv::imwrite((dir / "c.png").string(), colour));
  EXPECT_THROW(ReadInstanceMask(dir / "c.png"), Error);
  std::string bytes = ReadFileToString(dir / "a.png");
  bytes[50] ^= 0x7f;  // inside the image data: the CRC no longer matches
  WriteFileAtomic(dir / "d.png", bytes);
  EXPECT_THROW(ReadInstanceMask(dir / "d.png"), Error);
  WriteFileAtomic(dir / "e.png", bytes.substr(0, bytes.size() - 1));
  EXPECT_THROW(ReadInstanceMask(dir / "e.png"), Error);
  EXPECT_THROW(ReadInstanceMask(dir / "missing.png"), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dnd
