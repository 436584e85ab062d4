#include "benchmark/chain_record.h"

#include <gtest/gtest.h>

#include <cmath>

#include "benchmark/child_process.h"
#include "util/error.h"
#include "util/file_util.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// The two lines as `dnd ingest kapture` prints them (kapture_ingest_options.cc).
const char* kIngestLog =
    "frames written:            24\n"
    "seconds: frames 3.31 (7.3 frames/s, 24 frames processed), colmap 23.20, sparse 0.05\n"
    "ground truth: 0.69 M points loaded+de-skewed in 0.30 CPU-s (2.28 M/s per core), 3.92 M "
    "point projections in 0.98 CPU-s (4.02 M/s per core); LiDAR points "
    "(loaded+de-skewed+projected)/s on 2 threads: 1.08 M\n";

TEST(ChainRecordTest, ParsesTheIngestSummary) {
  const IngestTimings t = ParseIngestTimings(kIngestLog, "ingest.log");
  EXPECT_DOUBLE_EQ(t.frames_s, 3.31);
  EXPECT_EQ(t.frames_processed, 24);
  EXPECT_DOUBLE_EQ(t.colmap_s, 23.20);
  ASSERT_TRUE(t.has_lidar);
  EXPECT_DOUBLE_EQ(t.lidar_points, 0.69e6);
  EXPECT_DOUBLE_EQ(t.lidar_mpoints_per_s, 1.08);
}

TEST(ChainRecordTest, IngestLogWithoutSecondsNamesTheLog) {
  try {
    ParseIngestTimings("frames written: 3\n", "logs/ingest.log");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("logs/ingest.log"), std::string::npos) << e.what();
  }
  const IngestTimings t = ParseIngestTimings(
      "seconds: frames 1.00 (2.0 frames/s, 2 frames processed), colmap 0.00, sparse 0\n", "x");
  EXPECT_FALSE(t.has_lidar);
}

TEST(ChainRecordTest, SumsTheKernelSecondsOfEveryEvalRun) {
  const std::string one =
      "eval phases (CPU seconds over all threads; 2 images, 0.6 Mpixel, 0.1 s wall):\n"
      "  read masks                   0.0100 s   10.0 %\n"
      "  metric kernel                0.0250 s   25.0 %\n"
      "  total                        0.1000 s  (6.1 Mpixel/CPU-s end to end, kernel alone 24.6)\n";
  EXPECT_DOUBLE_EQ(SumEvalKernelSeconds(one + one), 0.05);
  EXPECT_DOUBLE_EQ(SumEvalKernelSeconds("wrote x.json\n"), 0.0);
}

TEST(ChainRecordTest, JsonAndTableCarryStagesPeersAndSkips) {
  ChainStage eval;
  eval.name = "eval";
  eval.unit = "Mpixel";
  eval.wall_s = 2;
  eval.cpu_s = 4;
  eval.peak_rss_mib = 100;
  eval.work = 10;
  eval.per_s = 5;
  eval.peers.push_back({"numpy", "", 20, "kernel only"});
  eval.peers.push_back({"other", "not on this machine", 0, ""});
  ChainStage train;
  train.name = "train";
  train.unit = "images";
  train.skipped = "no Torch";
  const nlohmann::json j = ChainStagesToJson({eval, train});
  ASSERT_EQ(j.size(), 2u);
  EXPECT_TRUE(j[0]["ran"].get<bool>());
  EXPECT_DOUBLE_EQ(j[0]["per_cpu_s"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(j[0]["peers"][0]["ratio"].get<double>(), 0.25);
  EXPECT_TRUE(j[0]["peers"][1]["ratio"].is_null());
  EXPECT_EQ(j[0]["peers"][1]["skipped"], "not on this machine");
  EXPECT_FALSE(j[1]["ran"].get<bool>());
  EXPECT_EQ(j[1]["skipped"], "no Torch");
  EXPECT_TRUE(j[1]["cpu_s"].is_null());
  const std::string table = ChainStagesMarkdown({eval, train});
  EXPECT_NE(table.find("numpy 20.0 Mpixel/s: 0.25x"), std::string::npos) << table;
  EXPECT_NE(table.find("skipped: no Torch"), std::string::npos) << table;
  EXPECT_TRUE(std::isnan(PeerRatio(train, eval.peers[0])));
}

TEST(ChildProcessTest, ReportsExitCodeCpuAndRss) {
  const fs::path log = fs::temp_directory_path() / "dnd_child_process_test.log";
  fs::remove(log);
  // A child that allocates and touches 64 MiB, burns some CPU and exits with 3.
  const ChildUsage usage = RunChildProcess(
      {"/bin/sh", "-c",
       "head -c 67108864 /dev/zero | tail -c 1 > /dev/null; i=0; while [ $i -lt 20000 ]; do "
       "i=$((i+1)); done; echo done; exit 3"},
      log);
  EXPECT_EQ(usage.exit_code, 3);
  EXPECT_GT(usage.cpu_s(), 0.0);
  EXPECT_GT(usage.peak_rss_mib, 0.5);
  EXPECT_GE(usage.wall_s, 0.0);
  EXPECT_EQ(ReadFileToString(log), "done\n");
  EXPECT_EQ(RunChildProcess({"/nonexistent/binary"}, log).exit_code, 127);
  fs::remove(log);
}

}  // namespace
}  // namespace dnd
