#include "model/trainer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "model/depth_range.h"
#include "model/testing/test_helpers.h"
#include "model/testing/tiny_pack.h"
#include "pack/pack_format.h"
#include "pack/pack_shard_writer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/npy.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

nlohmann::json ReadJsonFile(const fs::path& path) {
  return ParseJsonText(ReadFileToString(path), path.string());
}

fs::path TestDir(const std::string& name) { return FreshTestDir("model_trainer_test", name); }

TrainOptions TinyOptions(const fs::path& pack, const fs::path& run) {
  return TinyTrainOptions(pack, run);
}

// Options that predict with RUN = dir/run on dir/test_pack into dir/pred.
PredictOptions TinyPredictOptions(const fs::path& dir) {
  PredictOptions p;
  p.threads = 1;
  p.model_dir = (dir / "run").string();
  p.pack_dir = (dir / "test_pack").string();
  p.out_dir = (dir / "pred").string();
  return p;
}

class TrainerTest : public ::testing::Test {
 protected:
  void SetUp() override { Progress::SetQuiet(true); }
};

// Flags win; otherwise the far end is the split's gt_valid_range_m and the near end a quarter
// of the sparse p1 (never below the valid range's minimum); old packs fall back to 0.1 .. 20 m.
TEST_F(TrainerTest, ChoosesTheDepthRangeFromFlagsOrThePack) {
  PackManifest m;
  DepthRange range = ChooseDepthRange(-1, -1, m);
  EXPECT_EQ(range.min_depth_m, 0.1);
  EXPECT_EQ(range.max_depth_m, 20.0);
  m.depth_valid_range_m = std::array<double, 2>{0.1, 100.0};
  m.sparse_depth_m = ComputeSparseDepthStats({2.0f, 30.0f});  // p1 = 2.28
  range = ChooseDepthRange(-1, -1, m);
  EXPECT_DOUBLE_EQ(range.min_depth_m, 0.25 * 2.28);
  EXPECT_EQ(range.max_depth_m, 100.0);
  EXPECT_NE(range.max_source.find("gt_valid_range_m"), std::string::npos) << range.max_source;
  m.sparse_scale = "relative";  // relative sparse depths say nothing in metres
  EXPECT_EQ(ChooseDepthRange(-1, -1, m).min_depth_m, 0.1);
  range = ChooseDepthRange(0.5, 40, m);
  EXPECT_EQ(range.min_depth_m, 0.5);
  EXPECT_EQ(range.max_depth_m, 40.0);
  EXPECT_EQ(range.max_source, "--max-depth");
  EXPECT_THROW(ChooseDepthRange(50, -1, PackManifest{}), Error);  // 50 > the fallback 20
}

// On a scene whose sparse depths reach 60 m, the range comes from the pack (not a 20 m
// ceiling), brief training learns depths beyond 20 m, and pred.json reports the clipped shares.
TEST_F(TrainerTest, LearnsDepthsBeyondTwentyMetresWithTheRangeFromThePack) {
  const fs::path dir = TestDir("far");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64, 60.0);
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  o.max_depth_m = -1;
  o.variant = "no-fsc-nsc";
  o.learning_rate = 1e-3;
  o.epochs = 100;
  o.max_steps = 15;
  RunTraining(o);
  const nlohmann::json config = ReadJsonFile(dir / "run" / "config.json");
  EXPECT_EQ(config["network"]["max_depth_m"].get<double>(), 80.0);
  EXPECT_GT(config["network"]["min_depth_m"].get<double>(), 0.9);
  EXPECT_NE(config["depth_range"]["min_source"].get<std::string>().find("p1"), std::string::npos);
  WriteTinyPack(dir / "test_pack", "test", 2, 64, 64, 64, 64, 60.0);
  RunPrediction(TinyPredictOptions(dir));
  const NpyArray depth = ReadNpy(dir / "pred" / "depth.npy");
  int64_t beyond_20m = 0;
  for (int64_t i = 0; i < depth.NumElements(); ++i) beyond_20m += depth.As<float>()[i] > 20;
  EXPECT_GT(beyond_20m, depth.NumElements() / 10);
  const nlohmann::json pred = ReadJsonFile(dir / "pred" / "pred.json");
  EXPECT_EQ(pred["depth_range_m"][1].get<double>(), 80.0);
  const double far_share = pred["share_at_max_depth"].get<double>();
  EXPECT_GE(far_share, 0.0);
  EXPECT_LT(far_share, 0.5);
}

