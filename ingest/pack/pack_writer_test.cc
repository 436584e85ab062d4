#include "ingest/pack/pack_writer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

#include "core/image.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "model/pack_format.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/npy.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// A 5-frame sequence of 80x60 images: f0, f1, f2 train, f3 test, f4 context of test. The camera
// moves 0.1 m along x per frame over a textured scene that shifts 2 px per frame; every frame
// lists a gt file that does not exist (the packer must never open it).
fs::path MakeSplit(const std::string& name) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "ingest_pack_writer_test" / name;
  fs::remove_all(dir);
  fs::create_directories(dir / "rgb");
  fs::create_directories(dir / "sparse");
  fs::create_directories(dir / "mask");
  SplitInfo info;
  info.dataset = "pack_test";
  info.world_up = Eigen::Vector3d(0, -1, 0);
  info.sparse_source = "uniform";
  info.mask_kind = "instance";
  info.mask_source = "oracle";
  info.pose_source = "known";
  info.max_neighbor_dt_ns = 150'000'000;
  info.encodings["sparse"] = DefaultDepthEncoding();
  std::vector<FrameRecord> frames;
  for (int i = 0; i < 5; ++i) {
    FrameRecord f;
    f.id = "f" + std::to_string(i);
    f.sensor_id = "cam";
    f.sequence = "seq";
    f.index = i;
    f.timestamp_ns = i * 100'000'000LL;
    f.partition = i < 3 ? Partition::kTrain : (i == 3 ? Partition::kTest : Partition::kContext);
    if (i == 4) f.context_of = Partition::kTest;
    f.camera = Camera::Pinhole(80, 60, 70, 72, 40, 30);
    f.cam_from_world = Rigid3d::FromWxyz(1, 0, 0, 0, -0.1 * i, 0, 0);
    f.rgb = "rgb/" + f.id + ".png";
    f.sparse = "sparse/" + f.id + ".tiff";
    f.mask = "mask/" + f.id + ".png";
    f.gt = "gt/" + f.id + ".tiff";  // never written
    RgbImage rgb(80, 60, 3);
    for (int y = 0; y < 60; ++y) {
      for (int x = 0; x < 80; ++x) {
        const double u = x + 2.0 * i;
        rgb.at(x, y, 0) = static_cast<uint8_t>(128 + 90 * std::sin(u * 0.35) * std::cos(y * 0.3));
        rgb.at(x, y, 1) = static_cast<uint8_t>(128 + 70 * std::sin(u * 0.21 + y * 0.17));
        rgb.at(x, y, 2) = static_cast<uint8_t>(128 + 50 * std::cos(y * 0.4));
      }
    }
    WriteRgb(dir / f.rgb, rgb);
    DepthMap sparse(80, 60, 1, 0.0f);
    sparse.at(2, 20) = 2.5f;   // -> pixel (2, 21) of a 64x64 pack, 0.5 px from its centre
    sparse.at(3, 20) = 3.5f;   // also (2, 21), 0.3 px from its centre: it wins, never averaged
    sparse.at(79, 59) = 4.0f;  // -> (63, 63)
    sparse.at(40, 30) = 5.0f;  // -> (32, 32)
    WriteDepth(dir / f.sparse, sparse, DefaultDepthEncoding());
    InstanceMask mask(80, 60, 1, 0);
    for (int y = 10; y < 30; ++y) {
      for (int x = 20; x < 30; ++x) mask.at(x, y) = 300;
      for (int x = 50; x < 60; ++x) mask.at(x, y) = 7;
    }
    WriteInstanceMask(dir / f.mask, mask);
    frames.push_back(f);
  }
  WriteSplit(dir, info, frames);
  return dir;
}

class PackWriterTest : public ::testing::Test {
 protected:
  void SetUp() override { Progress::SetQuiet(true); }
};

