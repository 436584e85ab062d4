// Runs the built `dnd` binary: failures must exit non-zero (a known evaluator mistake is
// printing an error and exiting 0), successes exit 0.
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>

#include "core_io/depth_io.h"
#include "metrics/prediction.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

int RunShell(const std::string& command) {
  const int status = std::system((command + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(CliExitCodes, EvalCompareBaselineAndBench) {
  const fs::path dnd = fs::path(DND_BINARY_DIR) / "bin" / "dnd";
  if (!fs::exists(dnd)) GTEST_SKIP() << dnd << " is not built";
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "benchmark_cli_exit_codes";
  fs::remove_all(dir);
  std::vector<SyntheticSplitFrame> frames;
  for (int i = 0; i < 3; ++i) {
    const SyntheticEvalImage image = MakeSyntheticEvalImage(32, 24, 1, 0.0, i);
    SyntheticSplitFrame frame;
    frame.id = "c" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frame.sparse = SampleSparse(image.gt, 60, i);
    frames.push_back(frame);
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  const std::string d = dnd.string(), s = (dir / "split").string();
  EXPECT_EQ(
      RunShell(d + " baseline --method nearest --split " + s + " --out " + (dir / "nn").string()),
      0);
  EXPECT_EQ(
      RunShell(d + " baseline --method delaunay --split " + s + " --out " + (dir / "dl").string()),
      0);
  EXPECT_NE(RunShell(d + " baseline --method nope --split " + s + " --out " + (dir / "x").string()),
            0);
  EXPECT_EQ(RunShell(d + " eval --split " + s + " --pred " + (dir / "nn").string() + " --out " +
                     (dir / "nn.json").string() + " --per-image " + (dir / "nn.csv").string()),
            0);
  EXPECT_TRUE(fs::exists(dir / "nn.csv"));
  EXPECT_EQ(RunShell(d + " eval --split " + s + " --pred " + (dir / "dl").string() + " --out " +
                     (dir / "dl.json").string()),
            0);
  EXPECT_EQ(
      RunShell(d + " compare " + (dir / "nn.json").string() + " " + (dir / "dl.json").string()), 0);
  // Missing prediction: an error, exit 1, no RESULT.json written.
  fs::remove(dir / "nn" / "c1.tiff");
  EXPECT_EQ(RunShell(d + " eval --split " + s + " --pred " + (dir / "nn").string() + " --out " +
                     (dir / "bad.json").string()),
            1);
  EXPECT_FALSE(fs::exists(dir / "bad.json"));
  EXPECT_EQ(RunShell(d + " eval --split " + s + " --pred " + (dir / "nn").string() + " --out " +
                     (dir / "subset.json").string() + " --allow-missing"),
            0);
  // Different image sets or protocols: refused.
  EXPECT_EQ(
      RunShell(d + " compare " + (dir / "subset.json").string() + " " + (dir / "dl.json").string()),
      1);
  EXPECT_EQ(RunShell(d + " eval --split " + s + " --pred " + (dir / "dl").string() + " --out " +
                     (dir / "dl_kitti.json").string() + " --protocol kitti_devkit"),
            0);
  EXPECT_EQ(RunShell(d + " compare " + (dir / "dl_kitti.json").string() + " " +
                     (dir / "dl.json").string()),
            1);
  // Bad options and unknown benchmarks.
  EXPECT_EQ(RunShell(d + " eval --split " + s + " --pred " + (dir / "dl").string() + " --out " +
                     (dir / "p.json").string() + " --protocol nyu"),
            1);
  EXPECT_EQ(RunShell(d + " bench nothing"), 1);
  EXPECT_EQ(RunShell(d + " bench ipbasic --help"), 0);
}

}  // namespace
}  // namespace dnd