TEST_F(TrainerTest, TrainsResumesAndPredicts) {
  const fs::path dir = TestDir("train");
  WriteTinyPack(dir / "pack", "train", 6, 64, 64, 80, 60);
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  const TrainSummary first = RunTraining(o);
  EXPECT_EQ(first.steps, 6);  // 3 steps per epoch, 2 epochs
  EXPECT_EQ(first.epochs_done, 2);
  EXPECT_TRUE(std::isfinite(first.last_total_loss));
  for (const char* name :
       {"config.json", "log.csv", "model.pt", "checkpoint_model_step6.pt",
        "checkpoint_optimizer_step6.pt", "checkpoint_state.json", "provenance.json"}) {
    EXPECT_TRUE(fs::exists(dir / "run" / name)) << name;
  }
  // Only the last checkpoint's files are kept (the epoch-1 checkpoint was at step 3).
  EXPECT_FALSE(fs::exists(dir / "run" / "checkpoint_model_step3.pt"));
  EXPECT_FALSE(fs::exists(dir / "run" / "checkpoint_optimizer_step3.pt"));
  EXPECT_EQ(CountLines(dir / "run" / "log.csv"), 7);
  // Every term of the full variant is logged and positive on this pack.
  std::ifstream log(dir / "run" / "log.csv");
  std::string header, row;
  std::getline(log, header);
  std::getline(log, row);
  EXPECT_EQ(header,
            "step,epoch,lr,total,depth,photometric,smoothness,flow_shape,normal_scale,images_per_s,"
            "nsc_people,nsc_active_people,nsc_epoch_people_share,nsc_epoch_step_share,"
            "nsc_bounded_people");
  // Each of the batch's 2 centres shows one person (the box of WriteTinyPack).
  std::vector<std::string> fields;
  std::stringstream split_row(row);
  for (std::string field; std::getline(split_row, field, ',');) fields.push_back(field);
  ASSERT_EQ(fields.size(), 15u) << row;
  EXPECT_EQ(fields[10], "2");
  // Resume for a third epoch: three more steps appended, lr halved from epoch 1 of 3. The log
  // first gets the lines of a run killed in that epoch after its checkpoint (steps 7 and 8):
  // they are dropped and logged again, once.
  {
    std::ofstream killed(dir / "run" / "log.csv", std::ios::app);
    killed << "7,2,0.0001,1,1,1,1,1,1,1,0,0,0,0,0\n8,2,0.0001,1,1,1,1,1,1,1,0,0,0,0,0\n";
  }
  o.epochs = 3;
  o.resume = true;
  const TrainSummary second = RunTraining(o);
  EXPECT_EQ(second.steps, 9);
  EXPECT_EQ(CountLines(dir / "run" / "log.csv"), 10);
  {
    std::ifstream resumed(dir / "run" / "log.csv");
    std::string line;
    std::getline(resumed, line);
    for (int expected = 1; std::getline(resumed, line); ++expected) {
      EXPECT_EQ(line.substr(0, line.find(',')), std::to_string(expected)) << line;
      EXPECT_EQ(line.find(",1,1,1,1,1,1,1,0,0,0,0,0"), std::string::npos) << "kept: " << line;
    }
  }
  EXPECT_FALSE(fs::exists(dir / "run" / "rank_0.lock"));

  WriteTinyPack(dir / "test_pack", "test", 3, 64, 64, 80, 60);
  PredictOptions p;
  p.model_dir = (dir / "run").string();
  p.pack_dir = (dir / "test_pack").string();
  p.out_dir = (dir / "pred").string();
  p.threads = 1;
  const PredictSummary predicted = RunPrediction(p);
  EXPECT_EQ(predicted.frames, 3);
  const NpyArray depth = ReadNpy(dir / "pred" / "depth.npy");
  EXPECT_EQ(depth.shape, (std::vector<int64_t>{3, 60, 80}));
  for (int64_t i = 0; i < depth.NumElements(); ++i) {
    ASSERT_GE(depth.As<float>()[i], 0.1f - 1e-5f);
    ASSERT_LE(depth.As<float>()[i], 10.0f + 1e-3f);
  }
  const nlohmann::json pred = ReadJsonFile(dir / "pred" / "pred.json");
  EXPECT_EQ(pred["kind"].get<std::string>(), "metric_depth");
  EXPECT_EQ(pred["format"].get<std::string>(), "npy");
  EXPECT_EQ(pred["split_hash"].get<std::string>(), std::string(64, 'a'));
  EXPECT_EQ(pred["split_sha256"].get<std::string>(), std::string(64, 'a'));
  ASSERT_EQ(pred["frame_ids"].size(), 3u);
  EXPECT_EQ(pred["frame_ids"][2].get<std::string>(), "f2");
  // The 64x64 network is taller than the 80x60 split: resampled, not guided.
  EXPECT_EQ(pred["upsampling"].get<std::string>(), "bilinear (downsampling)");
  EXPECT_EQ(pred["network_size"][0].get<int64_t>(), 64);
  // --predict-size full runs the network at the split's size rounded to multiples of 32
  // (80x60 -> 96x64): above the split's size, so it is resampled bilinearly, never through the
  // (enlarging) guided upsampler. Below a split's size (64x64 into 128x96), a given upsampler
  // replaces the bilinear one; a refiner then sees every frame at the split's size.
  p.predict_size = "full";
  p.out_dir = (dir / "pred_full").string();
  int64_t calls = 0;
  p.upsampler = [&](const std::string& id, int64_t in_w, int64_t in_h, const float* inverse,
                    int64_t out_w, int64_t out_h, float* depth_out) {
    EXPECT_EQ(id, "f" + std::to_string(calls++));
    EXPECT_EQ(in_w, 64);
    EXPECT_EQ(in_h, 64);
    EXPECT_GT(inverse[0], 0.0f);
    std::fill(depth_out, depth_out + out_w * out_h, 7.0f);
  };
  p.upsampler_name = "test_upsampler";
  RunPrediction(p);
  EXPECT_EQ(calls, 0);
  const NpyArray full = ReadNpy(dir / "pred_full" / "depth.npy");
  EXPECT_EQ(full.shape, (std::vector<int64_t>{3, 60, 80}));
  const nlohmann::json pred_full = ReadJsonFile(dir / "pred_full" / "pred.json");
  EXPECT_EQ(pred_full["upsampling"].get<std::string>(), "bilinear (downsampling)");
  EXPECT_EQ(pred_full["network_size"][0].get<int64_t>(), 96);
  EXPECT_EQ(pred_full["network_size"][1].get<int64_t>(), 64);
  EXPECT_EQ(pred_full["sparse_anchor"].get<std::string>(), "none");
  WriteTinyPack(dir / "test_pack_large", "test", 3, 64, 64, 128, 96);
  p.predict_size = "pack";
  p.pack_dir = (dir / "test_pack_large").string();
  p.out_dir = (dir / "pred_small").string();
  int64_t refined = 0;
  p.refiner = [&](const std::string& id, int64_t width, int64_t height, float* depth_inout) {
    EXPECT_EQ(id, "f" + std::to_string(refined++));
    EXPECT_EQ(width, 128);
    EXPECT_EQ(height, 96);
    EXPECT_EQ(depth_inout[0], 7.0f);
    depth_inout[0] = 3.0f;
  };
  p.refiner_name = "test_refiner";
  RunPrediction(p);
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(refined, 3);
  const NpyArray small = ReadNpy(dir / "pred_small" / "depth.npy");
  EXPECT_EQ(small.As<float>()[0], 3.0f);
  EXPECT_EQ(small.As<float>()[123], 7.0f);
  const nlohmann::json pred_small = ReadJsonFile(dir / "pred_small" / "pred.json");
  EXPECT_EQ(pred_small["upsampling"].get<std::string>(), "test_upsampler");
  EXPECT_EQ(pred_small["sparse_anchor"].get<std::string>(), "test_refiner");
  p.refiner = nullptr;
  p.pack_dir = (dir / "test_pack").string();
  p.predict_size = "100x64";  // not a multiple of 32
  EXPECT_THROW(RunPrediction(p), Error);
  p.predict_size = "pack";
  p.upsampler = nullptr;
  p.out_dir = (dir / "pred").string();
  // A training pack is not a test pack, and vice versa.
  p.pack_dir = (dir / "pack").string();
  EXPECT_THROW(RunPrediction(p), Error);
  o.pack_dir = (dir / "test_pack").string();
  o.run_dir = (dir / "run2").string();
  o.resume = false;
  EXPECT_THROW(RunTraining(o), Error);
}