TEST_F(PackWriterTest, WritesATrainingPackInTheDocumentedFormat) {
  const fs::path split = MakeSplit("train");
  PackOptions o;
  o.split_dir = split.string();
  o.out_dir = (split.parent_path() / "train_pack").string();
  o.width = 64;
  o.height = 64;
  o.frames_per_shard = 2;
  // The split lists gt files that do not exist: packing must not need (or open) them.
  ASSERT_FALSE(fs::exists(split / "gt"));
  const PackSummary s = WritePack(o);
  EXPECT_EQ(s.centres, 3);
  EXPECT_EQ(s.context_frames, 0);
  EXPECT_EQ(s.neighbours_used, 4);          // f0 ->f1, f1 -> f0 f2, f2 -> f1
  EXPECT_EQ(s.neighbours_refused_test, 1);  // f2 -> f3 (test)
  EXPECT_EQ(s.sparse_points_merged, 3);

  const fs::path pack(o.out_dir);
  const nlohmann::json m = nlohmann::json::parse(ReadFileToString(pack / kPackManifestFileName));
  EXPECT_EQ(m["format"], "dnd_pack");
  EXPECT_EQ(m["partition"], "train");
  EXPECT_EQ(m["frame_ids"], nlohmann::json({"f0", "f1", "f2"}));
  EXPECT_EQ(m["split_sha256"], SplitHash(split));
  EXPECT_EQ(m["flow_method"], "dis_medium");
  EXPECT_EQ(m["world_up"], nlohmann::json({0.0, -1.0, 0.0}));
  for (const auto& entry : fs::directory_iterator(pack)) {
    EXPECT_NE(entry.path().filename().string().rfind("gt", 0), 0u) << entry.path();
  }

  const NpyArray neighbors = ReadNpy(pack / "neighbors.npy");
  ASSERT_EQ(neighbors.shape, (std::vector<int64_t>{3, 2}));
  EXPECT_EQ(std::vector<int32_t>(neighbors.As<int32_t>(), neighbors.As<int32_t>() + 6),
            (std::vector<int32_t>{-1, 1, 0, 2, 1, -1}));
  const NpyArray poses = ReadNpy(pack / "tp_from_t.npy");
  const double* pose = poses.As<double>();
  EXPECT_NEAR(pose[(1 * 2 + 0) * 16 + 3], 0.1, 1e-12);   // f1 -> f0
  EXPECT_NEAR(pose[(1 * 2 + 1) * 16 + 3], -0.1, 1e-12);  // f1 -> f2
  EXPECT_NEAR(pose[(1 * 2 + 1) * 16 + 0], 1.0, 1e-12);
  const NpyArray k = ReadNpy(pack / "intrinsics.npy");
  EXPECT_NEAR(k.As<double>()[0], 56.0, 1e-9);
  EXPECT_NEAR(k.As<double>()[1], 76.8, 1e-9);
  EXPECT_NEAR(k.As<double>()[2], 32.0, 1e-9);
  EXPECT_NEAR(k.As<double>()[3], 32.0, 1e-9);
  const NpyArray up = ReadNpy(pack / "cam_up.npy");
  EXPECT_EQ(up.As<double>()[1], -1.0);
  const NpyArray size = ReadNpy(pack / "source_size.npy");
  EXPECT_EQ(size.As<int32_t>()[0], 80);
  EXPECT_EQ(size.As<int32_t>()[1], 60);

  // Shard 0 holds f0, f1; shard 1 holds f2.
  const NpyArray offsets = ReadNpy(pack / PackShardFileName("sparse_offsets", 0));
  EXPECT_EQ(std::vector<int64_t>(offsets.As<int64_t>(), offsets.As<int64_t>() + 3),
            (std::vector<int64_t>{0, 3, 6}));
  const NpyArray points = ReadNpy(pack / PackShardFileName("sparse_points", 0));
  ASSERT_EQ(points.shape, (std::vector<int64_t>{6, 3}));
  const float* p = points.As<float>();
  EXPECT_EQ(std::vector<float>(p, p + 9),
            (std::vector<float>{2, 21, 3.5f, 32, 32, 5.0f, 63, 63, 4.0f}));
  EXPECT_EQ(ReadNpy(pack / PackShardFileName("rgb", 1)).shape,
            (std::vector<int64_t>{1, 64, 64, 3}));
  const NpyArray mask = ReadNpy(pack / PackShardFileName("mask", 0));
  EXPECT_EQ(mask.As<uint8_t>()[16 * 64 + 20], 2);  // id 300
  EXPECT_EQ(mask.As<uint8_t>()[16 * 64 + 44], 1);  // id 7
  EXPECT_EQ(mask.As<uint8_t>()[50 * 64 + 5], 0);

  // DIS flow of f1: the scene moves 2 source pixels (1.6 pack pixels) left per frame.
  const NpyArray flow = ReadNpy(pack / PackShardFileName("flow", 0));
  ASSERT_EQ(flow.shape, (std::vector<int64_t>{2, 2, 64, 64, 2}));
  auto median_dx = [&](int frame, int side) {
    std::vector<float> dx;
    const uint16_t* f = flow.As<uint16_t>() + (frame * 2 + side) * 64 * 64 * 2;
    for (int y = 8; y < 56; ++y) {
      for (int x = 8; x < 56; ++x) dx.push_back(HalfToFloat(f[(y * 64 + x) * 2]));
    }
    std::nth_element(dx.begin(), dx.begin() + dx.size() / 2, dx.end());
    return dx[dx.size() / 2];
  };
  EXPECT_NEAR(median_dx(1, 1), -1.6, 0.4);  // to f2
  EXPECT_NEAR(median_dx(1, 0), 1.6, 0.4);   // to f0
  EXPECT_EQ(median_dx(0, 0), 0.0f);         // f0 has no previous frame
}

