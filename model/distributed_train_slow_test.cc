// `RunTraining` with --distributed in real processes: the test binary starts copies of itself
// (DistributedTrainChild.DISABLED_Rank) as the ranks, with the rendezvous in their environment
// as torchrun would set it.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <thread>

#include "model/network.h"
#include "model/process_group.h"
#include "model/testing/test_helpers.h"
#include "model/testing/tiny_pack.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/progress.h"

extern char** environ;

namespace dnd {
namespace {

namespace fs = std::filesystem;

// The equivalence runs' settings: the full variant, whose random choices (FSC's coin, NSC's
// sampling) are seeded per sample (model/losses.h SampleSeed), so both runs draw the same;
// BatchNorm frozen (batch statistics differ by rank); and only loss terms whose counts are the
// same for every sample of the tiny pack (40 sparse points each; smoothness over the same
// pixels; one FSC pair per sample over the same person box; 30 % of the same box for NSC; not
// the auto-masked photometric term, nor --fsc-neighbours both, which gives the end frames one
// pair and the others two), so that the mean over a global batch is the mean of its halves'
// means; 5 steps.
void UseEquivalenceSettings(TrainOptions* o) {
  o->variant = "full";
  o->fsc_neighbours = "one";
  o->weights.photometric = 0;
  o->freeze_batchnorm = true;
  o->max_steps = 5;
}

// One rank: trains the pack DND_DIST_PACK into DND_DIST_RUN for DND_DIST_EPOCHS epochs
// (resuming with DND_DIST_RESUME=1); exits 3 with the error's line on stderr when it fails.
TEST(DistributedTrainChild, DISABLED_Rank) {
  const char* pack = std::getenv("DND_DIST_PACK");
  ASSERT_NE(pack, nullptr);
  Progress::SetQuiet(true);
  TrainOptions o;
  o.pack_dir = pack;
  o.run_dir = std::getenv("DND_DIST_RUN");
  o.epochs = std::atoi(std::getenv("DND_DIST_EPOCHS"));
  o.resume = std::getenv("DND_DIST_RESUME") != nullptr;
  o.dist_timeout_s = std::atof(std::getenv("DND_DIST_TIMEOUT"));
  o.distributed = true;
  o.resnet_layers = 18;
  o.base_channels = 8;
  o.batch = std::getenv("DND_DIST_BATCH") != nullptr ? std::atoi(std::getenv("DND_DIST_BATCH")) : 2;
  if (std::getenv("DND_DIST_EQUIV") != nullptr) UseEquivalenceSettings(&o);
  o.threads = 1;
  o.workers = 1;
  o.prefetch = 1;
  o.max_depth_m = 10;
  try {
    RunTraining(o);
  } catch (const Error& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::fflush(stderr);
    std::_Exit(3);
  }
  std::fflush(stdout);
}

std::string ReadText(const fs::path& path) {
  return fs::exists(path) ? ReadFileToString(path) : std::string();
}

class DistributedTrainTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!DistributedBackendAvailable("gloo")) GTEST_SKIP() << "built without c10d Gloo";
    dir_ = fs::path(DND_BINARY_DIR) / "model_distributed_train_slow_test" /
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    WriteTinyPack(dir_ / "pack", "train", 8, 64, 64, 64, 64);
    port_ = FreePort();
  }

  // Starts rank `rank` of `world_size`; its stdout and stderr go to dir_/NAME.out and .err.
  pid_t Start(int rank, int world_size, const std::string& name,
              const std::map<std::string, std::string>& extra) {
    std::map<std::string, std::string> vars = {{"RANK", std::to_string(rank)},
                                               {"WORLD_SIZE", std::to_string(world_size)},
                                               {"MASTER_ADDR", "127.0.0.1"},
                                               {"MASTER_PORT", std::to_string(port_)},
                                               {"DND_DIST_PACK", (dir_ / "pack").string()},
                                               {"DND_DIST_RUN", (dir_ / "run").string()},
                                               {"DND_DIST_EPOCHS", "1"},
                                               {"DND_DIST_TIMEOUT", "20"}};
    for (const auto& [key, value] : extra) vars[key] = value;
    std::vector<std::string> env_text;
    for (char** e = environ; *e != nullptr; ++e) env_text.emplace_back(*e);
    for (const auto& [key, value] : vars) env_text.push_back(key + "=" + value);
    std::vector<char*> envp;
    for (std::string& s : env_text) envp.push_back(s.data());
    envp.push_back(nullptr);
    std::string exe = fs::read_symlink("/proc/self/exe").string();
    std::string filter = "--gtest_filter=DistributedTrainChild.DISABLED_Rank";
    std::string disabled = "--gtest_also_run_disabled_tests";
    std::vector<char*> argv = {exe.data(), filter.data(), disabled.data(), nullptr};
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    const std::string out = (dir_ / (name + ".out")).string();
    const std::string err = (dir_ / (name + ".err")).string();
    posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_addopen(&actions, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    pid_t pid = 0;
    EXPECT_EQ(posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), envp.data()), 0);
    posix_spawn_file_actions_destroy(&actions);
    return pid;
  }

  // Waits up to `seconds` for `pid`; returns its exit code, or -1 (and kills it) when it is still
  // running then, or was killed by a signal.
  static int Wait(pid_t pid, double seconds) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    int status = 0;
    while (waitpid(pid, &status, WNOHANG) == 0) {
      if (std::chrono::steady_clock::now() > deadline) {
        kill(pid, SIGKILL);
        waitpid(pid, &status, 0);
        return -1;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

  fs::path dir_;
  int port_ = 0;
};

// Two ranks train the real network (per-rank batch 2, global batch 4: 2 steps an epoch), end
// with the same weights, rank 0 writes the run, and both resume from its checkpoint.
TEST_F(DistributedTrainTest, TwoProcessesTrainCheckpointAndResume) {
  const pid_t rank1 = Start(1, 2, "rank1", {});
  const pid_t rank0 = Start(0, 2, "rank0", {});
  ASSERT_EQ(Wait(rank0, 300), 0) << ReadText(dir_ / "rank0.err");
  ASSERT_EQ(Wait(rank1, 60), 0) << ReadText(dir_ / "rank1.err");
  EXPECT_NE(ReadText(dir_ / "rank1.out").find("(gloo, rank 1 of 2): max |weight - rank 0's| = 0"),
            std::string::npos)
      << ReadText(dir_ / "rank1.out");
  const fs::path run = dir_ / "run";
  EXPECT_TRUE(fs::exists(run / "model.pt"));
  EXPECT_EQ(CountLines(run / "log.csv"), 1 + 2);
  EXPECT_EQ(ReadText(run / "checkpoint_state.json"), "{\"epoch\":1,\"step\":2}\n");
  const nlohmann::json config = ParseJsonText(ReadText(run / "config.json"), "config.json");
  EXPECT_EQ(config["distributed"]["world_size"].get<int>(), 2);
  EXPECT_EQ(config["distributed"]["global_batch"].get<int>(), 4);

  port_ = FreePort();
  const pid_t again1 = Start(1, 2, "resume1", {{"DND_DIST_EPOCHS", "2"}, {"DND_DIST_RESUME", "1"}});
  const pid_t again0 = Start(0, 2, "resume0", {{"DND_DIST_EPOCHS", "2"}, {"DND_DIST_RESUME", "1"}});
  ASSERT_EQ(Wait(again0, 300), 0) << ReadText(dir_ / "resume0.err");
  ASSERT_EQ(Wait(again1, 60), 0) << ReadText(dir_ / "resume1.err");
  EXPECT_NE(ReadText(dir_ / "resume1.err").find("after epoch 1 (step 2)"), std::string::npos);
  EXPECT_EQ(CountLines(run / "log.csv"), 1 + 4);
  EXPECT_EQ(ReadText(run / "checkpoint_state.json"), "{\"epoch\":2,\"step\":4}\n");
}

// Loads RUN/model.pt into a network of the tiny runs' shape.
DndNet LoadTinyNet(const fs::path& run) {
  NetworkOptions n;
  n.resnet_layers = 18;
  n.base_channels = 8;
  DndNet net(n);
  torch::load(net, (run / "model.pt").string());
  return net;
}

double MaxDifference(DndNet& a, DndNet& b) {
  double worst = 0;
  const std::vector<torch::Tensor> pa = a->parameters();
  const std::vector<torch::Tensor> pb = b->parameters();
  EXPECT_EQ(pa.size(), pb.size());
  for (size_t i = 0; i < pa.size() && i < pb.size(); ++i) {
    worst = std::max(worst, (pa[i] - pb[i]).abs().max().item<double>());
  }
  return worst;
}

// 2 processes with batch 2 each end 5 steps with the weights of 1 process on their two batches
// concatenated (batch 4), to 1e-5; 1 process on rank 0's half alone does not.
TEST_F(DistributedTrainTest, TwoProcessesMatchOneProcessOnTheConcatenatedBatches) {
  const std::map<std::string, std::string> equivalence = {
      {"DND_DIST_EQUIV", "1"}, {"DND_DIST_EPOCHS", "3"}, {"DND_DIST_RUN", (dir_ / "two").string()}};
  const pid_t rank1 = Start(1, 2, "rank1", equivalence);
  const pid_t rank0 = Start(0, 2, "rank0", equivalence);
  ASSERT_EQ(Wait(rank0, 300), 0) << ReadText(dir_ / "rank0.err");
  ASSERT_EQ(Wait(rank1, 60), 0) << ReadText(dir_ / "rank1.err");
  Progress::SetQuiet(true);
  TrainOptions o;
  o.pack_dir = (dir_ / "pack").string();
  o.resnet_layers = 18;
  o.base_channels = 8;
  o.epochs = 3;
  o.threads = 1;
  o.workers = 1;
  o.prefetch = 1;
  o.max_depth_m = 10;
  UseEquivalenceSettings(&o);
  for (const auto& [name, batch] : {std::pair<std::string, int>{"one", 4}, {"half", 2}}) {
    o.run_dir = (dir_ / name).string();
    o.batch = batch;
    RunTraining(o);
  }
  DndNet two = LoadTinyNet(dir_ / "two");
  DndNet one = LoadTinyNet(dir_ / "one");
  DndNet half = LoadTinyNet(dir_ / "half");
  const double difference = MaxDifference(two, one);
  std::printf("max |weight(2 x batch 2) - weight(1 x batch 4)| = %.3g\n", difference);
  EXPECT_LT(difference, 1e-5);
  EXPECT_GT(MaxDifference(half, one), 1e-5);
}

// A rank killed mid-training: the other exits with one line naming itself within the timeout.
TEST_F(DistributedTrainTest, ARankThatDiesMakesTheOtherExit) {
  const std::map<std::string, std::string> long_run = {{"DND_DIST_EPOCHS", "200"},
                                                       {"DND_DIST_TIMEOUT", "15"}};
  const pid_t rank1 = Start(1, 2, "rank1", long_run);
  const pid_t rank0 = Start(0, 2, "rank0", long_run);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(240);
  while (CountLines(dir_ / "run" / "log.csv") < 3 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_GE(CountLines(dir_ / "run" / "log.csv"), 3) << ReadText(dir_ / "rank0.err");
  kill(rank1, SIGKILL);
  EXPECT_EQ(Wait(rank1, 10), -1);
  const auto killed = std::chrono::steady_clock::now();
  EXPECT_EQ(Wait(rank0, 60), 3) << "rank 0 did not fail after rank 1 died";
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - killed).count();
  EXPECT_LT(seconds, 40.0);
  EXPECT_NE(ReadText(dir_ / "rank0.err").find("distributed (gloo, rank 0 of 2): "),
            std::string::npos)
      << ReadText(dir_ / "rank0.err");
}

// A rank that never arrives: rank 0 gives up after --dist-timeout with one line.
TEST_F(DistributedTrainTest, ARankThatNeverArrivesTimesOut) {
  const pid_t rank0 = Start(0, 2, "rank0", {{"DND_DIST_TIMEOUT", "2"}});
  EXPECT_EQ(Wait(rank0, 60), 3);
  const std::string err = ReadText(dir_ / "rank0.err");
  EXPECT_NE(err.find("distributed (gloo, rank 0 of 2): the rendezvous of 2 ranks at 127.0.0.1:"),
            std::string::npos)
      << err;
  EXPECT_FALSE(fs::exists(dir_ / "run" / "log.csv"));
}

}  // namespace
}  // namespace dnd