TEST_F(TrainerTest, PhOnlyPredictsRelativeDepthWithoutADepthEncoder) {
  const fs::path dir = TestDir("ph_only");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  o.variant = "ph-only";
  o.epochs = 1;
  RunTraining(o);
  WriteTinyPack(dir / "test_pack", "test", 2, 64, 64, 64, 64);
  RunPrediction(TinyPredictOptions(dir));
  const nlohmann::json pred = ReadJsonFile(dir / "pred" / "pred.json");
  EXPECT_EQ(pred["kind"].get<std::string>(), "relative_depth");
  const nlohmann::json config = ReadJsonFile(dir / "run" / "config.json");
  EXPECT_FALSE(config["network"]["use_depth_encoder"].get<bool>());
  EXPECT_EQ(config["weights"]["flow_shape"].get<double>(), 0.0);
}

// The trainer never reads ground truth: a pack with a gt file or a gt manifest field is refused
// before anything is trained.
TEST_F(TrainerTest, RefusesAPackWithGroundTruth) {
  const fs::path dir = TestDir("gt");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  NpyArray gt = MakeNpyArray(NpyDtype::kFloat32, {4, 64, 64});
  WriteNpy(dir / "pack" / "gt_00000.npy", gt);
  try {
    RunTraining(TinyOptions(dir / "pack", dir / "run"));
    FAIL() << "a pack with gt must be refused";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("ground truth"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "run" / "model.pt"));
  fs::remove(dir / "pack" / "gt_00000.npy");
  std::string manifest = ReadFileToString(dir / "pack" / kPackManifestFileName);
  manifest.insert(1, "\"gt_encoding\": \"tiff\", ");
  WriteFileAtomic(dir / "pack" / kPackManifestFileName, manifest);
  EXPECT_THROW(RunTraining(TinyOptions(dir / "pack", dir / "run")), Error);
}

