#include "ingest/sparsify/model_sparsify.h"

#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/colmap/colmap_model.h"
#include "ingest/localize/localized_poses.h"
#include "ingest/sparsify/pose_noise.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

constexpr int kWidth = 64, kHeight = 48;
constexpr double kFocal = 50, kCx = 32, kCy = 24;

Rigid3d ShiftedPose(double x) {
  Rigid3d pose;
  pose.translation = Eigen::Vector3d(-x, 0, 0);  // centre at (x, 0, 0), looking down +z
  return pose;
}

// Three map frames t0..t2 (in the COLMAP model, observing a grid of points on the plane z = 5)
// and two query frames q0, q1 that are not in the model.
class ModelSparsifyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    Progress::SetQuiet(true);
    dir_ = fs::path(DND_BINARY_DIR) / "test_tmp" / "model_sparsify_test";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    const Camera camera = Camera::Pinhole(kWidth, kHeight, kFocal, kFocal, kCx, kCy);
    ColmapModel model;
    model.cameras[1] = camera;
    for (int i = 0; i < 7; ++i) {
      for (int j = 0; j < 5; ++j) {
        ColmapPoint3D point;
        point.point3d_id = i * 5 + j + 1;
        point.xyz = Eigen::Vector3d(-1.5 + 0.5 * i, -1.0 + 0.5 * j, 5.0);
        model.points3d[point.point3d_id] = point;
      }
    }
    std::vector<FrameRecord> frames;
    const std::vector<std::pair<std::string, double>> layout = {
        {"t0", -0.1}, {"t1", 0.0}, {"t2", 0.1}, {"q0", 0.05}, {"q1", -0.05}};
    for (size_t f = 0; f < layout.size(); ++f) {
      FrameRecord frame;
      frame.id = layout[f].first;
      frame.sequence = "s";
      frame.index = static_cast<int64_t>(f);
      frame.partition = frame.id[0] == 'q' ? Partition::kTest : Partition::kTrain;
      frame.camera = camera;
      frame.cam_from_world = ShiftedPose(layout[f].second);
      frame.rgb = "rgb/" + frame.id + ".png";
      WriteRgb(dir_ / frame.rgb, RgbImage(kWidth, kHeight, 3, 100));
      frames.push_back(frame);
      if (frame.partition != Partition::kTrain) continue;
      ColmapImage image;
      image.image_id = static_cast<int64_t>(f + 1);
      image.camera_id = 1;
      image.name = frame.id + ".png";
      image.cam_from_world = *frame.cam_from_world;
      for (auto& [id, point] : model.points3d) {
        ColmapPoint2D p;
        const Eigen::Vector3d x = image.cam_from_world * point.xyz;
        p.xy = Eigen::Vector2d(kFocal * x.x() / x.z() + kCx, kFocal * x.y() / x.z() + kCy);
        p.point3d_id = id;
        point.track.push_back({image.image_id, static_cast<int64_t>(image.points2d.size())});
        image.points2d.push_back(p);
      }
      model.images[image.image_id] = image;
    }
    WriteColmapModelBinary(model, dir_ / "colmap" / "sparse");
    SplitInfo info;
    info.dataset = "test";
    info.sparse_source = "sfm";
    info.pose_source = "known";
    info.model =
        ModelReference{"colmap/sparse", ColmapModelHash(dir_ / "colmap" / "sparse"), "sfm"};
    WriteSplit(dir_, info, frames);
  }

  ModelVariantOptions Options(const std::string& name) const {
    ModelVariantOptions options;
    options.variant = name;
    options.splat_radius_px = 0;
    options.filter.min_track_length = 1;
    options.filter.min_triangulation_angle_deg = 0;
    return options;
  }

  DepthMap Read(const std::string& variant, const std::string& id) const {
    const Split split = ReadSplit(dir_);
    const FrameRecord& frame = split.frames[split.FindFrame(id)];
    return ReadDepth(split.Resolve(frame.sparse_variants.at(variant)), DepthEncoding(), kWidth,
                     kHeight);
  }

  fs::path dir_;
};

TEST_F(ModelSparsifyTest, KnownPoseProjectsTheMapPointsAtTheirPixels) {
  const ModelVariantSummary summary = AddModelSparseVariant(dir_, Options("known_pose_same_map"));
  EXPECT_EQ(summary.frames_considered, 2);
  EXPECT_EQ(summary.frames_written, 2);
  EXPECT_EQ(summary.frames_with_nearest_support, 2);
  const DepthMap depth = Read("known_pose_same_map", "q0");
  int64_t valid = 0;
  for (const float d : depth.data) valid += d > 0 ? 1 : 0;
  EXPECT_EQ(valid, 35);
  // Point (0.5, 0.5, 5) seen from centre (0.05, 0, 0): u = 50 * 0.45 / 5 + 32 = 36.5.
  EXPECT_FLOAT_EQ(depth.at(36, 29), 5.0f);
  const Split split = ReadSplit(dir_);
  const SparseVariant& variant = split.info.sparse_variants.at("known_pose_same_map");
  EXPECT_EQ(variant.pose_source, "known");
  EXPECT_EQ(variant.source, "sfm");
  EXPECT_TRUE(split.frames[split.FindFrame("t0")].sparse_variants.empty());
}

