#include "util/npy.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

fs::path TempDir() {
  const fs::path dir =
      fs::temp_directory_path() /
      ("dnd_npy_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::create_directories(dir);
  return dir;
}

TEST(Npy, RoundTripsEveryDtypeAndShape) {
  const fs::path dir = TempDir();
  for (NpyDtype dtype : {NpyDtype::kUint8, NpyDtype::kUint16, NpyDtype::kInt32, NpyDtype::kInt64,
                         NpyDtype::kFloat16, NpyDtype::kFloat32, NpyDtype::kFloat64}) {
    for (const std::vector<int64_t>& shape :
         std::vector<std::vector<int64_t>>{{7}, {3, 5}, {2, 3, 4}, {0, 4}}) {
      NpyArray array = MakeNpyArray(dtype, shape);
      for (size_t i = 0; i < array.data.size(); ++i)
        array.data[i] = static_cast<uint8_t>(i * 37 + 1);
      const fs::path path = dir / ("a_" + NpyDtypeDescr(dtype).substr(1) + ".npy");
      WriteNpy(path, array);
      const NpyArray back = ReadNpy(path);
      EXPECT_EQ(back.dtype, dtype);
      EXPECT_EQ(back.shape, shape);
      EXPECT_EQ(back.data, array.data);
    }
  }
  fs::remove_all(dir);
}

TEST(Npy, HeaderIsAlignedAndNumpyCompatible) {
  NpyArray array = MakeNpyArray(NpyDtype::kFloat32, {2, 3});
  const std::string bytes = SerializeNpy(array);
  EXPECT_EQ(bytes.substr(0, 6), "\x93NUMPY");
  EXPECT_EQ((bytes.size() - 24) % 64, 0u);  // header padded to 64; 24 data bytes
  EXPECT_NE(bytes.find("'shape': (2, 3), }"), std::string::npos);
  const std::string one_d = SerializeNpy(MakeNpyArray(NpyDtype::kUint8, {4}));
  EXPECT_NE(one_d.find("'shape': (4,), }"), std::string::npos);
}

TEST(Npy, ReadsNumpyHeaderVariants) {
  // Header as numpy writes it, with a version 2.0 length field.
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (2,), }";
  header.append(64 - (12 + header.size() + 1) % 64, ' ');
  header += '\n';
  std::string bytes = "\x93NUMPY";
  bytes += static_cast<char>(2);
  bytes += static_cast<char>(0);
  const uint32_t len = static_cast<uint32_t>(header.size());
  bytes.append(reinterpret_cast<const char*>(&len), 4);
  bytes += header;
  const float values[2] = {1.5f, -2.0f};
  bytes.append(reinterpret_cast<const char*>(values), 8);
  const NpyArray array = ParseNpy(bytes, "v2.npy");
  ASSERT_EQ(array.shape, std::vector<int64_t>{2});
  EXPECT_FLOAT_EQ(array.As<float>()[1], -2.0f);
}

TEST(Npy, BadFilesGiveErrorsNamingTheFile) {
  const fs::path dir = TempDir();
  NpyArray array = MakeNpyArray(NpyDtype::kFloat32, {4, 4});
  const std::string bytes = SerializeNpy(array);
  const fs::path truncated = dir / "truncated.npy";
  WriteFileAtomic(truncated, bytes.substr(0, bytes.size() - 5));
  const fs::path empty = dir / "empty.npy";
  WriteFileAtomic(empty, "");
  const fs::path trailing = dir / "trailing.npy";
  WriteFileAtomic(trailing, bytes + "xx");
  const fs::path fortran = dir / "fortran.npy";
  std::string f = bytes;
  f.replace(f.find("False"), 5, "True ");
  WriteFileAtomic(fortran, f);
  for (const fs::path& path : {truncated, empty, trailing, fortran, dir / "missing.npy"}) {
    try {
      ReadNpy(path);
      ADD_FAILURE() << path << " was accepted";
    } catch (const Error& error) {
      EXPECT_NE(std::string(error.what()).find(path.string()), std::string::npos) << error.what();
    }
  }
  fs::remove_all(dir);
}

TEST(Npy, HalfConversionRoundTripsAndRounds) {
  for (float value :
       {0.0f, 1.0f, -2.5f, 65504.0f, 6.103515625e-05f, 5.9604645e-08f, 1234.0f, 0.333251953125f}) {
    EXPECT_EQ(HalfToFloat(FloatToHalf(value)), value) << value;
  }
  EXPECT_EQ(FloatToHalf(1.0f), 0x3C00);
  EXPECT_EQ(FloatToHalf(-2.0f), 0xC000);
  EXPECT_TRUE(std::isinf(HalfToFloat(FloatToHalf(1e6f))));
  EXPECT_TRUE(std::isnan(HalfToFloat(FloatToHalf(NAN))));
  // 1 + 2^-11 is halfway between 1 and the next half; ties go to even (1.0).
  EXPECT_EQ(FloatToHalf(1.0f + 1.0f / 2048), 0x3C00);
  EXPECT_EQ(FloatToHalf(1.0f + 3.0f / 2048), 0x3C02);
  // Every half value converts back exactly.
  for (uint32_t h = 0; h < 0x7C00; ++h) {
    ASSERT_EQ(FloatToHalf(HalfToFloat(static_cast<uint16_t>(h))), h);
  }
}

}  // namespace
}  // namespace dnd