TEST_F(TrainerTest, RejectsBadOptionsAndPacks) {
  const fs::path dir = TestDir("bad");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  o.variant = "everything";
  EXPECT_THROW(RunTraining(o), Error);
  o = TinyOptions(dir / "pack", dir / "run");
  o.nsc_mode = "magnetic";
  EXPECT_THROW(RunTraining(o), Error);
  o = TinyOptions(dir / "pack", dir / "run");
  o.preset = "fast";
  EXPECT_THROW(RunTraining(o), Error);
  o = TinyOptions(dir / "pack", dir / "run");
  o.depth_loss = "l2";
  EXPECT_THROW(RunTraining(o), Error);
  o = TinyOptions(dir / "pack", dir / "run");
  o.nsc_ground = "floor";
  EXPECT_THROW(RunTraining(o), Error);
  o = TinyOptions(dir / "pack", dir / "run");
  o.fsc_neighbours = "three";
  EXPECT_THROW(RunTraining(o), Error);
  o = TinyOptions(dir / "pack", dir / "run");
  o.fsc_gradient = "sideways";
  EXPECT_THROW(RunTraining(o), Error);
  for (double ratio : {0.0, -0.1, 1.5}) {
    o = TinyOptions(dir / "pack", dir / "run");
    o.nsc_sample_ratio = ratio;
    EXPECT_THROW(RunTraining(o), Error) << ratio;
  }
  o = TinyOptions(dir / "missing", dir / "run");
  EXPECT_THROW(RunTraining(o), Error);
  // A truncated shard is named in the error.
  WriteFileAtomic(dir / "pack" / PackShardFileName("rgb", 0), "\x93NUMPY");
  try {
    RunTraining(TinyOptions(dir / "pack", dir / "run"));
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("rgb_00000.npy"), std::string::npos) << e.what();
  }
}