TEST_F(ModelSparsifyTest, ZeroDegreeRotationEqualsTheKnownPose) {
  AddModelSparseVariant(dir_, Options("known"));
  ModelVariantOptions rotated = Options("rot0");
  rotated.rotate_deg = 0;
  rotated.seed = 7;
  AddModelSparseVariant(dir_, rotated);
  for (const std::string id : {"q0", "q1"})
    EXPECT_EQ(Read("known", id).data, Read("rot0", id).data);
}

TEST_F(ModelSparsifyTest, RotatedPoseMovesTheProjectionsAsTheNoisePoseSays) {
  ModelVariantOptions rotated = Options("rot5");
  rotated.rotate_deg = 5;
  rotated.seed = 3;
  AddModelSparseVariant(dir_, rotated);
  const Split split = ReadSplit(dir_);
  EXPECT_EQ(split.info.sparse_variants.at("rot5").pose_source, "known_rotated");
  EXPECT_DOUBLE_EQ(split.info.sparse_variants.at("rot5").pose_rotation_deg, 5.0);
  const Rigid3d known = *split.frames[split.FindFrame("q0")].cam_from_world;
  const Rigid3d noisy = OrientationNoisePose(known, 5.0, 3, "q0");
  const DepthMap depth = Read("rot5", "q0");
  DepthMap expected(kWidth, kHeight, 1, 0.0f);
  for (int i = 0; i < 7; ++i) {
    for (int j = 0; j < 5; ++j) {
      const Eigen::Vector3d x = noisy * Eigen::Vector3d(-1.5 + 0.5 * i, -1.0 + 0.5 * j, 5.0);
      const double u = kFocal * x.x() / x.z() + kCx, v = kFocal * x.y() / x.z() + kCy;
      if (u < 0 || v < 0 || u >= kWidth || v >= kHeight) continue;
      expected.at(static_cast<int>(u), static_cast<int>(v)) = static_cast<float>(x.z());
    }
  }
  EXPECT_EQ(depth.data, expected.data);
  EXPECT_NE(depth.data, Read("rot5", "q1").data);
}

TEST_F(ModelSparsifyTest, LocalizedPosesSkipAndCountFailedQueries) {
  std::vector<LocalizedPose> poses(2);
  poses[0].id = "q0";
  poses[0].cam_from_world = ShiftedPose(0.15);
  poses[0].retrieved = {"t2"};
  poses[1].id = "q1";
  poses[1].retrieved = {"t0"};
  WriteLocalizedPoses(dir_ / "poses.jsonl", poses);
  ModelVariantOptions options = Options("localized");
  options.poses = dir_ / "poses.jsonl";
  const ModelVariantSummary summary = AddModelSparseVariant(dir_, options);
  EXPECT_EQ(summary.frames_written, 1);
  EXPECT_EQ(summary.frames_failed, 1);
  EXPECT_EQ(summary.frames_with_retrieved_support, 1);
  const Split split = ReadSplit(dir_);
  EXPECT_EQ(split.info.sparse_variants.at("localized").pose_source, "localized");
  EXPECT_EQ(split.info.sparse_variants.at("localized").source, "localized_sfm");
  EXPECT_EQ(split.frames[split.FindFrame("q1")].sparse_variants.count("localized"), 0u);
  // Projected with the localized centre (0.15, 0, 0): point (0.5, 0.5, 5) at u = 35.5.
  EXPECT_FLOAT_EQ(Read("localized", "q0").at(35, 29), 5.0f);
}

TEST_F(ModelSparsifyTest, BadOptionsAndPosesFailWithOneLine) {
  ModelVariantOptions options = Options("bad");
  options.pose_source = "localized";
  EXPECT_THROW(AddModelSparseVariant(dir_, options), Error);
  options = Options("bad");
  options.rotate_deg = -1;
  EXPECT_THROW(AddModelSparseVariant(dir_, options), Error);
  WriteFileAtomic(dir_ / "bad.jsonl", "{\"id\": \"nope\", \"status\": \"failed\"}\n");
  options = Options("bad");
  options.poses = dir_ / "bad.jsonl";
  try {
    AddModelSparseVariant(dir_, options);
    FAIL() << "a pose of an unknown frame was accepted";
  } catch (const Error& error) {
    EXPECT_NE(std::string(error.what()).find("nope"), std::string::npos) << error.what();
  }
  EXPECT_EQ(ReadSplit(dir_).info.sparse_variants.count("bad"), 0u);
}

}  // namespace
}  // namespace dnd
