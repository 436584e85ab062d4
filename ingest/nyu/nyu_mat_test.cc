#include "ingest/nyu/nyu_mat.h"

#include <filesystem>
#include <set>

#include <gtest/gtest.h>
#include <hdf5.h>
#include <matio.h>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "ingest/nyu/nyu_ingest.h"
#include "util/error.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

constexpr int kN = 4, kW = 64, kH = 48;

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "nyu_mat_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

// Known values of each variable at frame i, column x, row y (channel c).
uint8_t ImageValue(int i, int c, int x, int y) {
  // Checkerboard texture (SIFT finds corners) plus an identifying offset.
  const int square = ((x / 8) + (y / 8)) % 2;
  return static_cast<uint8_t>(square * 180 + 20 + i * 10 + c * 3 + (x % 3));
}
float DepthValue(int i, int x, int y) { return 1.0f + 0.01f * x + 0.02f * y + 0.5f * i; }
float RawValue(int i, int x, int y) { return (x + y) % 3 == 0 ? 0.0f : DepthValue(i, x, y); }
uint16_t LabelValue(int x, int y, int person_label) {
  if (x >= 10 && x < 20 && y >= 10 && y < 30) return static_cast<uint16_t>(person_label);
  if (x >= 40 && x < 50) return 1;
  return 0;
}
uint8_t InstanceValue(int x, int y) {
  if (x >= 10 && x < 15) return 1;
  if (x >= 15 && x < 20) return 2;
  (void)y;
  return 1;
}

void WriteDataset(hid_t file, const char* name, hid_t type, const std::vector<hsize_t>& dims,
                  const void* data) {
  const hid_t space = H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr);
  const hid_t dataset = H5Dcreate2(file, name, type, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Dwrite(dataset, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data);
  H5Dclose(dataset);
  H5Sclose(space);
}

