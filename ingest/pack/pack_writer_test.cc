#include "ingest/pack/pack_writer.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <filesystem>

#include "core/image.h"
#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "ingest/pack/flo_io.h"
#include "pack/pack_format.h"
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
  info.gt_valid_range_m = {0.2, 30.0};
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
  // The depth range of the data: split.json's gt_valid_range_m and the packed sparse depths,
  // 3.5, 5 and 4 m in each of the 3 frames (numpy's linear percentiles).
  EXPECT_EQ(m["depth_valid_range_m"], nlohmann::json({0.2, 30.0}));
  EXPECT_EQ(m["sparse_depth_m"]["count"], 9);
  EXPECT_DOUBLE_EQ(m["sparse_depth_m"]["p0"].get<double>(), 3.5);
  EXPECT_DOUBLE_EQ(m["sparse_depth_m"]["p5"].get<double>(), 3.5);
  EXPECT_DOUBLE_EQ(m["sparse_depth_m"]["p50"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(m["sparse_depth_m"]["p99"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(m["sparse_depth_m"]["p100"].get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(s.sparse_depth_m.p50, 4.0);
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

// An affine flow field u = a + b x + c y, v = d + e x + f y (pixel indices of the .flo).
struct AffineFlow {
  double a, b, c, d, e, f;

  FlowField Field(int width, int height) const {
    FlowField flow;
    flow.width = width;
    flow.height = height;
    for (int y = 0; y < height; ++y) {
      for (int x = 0; x < width; ++x) {
        flow.uv.push_back(static_cast<float>(a + b * x + c * y));
        flow.uv.push_back(static_cast<float>(d + e * x + f * y));
      }
    }
    return flow;
  }
};

// The flow of pack frame `frame`, side `side` (0: t-1, 1: t+1) at pack pixel (x, y), axis k.
float PackFlow(const NpyArray& flow, int frame, int side, int x, int y, int k) {
  const int64_t w = flow.shape[3];
  const int64_t h = flow.shape[2];
  return HalfToFloat(flow.As<uint16_t>()[(((frame * 2 + side) * h + y) * w + x) * 2 + k]);
}

TEST_F(PackWriterTest, ImportsFloFlowResizedAndScaledPerAxis) {
  const fs::path split = MakeSplit("flo");
  const fs::path flow_dir = split.parent_path() / "flo_flow";
  fs::remove_all(flow_dir);
  fs::create_directories(flow_dir);
  // f1 -> f2: affine at 128x192, shrunk 2x along x and 3x along y to the 64x64 pack.
  const AffineFlow affine{1.0, 0.05, -0.02, -2.0, 0.01, 0.03};
  WriteFlo(flow_dir / PackFloFileName("f1", "f2"), affine.Field(128, 192));
  // f1 -> f0 and f2 -> f1: constant at 40x30, enlarged to 64x64.
  WriteFlo(flow_dir / "f1_to_f0.flo", AffineFlow{3.0, 0, 0, -1.5, 0, 0}.Field(40, 30));
  WriteFlo(flow_dir / "f2_to_f1.flo", AffineFlow{-2.5, 0, 0, 0.75, 0, 0}.Field(40, 30));
  // f0 -> f1: constant at the pack size with one unknown (Middlebury 1e10) vector.
  FlowField with_unknown = AffineFlow{0.5, 0, 0, 0.25, 0, 0}.Field(64, 64);
  with_unknown.uv[2 * (10 * 64 + 20)] = 1e10f;
  WriteFlo(flow_dir / "f0_to_f1.flo", with_unknown);

  PackOptions o;
  o.split_dir = split.string();
  o.out_dir = (split.parent_path() / "flo_pack").string();
  o.width = 64;
  o.height = 64;
  o.flow_dir = flow_dir.string();
  const PackSummary s = WritePack(o);
  EXPECT_EQ(s.flo_files, 4);
  EXPECT_EQ(s.flo_unknown_vectors, 1);
  const fs::path pack(o.out_dir);
  const nlohmann::json m = nlohmann::json::parse(ReadFileToString(pack / kPackManifestFileName));
  EXPECT_EQ(m["flow_method"], "flo_import");
  const nlohmann::json provenance =
      nlohmann::json::parse(ReadFileToString(pack / "provenance.json"));
  EXPECT_NE(provenance.dump().find(flow_dir.string()), std::string::npos) << provenance.dump();

  const NpyArray flow = ReadNpy(pack / PackShardFileName("flow", 0));
  ASSERT_EQ(flow.shape, (std::vector<int64_t>{3, 2, 64, 64, 2}));
  // Area averaging over 2 x 3 blocks of an affine field is the field at the block centre
  // ((x + 0.5) * 2 - 0.5, (y + 0.5) * 3 - 0.5), and the vectors scale by 64/128 and 64/192.
  double max_error = 0;
  for (int y = 0; y < 64; ++y) {
    for (int x = 0; x < 64; ++x) {
      const double xs = (x + 0.5) * 2 - 0.5;
      const double ys = (y + 0.5) * 3 - 0.5;
      const double u = (affine.a + affine.b * xs + affine.c * ys) * 64.0 / 128.0;
      const double v = (affine.d + affine.e * xs + affine.f * ys) * 64.0 / 192.0;
      max_error = std::max(max_error, std::abs(PackFlow(flow, 1, 1, x, y, 0) - u));
      max_error = std::max(max_error, std::abs(PackFlow(flow, 1, 1, x, y, 1) - v));
    }
  }
  EXPECT_LT(max_error, 4e-3);  // float16 steps are 2^-9 between 1 and 2
  // Constants scale per axis: 3 * 64/40 = 4.8, -1.5 * 64/30 = -3.2; -2.5 * 1.6, 0.75 * 64/30.
  for (const auto& [x, y] : std::vector<std::pair<int, int>>{{0, 0}, {63, 63}, {31, 17}}) {
    EXPECT_NEAR(PackFlow(flow, 1, 0, x, y, 0), 4.8, 4e-3);
    EXPECT_NEAR(PackFlow(flow, 1, 0, x, y, 1), -3.2, 4e-3);
    EXPECT_NEAR(PackFlow(flow, 2, 0, x, y, 0), -4.0, 4e-3);
    EXPECT_NEAR(PackFlow(flow, 2, 0, x, y, 1), 1.6, 4e-3);
    EXPECT_EQ(PackFlow(flow, 2, 1, x, y, 0), 0.0f);  // f2's next frame is a test frame
    EXPECT_EQ(PackFlow(flow, 0, 0, x, y, 0), 0.0f);  // f0 has no previous frame
  }
  // At the pack size nothing is resampled; the unknown vector became 0.
  EXPECT_EQ(PackFlow(flow, 0, 1, 5, 5, 0), 0.5f);
  EXPECT_EQ(PackFlow(flow, 0, 1, 5, 5, 1), 0.25f);
  EXPECT_EQ(PackFlow(flow, 0, 1, 20, 10, 0), 0.0f);
  EXPECT_EQ(PackFlow(flow, 0, 1, 20, 10, 1), 0.25f);
}

TEST_F(PackWriterTest, FloImportFailsNamingAMissingOrBadFile) {
  const fs::path split = MakeSplit("flo_missing");
  const fs::path flow_dir = split.parent_path() / "flo_missing_flow";
  fs::remove_all(flow_dir);
  fs::create_directories(flow_dir);
  const FlowField zero = AffineFlow{0, 0, 0, 0, 0, 0}.Field(80, 60);
  for (const char* name : {"f0_to_f1.flo", "f1_to_f0.flo", "f1_to_f2.flo"}) {
    WriteFlo(flow_dir / name, zero);
  }
  PackOptions o;
  o.split_dir = split.string();
  o.out_dir = (split.parent_path() / "flo_missing_pack").string();
  o.width = 64;
  o.height = 64;
  o.flow_dir = flow_dir.string();
  auto message = [&] {
    try {
      WritePack(o);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    ADD_FAILURE() << "WritePack must fail";
    return std::string();
  };
  std::string text = message();
  EXPECT_NE(text.find((flow_dir / "f2_to_f1.flo").string()), std::string::npos) << text;
  EXPECT_NE(text.find("1 of 4 missing"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(o.out_dir));
  // A truncated file is named too, and leaves no pack behind.
  const std::string bytes = ReadFileToString(flow_dir / "f1_to_f2.flo");
  WriteFileAtomic(flow_dir / "f1_to_f2.flo", bytes.substr(0, bytes.size() / 2));
  WriteFlo(flow_dir / "f2_to_f1.flo", zero);
  text = message();
  EXPECT_NE(text.find("f1_to_f2.flo"), std::string::npos) << text;
  EXPECT_NE(text.find("truncated"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(o.out_dir));
  for (const auto& entry : fs::directory_iterator(split.parent_path())) {
    EXPECT_EQ(entry.path().filename().string().find("flo_missing_pack"), std::string::npos)
        << entry.path();
  }
  // So is a vector beyond the float16 range of the pack (1e6 px is not Middlebury's unknown).
  WriteFlo(flow_dir / "f1_to_f2.flo", AffineFlow{1e6, 0, 0, 0, 0, 0}.Field(80, 60));
  text = message();
  EXPECT_NE(text.find("f1_to_f2.flo"), std::string::npos) << text;
  EXPECT_NE(text.find("float16"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(o.out_dir));
  // --flow-dir needs flow and a training pack.
  o.flow = false;
  EXPECT_THROW(WritePack(o), Error);
  o.flow = true;
  o.partition = "test";
  EXPECT_THROW(WritePack(o), Error);
  o.partition = "train";
  o.flow_dir = (flow_dir / "nowhere").string();
  EXPECT_THROW(WritePack(o), Error);
}

}  // namespace
}  // namespace dnd