// --nsc-mode gravity needs the split's world_up: a pack without it (world_up null, cam_up 0) is
// refused before anything is trained, with an error that says why; paper mode trains on it.
TEST_F(TrainerTest, GravityModeNeedsWorldUp) {
  const fs::path dir = TestDir("gravity_null");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  PackManifest m =
      PackManifestFromJson(ReadFileToString(dir / "pack" / kPackManifestFileName), "manifest.json");
  m.world_up.reset();
  WriteFileAtomic(dir / "pack" / kPackManifestFileName, PackManifestToJson(m));
  WriteNpy(dir / "pack" / "cam_up.npy", MakeNpyArray(NpyDtype::kFloat64, {4, 3}));
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  o.nsc_mode = "gravity";
  o.max_steps = 1;
  try {
    RunTraining(o);
    FAIL() << "--nsc-mode gravity must be refused without world_up";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("needs world_up"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "run" / "model.pt"));
  o.nsc_mode = "paper";
  EXPECT_EQ(RunTraining(o).steps, 1);
}

// With world_up in the pack, gravity mode trains (its NSC term uses cam_up, threshold 8 deg).
TEST_F(TrainerTest, GravityModeTrainsWithWorldUp) {
  const fs::path dir = TestDir("gravity");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  o.nsc_mode = "gravity";
  o.max_steps = 1;
  const TrainSummary summary = RunTraining(o);
  EXPECT_EQ(summary.steps, 1);
  EXPECT_TRUE(std::isfinite(summary.last_total_loss));
  EXPECT_EQ(CountLines(dir / "run" / "log.csv"), 2);
  EXPECT_TRUE(fs::exists(dir / "run" / "model.pt"));
  const nlohmann::json config = ReadJsonFile(dir / "run" / "config.json");
  EXPECT_EQ(config["nsc_mode"].get<std::string>(), "gravity");
  EXPECT_EQ(config["nsc_threshold_deg"].get<double>(), 8.0);
}

// --preset paper overrides the engineered settings with the paper's, and config.json says so.
TEST_F(TrainerTest, PaperPresetRecordsThePapersSettings) {
  const fs::path dir = TestDir("preset");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  TrainOptions o = TinyOptions(dir / "pack", dir / "run");
  o.preset = "paper";
  o.depth_loss = "log";
  o.sparse_input = "log";
  o.nsc_ground = "patch";
  o.nsc_cut = "bound";
  o.fsc_neighbours = "one";
  o.fsc_gradient = "before-warp";
  o.max_steps = 1;
  EXPECT_EQ(RunTraining(o).steps, 1);
  const nlohmann::json config = ReadJsonFile(dir / "run" / "config.json");
  EXPECT_EQ(config["preset"].get<std::string>(), "paper");
  EXPECT_EQ(config["loss_reduction"].get<std::string>(), "paper");
  EXPECT_EQ(config["depth_loss"].get<std::string>(), "l1");
  EXPECT_EQ(config["nsc_ground"].get<std::string>(), "normals");
  EXPECT_EQ(config["nsc_cut"].get<std::string>(), "skip");
  EXPECT_EQ(config["fsc_neighbours"].get<std::string>(), "both");
  EXPECT_EQ(config["fsc_gradient"].get<std::string>(), "after-warp");
  EXPECT_EQ(config["network"]["sparse_input"].get<std::string>(), "range");
  EXPECT_DOUBLE_EQ(config["weights"]["depth"].get<double>(), 0.001);
  EXPECT_DOUBLE_EQ(config["weights"]["smoothness"].get<double>(), 0.3);
}

// The first step's losses of a run (log.csv's second line), by column name.
std::map<std::string, double> FirstStepLosses(const fs::path& run) {
  std::ifstream log(run / "log.csv");
  std::string header, row;
  std::getline(log, header);
  std::getline(log, row);
  std::stringstream names(header), values(row);
  std::map<std::string, double> out;
  for (std::string name, value; std::getline(names, name, ',') && std::getline(values, value, ',');)
    out[name] = std::stod(value);
  return out;
}

