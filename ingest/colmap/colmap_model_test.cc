#include "ingest/colmap/colmap_model.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "util/error.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

const fs::path kModel = fs::path(DND_SHARED_DATA_DIR) / "kapture/maupertuis/colmap/reconstruction";

fs::path TempDir(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / ("colmap_model_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void ExpectSameModel(const ColmapModel& a, const ColmapModel& b) {
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (const auto& [id, camera] : a.cameras) EXPECT_TRUE(camera == b.cameras.at(id));
  ASSERT_EQ(a.images.size(), b.images.size());
  for (const auto& [id, image] : a.images) {
    const ColmapImage& other = b.images.at(id);
    EXPECT_EQ(image.name, other.name);
    EXPECT_EQ(image.camera_id, other.camera_id);
    // Readers renormalise quaternions, which may move the last bit.
    EXPECT_LT((image.cam_from_world.rotation.coeffs() - other.cam_from_world.rotation.coeffs())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-15);
    EXPECT_EQ(image.cam_from_world.translation, other.cam_from_world.translation);
    ASSERT_EQ(image.points2d.size(), other.points2d.size());
    for (size_t i = 0; i < image.points2d.size(); ++i) {
      EXPECT_EQ(image.points2d[i].xy, other.points2d[i].xy);
      EXPECT_EQ(image.points2d[i].point3d_id, other.points2d[i].point3d_id);
    }
  }
  ASSERT_EQ(a.points3d.size(), b.points3d.size());
  for (const auto& [id, point] : a.points3d) {
    const ColmapPoint3D& other = b.points3d.at(id);
    EXPECT_EQ(point.xyz, other.xyz);
    EXPECT_EQ(point.rgb, other.rgb);
    EXPECT_EQ(point.error, other.error);
    ASSERT_EQ(point.track.size(), other.track.size());
    for (size_t i = 0; i < point.track.size(); ++i) {
      EXPECT_EQ(point.track[i].image_id, other.track[i].image_id);
      EXPECT_EQ(point.track[i].point2d_idx, other.track[i].point2d_idx);
    }
  }
}

TEST(ColmapModel, ReadsMaupertuisAndRecomputesReprojectionError) {
  if (!fs::exists(kModel)) GTEST_SKIP() << "fixture missing: " << kModel;
  const ColmapModel model = ReadColmapModel(kModel);
  EXPECT_EQ(model.cameras.size(), 1u);
  EXPECT_EQ(model.cameras.at(1).model, CameraModelId::kSimplePinhole);
  EXPECT_DOUBLE_EQ(model.cameras.at(1).params[0], 1847.53);
  EXPECT_EQ(model.images.size(), 4u);
  EXPECT_EQ(model.points3d.size(), 1039u);
  EXPECT_EQ(model.NumObservations(), 3355);
  ASSERT_NE(model.FindImageByName("03.jpg"), nullptr);
  EXPECT_EQ(model.FindImageByName("03.jpg")->image_id, 4);
  const ReprojectionStats stats = ComputeReprojectionStats(model);
  EXPECT_EQ(stats.num_observations, 3355);
  std::printf(
      "maupertuis reprojection: per-observation mean %.6f px, ERROR column mean %.6f px, "
      "recomputed per-point mean %.6f px\n",
      stats.mean_per_observation_px, stats.mean_error_column_px, stats.mean_per_point_px);
  // We compare the per-observation mean (about 0.347 px) with our own recomputation, and the
  // mean of COLMAP's ERROR column (about 0.343 px) with its per-point counterpart.
  EXPECT_NEAR(stats.mean_per_observation_px, 0.347, 0.003);
  EXPECT_NEAR(stats.mean_error_column_px, 0.343, 0.001);
  EXPECT_NEAR(stats.mean_per_point_px, stats.mean_error_column_px, 0.003);
}

TEST(ColmapModel, TextAndBinaryRoundTripsAreExact) {
  if (!fs::exists(kModel)) GTEST_SKIP() << "fixture missing: " << kModel;
  const ColmapModel model = ReadColmapModelText(kModel);
  const fs::path text_dir = TempDir("text");
  WriteColmapModelText(model, text_dir);
  const ColmapModel from_text = ReadColmapModelText(text_dir);
  ExpectSameModel(model, from_text);
  const fs::path binary_dir = TempDir("binary");
  WriteColmapModelBinary(from_text, binary_dir);
  const ColmapModel from_binary = ReadColmapModel(binary_dir);
  ExpectSameModel(model, from_binary);
  EXPECT_EQ(from_binary.NumObservations(), 3355);
  // Binary -> text -> binary gives the same bytes.
  const fs::path binary_dir2 = TempDir("binary2");
  const fs::path text_dir2 = TempDir("text2");
  WriteColmapModelText(from_binary, text_dir2);
  WriteColmapModelBinary(ReadColmapModelText(text_dir2), binary_dir2);
  EXPECT_EQ(ColmapModelHash(binary_dir), ColmapModelHash(binary_dir2));
}

TEST(ColmapModel, MalformedFilesGiveClearErrors) {
  const fs::path dir = TempDir("bad");
  std::ofstream(dir / "cameras.txt") << "# c\n1 PINHOLE 64 48 50 50 32 24\n";
  std::ofstream(dir / "images.txt") << "# i\n1 1 0 0 0 0 0 0 1 a.png\n10 20 5\n";
  std::ofstream(dir / "points3D.txt") << "";
  try {
    ReadColmapModel(dir);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    // Point 5 does not exist.
    EXPECT_NE(std::string(error.what()).find("unknown 3D point 5"), std::string::npos)
        << error.what();
  }
  std::ofstream(dir / "images.txt") << "# i\n1 1 0 0 0 0 0 0 1\n\n";
  try {
    ReadColmapModel(dir);
    FAIL() << "expected an error";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("images.txt:2"), std::string::npos) << error.what();
  }
  // Truncated binary.
  const fs::path bin = TempDir("truncated");
  ColmapModel model;
  model.cameras[1] = Camera::Pinhole(64, 48, 50, 50, 32, 24);
  WriteColmapModelBinary(model, bin);
  fs::resize_file(bin / "cameras.bin", 20);
  EXPECT_THROW(ReadColmapModelBinary(bin), Error);
}

}  // namespace
}  // namespace dnd