// Writes a small nyu_depth_v2_labeled.mat with the real (transposed) layout.
void WriteLabeledMat(const fs::path& path, const std::vector<std::string>& names,
                     bool with_depths = true) {
  const hid_t file = H5Fcreate(path.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  std::vector<uint8_t> images(static_cast<size_t>(kN) * 3 * kW * kH);
  std::vector<float> depths(static_cast<size_t>(kN) * kW * kH), raw(depths.size());
  std::vector<uint16_t> labels(depths.size());
  std::vector<uint8_t> instances(depths.size());
  int person = -1;
  for (size_t k = 0; k < names.size(); ++k) {
    if (names[k] == "person") person = static_cast<int>(k + 1);
  }
  for (int i = 0; i < kN; ++i) {
    for (int x = 0; x < kW; ++x) {
      for (int y = 0; y < kH; ++y) {
        for (int c = 0; c < 3; ++c) {
          images[((static_cast<size_t>(i) * 3 + c) * kW + x) * kH + y] = ImageValue(i, c, x, y);
        }
        const size_t p = (static_cast<size_t>(i) * kW + x) * kH + y;
        depths[p] = DepthValue(i, x, y);
        raw[p] = RawValue(i, x, y);
        labels[p] = LabelValue(x, y, person);
        instances[p] = InstanceValue(x, y);
      }
    }
  }
  WriteDataset(file, "images", H5T_NATIVE_UINT8, {kN, 3, kW, kH}, images.data());
  if (with_depths) WriteDataset(file, "depths", H5T_NATIVE_FLOAT, {kN, kW, kH}, depths.data());
  WriteDataset(file, "rawDepths", H5T_NATIVE_FLOAT, {kN, kW, kH}, raw.data());
  WriteDataset(file, "labels", H5T_NATIVE_UINT16, {kN, kW, kH}, labels.data());
  WriteDataset(file, "instances", H5T_NATIVE_UINT8, {kN, kW, kH}, instances.data());
  // names: a (1, C) array of references to MATLAB char arrays (uint16, (len, 1)) in #refs#.
  const hid_t refs_group = H5Gcreate2(file, "#refs#", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
  H5Gclose(refs_group);
  std::vector<hobj_ref_t> refs(names.size());
  for (size_t k = 0; k < names.size(); ++k) {
    const std::string target = "/#refs#/n" + std::to_string(k);
    std::vector<uint16_t> chars(names[k].begin(), names[k].end());
    WriteDataset(file, target.c_str(), H5T_NATIVE_UINT16, {chars.size(), 1}, chars.data());
    H5Rcreate(&refs[k], file, target.c_str(), H5R_OBJECT, -1);
  }
  WriteDataset(file, "names", H5T_STD_REF_OBJ, {1, names.size()}, refs.data());
  H5Fclose(file);
}

// Writes a MAT v5 (zlib-compressed) splits file with the given 1-based indices.
void WriteSplitsMat(const fs::path& path, const std::vector<double>& train,
                    const std::vector<double>& test, bool with_test = true) {
  mat_t* mat = Mat_CreateVer(path.string().c_str(), nullptr, MAT_FT_MAT5);
  ASSERT_NE(mat, nullptr);
  auto write = [&](const char* name, const std::vector<double>& values) {
    size_t dims[2] = {values.size(), 1};
    matvar_t* var = Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                  const_cast<double*>(values.data()), MAT_F_DONT_COPY_DATA);
    Mat_VarWrite(mat, var, MAT_COMPRESSION_ZLIB);
    Mat_VarFree(var);
  };
  write("trainNdxs", train);
  if (with_test) write("testNdxs", test);
  Mat_Close(mat);
}

TEST(NyuLabeledFile, ReadsTheTransposedLayoutAndFindsPersonByName) {
  const fs::path dir = TempDir("layout");
  WriteLabeledMat(dir / "labeled.mat", {"wall", "chair", "person", "floor"});
  const NyuLabeledFile file(dir / "labeled.mat");
  EXPECT_EQ(file.size(), kN);
  EXPECT_EQ(file.width(), kW);
  EXPECT_EQ(file.height(), kH);
  ASSERT_EQ(file.names().size(), 4u);
  EXPECT_EQ(file.names()[1], "chair");
  EXPECT_EQ(file.FindClass("person"), 3);
  EXPECT_EQ(file.FindClass("dog"), -1);
  const RgbImage image = file.ReadImage(2);
  const DepthMap depth = file.ReadDepth(2);
  const DepthMap raw = file.ReadRawDepth(2);
  for (int y = 0; y < kH; y += 7) {
    for (int x = 0; x < kW; x += 5) {
      for (int c = 0; c < 3; ++c) ASSERT_EQ(image.at(x, y, c), ImageValue(2, c, x, y));
      ASSERT_FLOAT_EQ(depth.at(x, y), DepthValue(2, x, y));
      ASSERT_FLOAT_EQ(raw.at(x, y), RawValue(2, x, y));
    }
  }
  const InstanceMask mask = file.ReadClassMask(1, file.FindClass("person"));
  EXPECT_EQ(mask.at(12, 15), 1);
  EXPECT_EQ(mask.at(17, 15), 2);
  EXPECT_EQ(mask.at(45, 15), 0) << "class 1 is not a person";
  EXPECT_EQ(mask.at(30, 30), 0);
  EXPECT_THROW(file.ReadImage(kN), Error);
}

TEST(NyuLabeledFile, RejectsFilesWithoutTheExpectedVariables) {
  const fs::path dir = TempDir("missing");
  WriteLabeledMat(dir / "no_depths.mat", {"person"}, /*with_depths=*/false);
  try {
    NyuLabeledFile file(dir / "no_depths.mat");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("'depths' not found"), std::string::npos)
        << error.what();
  }
  WriteSplitsMat(dir / "v5.mat", {1}, {2});
  try {
    NyuLabeledFile file(dir / "v5.mat");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("not a MATLAB v7.3"), std::string::npos)
        << error.what();
  }
  EXPECT_THROW(NyuLabeledFile(dir / "absent.mat"), Error);
}

TEST(ReadNyuSplits, ReadsTheRealOfficialSplit) {
  const fs::path path = fs::path(DND_SHARED_DATA_DIR) / "nyuv2" / "splits.mat";
  if (!fs::exists(path)) GTEST_SKIP() << "real NYU fixture absent: " << path;
  const NyuSplits splits = ReadNyuSplits(path);
  EXPECT_EQ(splits.train.size(), 795u);
  EXPECT_EQ(splits.test.size(), 654u);
  std::set<int64_t> all(splits.train.begin(), splits.train.end());
  all.insert(splits.test.begin(), splits.test.end());
  EXPECT_EQ(all.size(), 1449u) << "train and test are disjoint and cover the labelled set";
  EXPECT_EQ(*all.begin(), 0);
  EXPECT_EQ(*all.rbegin(), 1448);
}