// With BatchNorm frozen the centres' predictions do not depend on which neighbours share the
// forward pass, so the first step's L_d, L_ph, L_s and L_n are those of --fsc-neighbours one
// with both and with --channels-last (which only changes the memory layout); L_f is there in
// every run, and config.json records the settings.
TEST_F(TrainerTest, FscNeighboursAndChannelsLastLeaveTheCentreLossesAlone) {
  const fs::path dir = TestDir("fsc");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  std::map<std::string, std::map<std::string, double>> losses;
  for (const char* name : {"one", "both", "channels_last"}) {
    TrainOptions o = TinyOptions(dir / "pack", dir / name);
    o.batch = 4;
    o.max_steps = 1;
    o.freeze_batchnorm = true;
    o.fsc_neighbours = std::string(name) == "both" ? "both" : "one";
    o.channels_last = std::string(name) == "channels_last";
    EXPECT_EQ(RunTraining(o).steps, 1);
    losses[name] = FirstStepLosses(dir / name);
    const nlohmann::json config = ReadJsonFile(dir / name / "config.json");
    EXPECT_EQ(config["fsc_neighbours"].get<std::string>(), o.fsc_neighbours);
    EXPECT_EQ(config["fsc_gradient"].get<std::string>(), "after-warp");
    EXPECT_EQ(config["channels_last"].get<bool>(), o.channels_last);
  }
  for (const char* other : {"both", "channels_last"}) {
    for (const char* term : {"depth", "photometric", "smoothness", "normal_scale"}) {
      const double a = losses["one"][term], b = losses[other][term];
      EXPECT_GT(a, 0) << term;
      EXPECT_NEAR(b, a, 1e-4 * a) << other << " " << term;
    }
    EXPECT_GT(losses[other]["flow_shape"], 0) << other;
  }
  // The same pairs in the same layout: the same L_f.
  EXPECT_NEAR(losses["channels_last"]["flow_shape"], losses["one"]["flow_shape"],
              1e-4 * losses["one"]["flow_shape"]);
}

// --nsc-sample-ratio is NSC's sampled share: the default 0.3 given explicitly changes nothing,
// another share changes L_n alone (and every other first-step term stays), and config.json
// records it.
TEST_F(TrainerTest, NscSampleRatioChangesTheNormalScaleTermAlone) {
  const fs::path dir = TestDir("nsc_ratio");
  WriteTinyPack(dir / "pack", "train", 4, 64, 64, 64, 64);
  std::map<std::string, std::map<std::string, double>> losses;
  for (const auto& [name, ratio] :
       std::map<std::string, double>{{"default", -1}, {"r03", 0.3}, {"r01", 0.1}, {"r10", 1.0}}) {
    TrainOptions o = TinyOptions(dir / "pack", dir / name);
    o.batch = 4;
    o.max_steps = 1;
    o.freeze_batchnorm = true;
    if (ratio > 0) o.nsc_sample_ratio = ratio;
    EXPECT_EQ(RunTraining(o).steps, 1);
    losses[name] = FirstStepLosses(dir / name);
    const nlohmann::json config = ReadJsonFile(dir / name / "config.json");
    EXPECT_DOUBLE_EQ(config["nsc_sample_ratio"].get<double>(), ratio > 0 ? ratio : 0.3);
  }
  EXPECT_GT(losses["default"]["normal_scale"], 0);
  for (const char* term : {"depth", "photometric", "smoothness", "flow_shape", "normal_scale"}) {
    EXPECT_EQ(losses["r03"][term], losses["default"][term]) << term;
  }
  for (const char* other : {"r01", "r10"}) {
    for (const char* term : {"depth", "photometric", "smoothness", "flow_shape"}) {
      EXPECT_EQ(losses[other][term], losses["default"][term]) << other << " " << term;
    }
    EXPECT_NE(losses[other]["normal_scale"], losses["default"]["normal_scale"]) << other;
  }
}

// Not a test: writes WriteTinyPack's training pack of DND_BENCH_FRAMES frames of
// DND_BENCH_WIDTH x DND_BENCH_HEIGHT into DND_BENCH_PACK, for model/bench/fsc_step_time.sh.
TEST(TrainerBench, DISABLED_WriteTinyPack) {
  const char* pack = std::getenv("DND_BENCH_PACK");
  ASSERT_NE(pack, nullptr);
  const int frames = std::atoi(std::getenv("DND_BENCH_FRAMES"));
  const int w = std::atoi(std::getenv("DND_BENCH_WIDTH"));
  const int h = std::atoi(std::getenv("DND_BENCH_HEIGHT"));
  WriteTinyPack(pack, "train", frames, w, h, w, h, /*far_m=*/30);
}

}  // namespace
}  // namespace dnd