TEST_F(PackWriterTest, WritesATestPackWithoutNeighbours) {
  const fs::path split = MakeSplit("test");
  PackOptions o;
  o.split_dir = split.string();
  o.out_dir = (split.parent_path() / "test_pack").string();
  o.width = 64;
  o.height = 64;
  o.partition = "test";
  const PackSummary s = WritePack(o);
  EXPECT_EQ(s.centres, 1);
  const fs::path pack(o.out_dir);
  const nlohmann::json m = nlohmann::json::parse(ReadFileToString(pack / kPackManifestFileName));
  EXPECT_EQ(m["frame_ids"], nlohmann::json({"f3"}));
  EXPECT_EQ(m["flow_method"], "none");
  const NpyArray neighbors = ReadNpy(pack / "neighbors.npy");
  EXPECT_EQ(neighbors.As<int32_t>()[0], -1);
  EXPECT_EQ(neighbors.As<int32_t>()[1], -1);
}

TEST_F(PackWriterTest, MaxFramesKeepsEvenlySpacedCentres) {
  const fs::path split = MakeSplit("max_frames");
  PackOptions o;
  o.split_dir = split.string();
  o.out_dir = (split.parent_path() / "max_pack").string();
  o.width = 64;
  o.height = 64;
  o.max_frames = 2;
  o.flow = false;
  WritePack(o);
  const nlohmann::json m =
      nlohmann::json::parse(ReadFileToString(fs::path(o.out_dir) / kPackManifestFileName));
  // Centres f0 and f1 (indices 0 and 3/2 of 3); f1's neighbour f2 comes in as context.
  EXPECT_EQ(m["frame_ids"], nlohmann::json({"f0", "f1", "f2"}));
  EXPECT_EQ(m["centre_count"], 2);
  EXPECT_EQ(m["flow_method"], "none");
}

TEST_F(PackWriterTest, BadInputLeavesNoPack) {
  const fs::path split = MakeSplit("bad");
  fs::remove(split / "rgb" / "f2.png");
  PackOptions o;
  o.split_dir = split.string();
  o.out_dir = (split.parent_path() / "bad_pack").string();
  o.width = 64;
  o.height = 64;
  EXPECT_THROW(WritePack(o), Error);
  EXPECT_FALSE(fs::exists(o.out_dir));
  for (const auto& entry : fs::directory_iterator(split.parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find("bad_pack"), std::string::npos) << entry.path();
  }
  o.width = 100;
  EXPECT_THROW(WritePack(o), Error);
}

}  // namespace
}  // namespace dnd