TEST(ReadNyuSplits, ReadsWrittenMatV5AndRejectsMissingVariables) {
  const fs::path dir = TempDir("splits");
  WriteSplitsMat(dir / "splits.mat", {1, 3}, {2, 4});
  const NyuSplits splits = ReadNyuSplits(dir / "splits.mat");
  EXPECT_EQ(splits.train, (std::vector<int64_t>{0, 2}));
  EXPECT_EQ(splits.test, (std::vector<int64_t>{1, 3}));
  WriteSplitsMat(dir / "no_test.mat", {1}, {}, /*with_test=*/false);
  try {
    ReadNyuSplits(dir / "no_test.mat");
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("'testNdxs' not found"), std::string::npos)
        << error.what();
  }
  WriteSplitsMat(dir / "zero.mat", {0}, {1});
  EXPECT_THROW(ReadNyuSplits(dir / "zero.mat"), Error);
}

TEST(IngestNyuLabeled, WritesASplitWithOfficialPartitionsAndPersonMasks) {
  Progress::SetQuiet(true);
  const fs::path dir = TempDir("ingest");
  WriteLabeledMat(dir / "labeled.mat", {"wall", "person"});
  WriteSplitsMat(dir / "splits.mat", {1, 2}, {4});
  NyuLabeledIngestOptions options;
  options.mat_file = dir / "labeled.mat";
  options.out_dir = dir / "split";
  const NyuLabeledIngestSummary summary = IngestNyuLabeled(options);
  EXPECT_EQ(summary.frames_written, 3);
  EXPECT_EQ(summary.train, 2);
  EXPECT_EQ(summary.test, 1);
  EXPECT_EQ(summary.unlisted, 1);
  EXPECT_EQ(summary.person_label, 2);
  EXPECT_EQ(summary.frames_with_people, 3);
  const Split split = ReadSplit(options.out_dir);
  ASSERT_EQ(split.frames.size(), 3u);
  EXPECT_EQ(split.frames[2].id, "nyu_0004");
  EXPECT_EQ(split.frames[2].partition, Partition::kTest);
  EXPECT_FALSE(split.info.world_up.has_value());
  EXPECT_EQ(split.info.mask_kind, "instance");
  EXPECT_NE(split.frames[0].sequence, split.frames[1].sequence)
      << "labelled frames are not neighbours";
  EXPECT_EQ(split.frames[0].camera.width, kW);
  const FrameRecord& frame = split.frames[1];  // nyu_0002, index 1
  const DepthMap gt = ReadDepth(split.Resolve(frame.gt), DepthEncoding());
  EXPECT_FLOAT_EQ(gt.at(5, 7), DepthValue(1, 5, 7));
  const DepthMap sparse = ReadDepth(split.Resolve(frame.sparse), DepthEncoding());
  EXPECT_GT(CountValidDepth(sparse), 0);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      if (sparse.at(x, y) > 0) {
        ASSERT_FLOAT_EQ(sparse.at(x, y), RawValue(1, x, y)) << "sparse comes from rawDepths";
      }
    }
  }
  const InstanceMask mask = ReadInstanceMask(split.Resolve(frame.mask));
  EXPECT_EQ(mask.at(12, 15), 1);
  EXPECT_EQ(frame.stats.num_people, 2);
  const auto problems =
      ValidateSplit(options.out_dir, ValidationOptions::FromRequireList("gt,sparse,mask"));
  for (const auto& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
  // A split that lists a frame the file does not have.
  WriteSplitsMat(dir / "bad_splits.mat", {1, 9}, {2});
  options.splits_file = dir / "bad_splits.mat";
  options.out_dir = dir / "split2";
  EXPECT_THROW(IngestNyuLabeled(options), Error);
  EXPECT_FALSE(fs::exists(options.out_dir / "split.json"));
}

}  // namespace
}  // namespace dnd
