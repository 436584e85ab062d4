// End to end: `dnd synth --format tum` output ingested with its calibration.json and oracle
// masks (needs the synth library: DND_HAVE_SYNTH).
#include <gtest/gtest.h>

#ifdef DND_HAVE_SYNTH

#include <filesystem>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "core_io/split_validation.h"
#include "ingest/tum/tum_ingest.h"
#include "ingest/tum/tum_reader.h"
#include "synth/presets.h"
#include "synth/rig.h"
#include "synth/synth.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

class TumSynthTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    Progress::SetQuiet(true);
    root_ = new fs::path(fs::path(DND_BINARY_DIR) / "test_tmp" / "tum_synth_test");
    fs::remove_all(*root_);
    SynthOptions options;
    options.preset = "metro";
    options.format = "tum";
    options.frames = 3;
    options.cameras = 2;
    options.width = 320;
    options.height = 240;
    options.seed = 5;
    options.threads = 2;
    options.lidar = false;
    options.scene_ply = false;
    GenerateCapture(options, *root_ / "capture");
  }
  static void TearDownTestSuite() { delete root_; }

  // Ingests camera k's sequence and returns the split folder.
  fs::path Ingest(int k) {
    const std::string sequence = TumSequenceName("metro", k);
    TumIngestOptions options;
    options.input_dir = *root_ / "capture" / "tum" / sequence;
    options.out_dir = *root_ / ("split_" + sequence);
    options.camera_file = options.input_dir / "calibration.json";
    options.masks_dir = *root_ / "capture" / "oracle" / "tum" / sequence / "masks";
    options.mask_source = "oracle";
    options.partition = "test";
    options.overwrite = true;
    const TumIngestSummary summary = IngestTum(options);
    EXPECT_EQ(summary.frames_written, 3);
    EXPECT_EQ(summary.frames_without_mask, 0);
    EXPECT_EQ(summary.skipped_no_pose, 0);
    EXPECT_EQ(summary.skipped_no_depth_match, 0);
    return options.out_dir;
  }

  static fs::path* root_;
};

fs::path* TumSynthTest::root_ = nullptr;

TEST_F(TumSynthTest, IngestsEndToEndWithTheGeneratorsPosesAndMasks) {
  // The generator's own camera poses: cam_from_world = cam_from_rig * rig_from_world(t).
  const SynthRig rig = SynthRig::Default(2, 320, 240, 0.01);
  const auto world_from_rig = PresetRigPath(MakePresetStaticLayout("metro", 5));
  for (int k = 0; k < 2; ++k) {
    const fs::path dir = Ingest(k);
    const Split split = ReadSplit(dir);
    EXPECT_EQ(split.info.mask_kind, "instance");
    EXPECT_EQ(split.info.mask_source, "oracle");
    EXPECT_EQ(split.info.extra.at("camera_source"), "file:calibration.json");
    ASSERT_EQ(split.frames.size(), 3u);
    int64_t people = 0;
    for (const FrameRecord& frame : split.frames) {
      // Poses equal the generator's.
      ASSERT_TRUE(frame.cam_from_world.has_value());
      const double t_s = (*frame.timestamp_ns - kSynthTimeOriginUs * 1000) * 1e-9;
      const Rigid3d expected = rig.cameras[k].cam_from_rig * world_from_rig(t_s).Inverse();
      EXPECT_LT((ProjectionCenter(*frame.cam_from_world) - ProjectionCenter(expected)).norm(), 1e-4)
          << frame.id;
      EXPECT_LT(RotationDifferenceDeg(*frame.cam_from_world, expected), 1e-3) << frame.id;
      // The written camera is the PINHOLE part of the generator's.
      EXPECT_EQ(frame.camera, rig.cameras[k].camera.PinholePart());
      // Sparse equals the ground truth at its pixels.
      const DepthMap gt = ReadDepth(split.Resolve(frame.gt), split.info.encodings.at("gt"));
      const DepthMap sparse =
          ReadDepth(split.Resolve(frame.sparse), split.info.encodings.at("sparse"));
      const int64_t n = CountValidDepth(sparse);
      EXPECT_GT(n, 30) << frame.id;
      EXPECT_LE(n, 200) << frame.id;
      for (size_t i = 0; i < sparse.data.size(); ++i) {
        if (sparse.data[i] > 0) {
          ASSERT_EQ(sparse.data[i], gt.data[i]) << frame.id << " pixel " << i;
        }
      }
      ASSERT_FALSE(frame.mask.empty());
      people += frame.stats.num_people;
      if (k == 0) {
        // The pinhole camera needs no undistortion: gt is the generator's depth PNG / 5000 and
        // the mask is the oracle's.
        const fs::path seq = *root_ / "capture" / "tum" / TumSequenceName("metro", 0);
        const std::string stamp =
            FormatNanosecondsAsSeconds(frame.extra.at("depth_timestamp_ns").get<int64_t>(), 6);
        EXPECT_EQ(gt.data, ReadTumDepth(seq / "depth" / (stamp + ".png")).data) << frame.id;
        const std::string rgb_stamp = FormatNanosecondsAsSeconds(*frame.timestamp_ns, 6);
        const fs::path oracle = *root_ / "capture" / "oracle" / "tum" /
                                TumSequenceName("metro", 0) / "masks" / "rgb" /
                                (rgb_stamp + ".png");
        EXPECT_EQ(ReadInstanceMask(split.Resolve(frame.mask)).data, ReadInstanceMask(oracle).data);
      }
    }
    EXPECT_GT(people, 0) << "the metro preset has people in view";
    const auto problems =
        ValidateSplit(dir, ValidationOptions::FromRequireList("gt,sparse,mask,pose"));
    for (const auto& p : problems) ADD_FAILURE() << p.where << ": " << p.message;
  }
}

}  // namespace
}  // namespace dnd

#else

TEST(TumSynth, NeedsSynth) { GTEST_SKIP() << "built without the synth library"; }

#endif
