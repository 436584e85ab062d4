#include "core_io/split_validation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "core/split.h"
#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

class ValidationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("dnd_validate_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    info_.dataset = "test";
    info_.encodings["gt"] = DepthEncoding{"tiff", 0};
    info_.encodings["sparse"] = DepthEncoding{"png16", 1000};
    info_.max_neighbor_dt_ns = 200000000;
    for (int i = 0; i < 3; ++i) {
      FrameRecord frame;
      frame.id = "cam0_" + std::to_string(i);
      frame.sequence = "cam0";
      frame.index = i;
      frame.timestamp_ns = i * 100000000LL;
      frame.partition = i == 2 ? Partition::kContext : Partition::kTest;
      if (i == 2) frame.context_of = Partition::kTest;
      frame.camera = Camera::Pinhole(16, 12, 10, 10, 8, 6);
      frame.cam_from_world = Rigid3d();
      frame.rgb = "rgb/" + frame.id + ".png";
      frame.gt = "gt/" + frame.id + ".tiff";
      frame.sparse = "sparse/" + frame.id + ".png";
      frame.mask = "mask/" + frame.id + ".png";
      if (i > 0) frame.neighbors = {"cam0_" + std::to_string(i - 1)};
      RgbImage rgb(16, 12, 3, 100);
      WriteRgb(dir_ / frame.rgb, rgb);
      WriteDepth(dir_ / frame.gt, DepthMap(16, 12, 1, 2.0f), info_.encodings["gt"]);
      WriteDepth(dir_ / frame.sparse, DepthMap(16, 12, 1, 0.0f), info_.encodings["sparse"]);
      WriteInstanceMask(dir_ / frame.mask, InstanceMask(16, 12, 1, 0));
      frames_.push_back(frame);
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::vector<ValidationProblem> Validate(const ValidationOptions& options = {}) {
    WriteSplit(dir_, info_, frames_);
    return ValidateSplit(dir_, options);
  }

  bool HasProblem(const std::vector<ValidationProblem>& problems, const std::string& where,
                  const std::string& text) {
    for (const auto& problem : problems) {
      if (problem.where == where && problem.message.find(text) != std::string::npos) return true;
    }
    return false;
  }

  fs::path dir_;
  SplitInfo info_;
  std::vector<FrameRecord> frames_;
};

TEST_F(ValidationTest, CompleteSplitPasses) {
  const auto problems = Validate(ValidationOptions::FromRequireList("gt,sparse,mask,pose"));
  for (const auto& problem : problems) ADD_FAILURE() << problem.where << ": " << problem.message;
}

TEST_F(ValidationTest, ReportsEachProblemWithItsFrame) {
  frames_[1].id = "cam0_0";  // duplicate
  frames_[0].neighbors = {"nowhere"};
  frames_[2].context_of.reset();
  WriteDepth(dir_ / frames_[0].gt, DepthMap(15, 12, 1, 2.0f), info_.encodings["gt"]);
  DepthMap nan_depth(16, 12, 1, 1.0f);
  nan_depth.at(3, 3) = NAN;
  nan_depth.at(4, 3) = -1.0f;
  WriteDepth(dir_ / frames_[2].gt, nan_depth, info_.encodings["gt"]);
  fs::remove(dir_ / frames_[2].mask);
  WriteInstanceMask(dir_ / frames_[1].mask, InstanceMask(8, 6, 1, 0));
  const auto problems = Validate();
  EXPECT_TRUE(HasProblem(problems, "cam0_0", "duplicate frame id"));
  EXPECT_TRUE(HasProblem(problems, "cam0_0", "neighbour 'nowhere' is not in the split"));
  EXPECT_TRUE(HasProblem(problems, "cam0_0", "is 15x12, expected 16x12"));
  EXPECT_TRUE(HasProblem(problems, "cam0_2", "NaN or infinite"));
  EXPECT_TRUE(HasProblem(problems, "cam0_2", "negative depth"));
  EXPECT_TRUE(HasProblem(problems, "cam0_2", "context frame without 'context_of'"));
  EXPECT_TRUE(HasProblem(problems, "cam0_2", "mask does not exist"));
  EXPECT_TRUE(HasProblem(problems, "cam0_0", "is 8x6 but the camera is 16x12"));
}

TEST_F(ValidationTest, QuaternionNormAndRequirementsAndSchema) {
  frames_[0].gt.clear();
  frames_[1].cam_from_world.reset();
  WriteSplit(dir_, info_, frames_);
  // Hand-edit a non-unit quaternion into frame 2 (readers renormalise; validate must flag it).
  std::string text = ReadFileToString(dir_ / "frames.jsonl");
  const size_t pos = text.rfind("\"qw\":1.0");
  ASSERT_NE(pos, std::string::npos);
  text.replace(pos, 8, "\"qw\":1.001");
  WriteFileAtomic(dir_ / "frames.jsonl", text);
  auto problems = ValidateSplit(dir_, ValidationOptions::FromRequireList("gt,pose"));
  EXPECT_TRUE(HasProblem(problems, "cam0_0", "no gt"));
  EXPECT_TRUE(HasProblem(problems, "cam0_1", "no pose"));
  EXPECT_TRUE(HasProblem(problems, "cam0_2", "quaternion is not unit"));
  // Context frames need no gt: frame 2 has one anyway, and frame 0 is a centre frame.
  std::string info = ReadFileToString(dir_ / "split.json");
  info.replace(info.find("\"schema_version\": 1"), 19, "\"schema_version\": 7");
  WriteFileAtomic(dir_ / "split.json", info);
  problems = ValidateSplit(dir_, ValidationOptions());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_NE(problems[0].message.find("unknown schema version 7"), std::string::npos);
}

TEST_F(ValidationTest, InterruptedWriteIsNotAcceptedAsComplete) {
  WriteSplit(dir_, info_, frames_);
  // A crash after frames.jsonl but before split.json leaves no split.json.
  fs::remove(dir_ / "split.json");
  const auto problems = ValidateSplit(dir_, ValidationOptions());
  ASSERT_EQ(problems.size(), 1u);
  EXPECT_EQ(problems[0].where, "split");
  // A frame_count that disagrees (frames appended by a crashed writer) is reported.
  WriteSplit(dir_, info_, frames_);
  std::string text = ReadFileToString(dir_ / "frames.jsonl");
  WriteFileAtomic(dir_ / "frames.jsonl", text + text.substr(0, text.find('\n') + 1));
  EXPECT_TRUE(HasProblem(ValidateSplit(dir_, ValidationOptions()), "split", "frame_count 3"));
}

TEST_F(ValidationTest, ATemporaryFolderIsNeverAnOutputAndStrayTemporariesAreIgnored) {
  WriteSplit(dir_, info_, frames_);
  // Files a killed writer left inside a split are not read: the split stays valid.
  WriteFileAtomic(dir_ / "frames.tmp-123-4-5.jsonl", "{");
  WriteFileAtomic(dir_ / "rgb" / "cam0_0.tmp-123-4-6.png", "");
  EXPECT_TRUE(ValidateSplit(dir_, ValidationOptions()).empty());
  // The same complete split under a temporary's name (killed before its rename) is refused.
  const fs::path temporary = dir_.string() + ".tmp-123-4-7";
  fs::remove_all(temporary);
  fs::rename(dir_, temporary);
  for (const fs::path& path : {temporary, temporary / ""}) {
    const auto problems = ValidateSplit(path, ValidationOptions());
    EXPECT_TRUE(HasProblem(problems, "split", "a temporary folder")) << path;
  }
  fs::rename(temporary, dir_);
}

TEST(ImageIo, RgbAndMaskRoundTrip) {
  const fs::path dir = fs::temp_directory_path() / "dnd_image_io_test";
  fs::remove_all(dir);
  RgbImage rgb(5, 4, 3, 0);
  rgb.at(1, 2, 0) = 200;
  rgb.at(1, 2, 2) = 7;
  WriteRgb(dir / "a.png", rgb);
  const RgbImage back = ReadRgb(dir / "a.png");
  EXPECT_EQ(back.data, rgb.data);  // RGB order preserved through OpenCV's BGR
  InstanceMask mask(5, 4, 1, 0);
  mask.at(4, 3) = 40000;
  WriteInstanceMask(dir / "m.png", mask);
  EXPECT_EQ(ReadInstanceMask(dir / "m.png").data, mask.data);
  EXPECT_EQ(ReadImageSize(dir / "a.png"), std::make_pair(5, 4));
  WriteFileAtomic(dir / "bad.png", "not a png");
  EXPECT_THROW(ReadRgb(dir / "bad.png"), Error);
  EXPECT_THROW(ReadInstanceMask(dir / "missing.png"), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dnd
