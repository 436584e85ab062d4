#include "model/process_group.h"

#include <gtest/gtest.h>
#include <torch/torch.h>

#include <chrono>
#include <future>
#include <thread>

#include "model/testing/test_helpers.h"
#include "util/error.h"

namespace dnd {
namespace {

DistributedEnv LocalEnv(int rank, int world_size, int port) {
  DistributedEnv env;
  env.rank = rank;
  env.world_size = world_size;
  env.local_rank = rank;
  env.master_addr = "127.0.0.1";
  env.master_port = port;
  env.source = "test";
  return env;
}

// A network without BatchNorm, so that a batch split over ranks computes what the whole batch
// does in one process.
torch::nn::Sequential SmallNet(uint64_t seed) {
  torch::manual_seed(seed);
  return torch::nn::Sequential(torch::nn::Conv2d(torch::nn::Conv2dOptions(3, 6, 3).padding(1)),
                               torch::nn::ReLU(),
                               torch::nn::Conv2d(torch::nn::Conv2dOptions(6, 1, 3).padding(1)));
}

// Trains `net` for `inputs.size()` Adam steps, each on samples [first, first + count) of that
// step's batch; the loss is the mean over the samples of each sample's mean squared error.
void Train(torch::nn::Sequential& net, const std::vector<torch::Tensor>& inputs,
           const std::vector<torch::Tensor>& targets, int64_t first, int64_t count,
           DistributedGroup* group) {
  torch::optim::Adam adam(net->parameters(), torch::optim::AdamOptions(1e-2));
  for (size_t s = 0; s < inputs.size(); ++s) {
    adam.zero_grad();
    const torch::Tensor x = inputs[s].narrow(0, first, count);
    const torch::Tensor y = targets[s].narrow(0, first, count);
    const torch::Tensor loss = (net->forward(x) - y).pow(2).mean({1, 2, 3}).mean();
    loss.backward();
    if (group != nullptr) group->AverageGradients(net->parameters());
    adam.step();
  }
}

double MaxDifference(torch::nn::Sequential& a, torch::nn::Sequential& b) {
  double worst = 0;
  const std::vector<torch::Tensor> pa = a->parameters();
  const std::vector<torch::Tensor> pb = b->parameters();
  for (size_t i = 0; i < pa.size(); ++i) {
    worst = std::max(worst, (pa[i] - pb[i]).abs().max().item<double>());
  }
  return worst;
}

class ProcessGroupTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!DistributedBackendAvailable("gloo")) GTEST_SKIP() << "built without c10d Gloo";
    torch::set_num_threads(1);
  }
};

// Two ranks (threads here, each with its own TCPStore client and Gloo group) that start from
// different initialisations end with rank 0's start trained on the global batches: the same
// weights on both, and those of one process training on the concatenated batches.
TEST_F(ProcessGroupTest, TwoRanksMatchOneProcessOnTheGlobalBatch) {
  torch::manual_seed(7);
  std::vector<torch::Tensor> inputs, targets;
  for (int s = 0; s < 5; ++s) {
    inputs.push_back(torch::rand({4, 3, 8, 8}));
    targets.push_back(torch::rand({4, 1, 8, 8}));
  }
  torch::nn::Sequential reference = SmallNet(1);
  Train(reference, inputs, targets, 0, 4, nullptr);

  const int port = FreePort();
  std::vector<torch::nn::Sequential> nets = {SmallNet(1), SmallNet(99)};
  ASSERT_GT(MaxDifference(nets[0], nets[1]), 1e-3);  // rank 1 starts elsewhere
  std::vector<double> difference_from_zero(2, -1);
  auto rank_main = [&](int rank) {
    try {
      DistributedGroupOptions options;
      options.timeout_s = 30;
      options.bucket_bytes = 1024;  // several buckets
      const std::unique_ptr<DistributedGroup> group =
          DistributedGroup::Connect(LocalEnv(rank, 2, port), options);
      std::vector<torch::Tensor> parameters = nets[rank]->parameters();
      group->BroadcastFromRankZero(parameters);
      Train(nets[rank], inputs, targets, 2 * rank, 2, group.get());
      difference_from_zero[rank] = group->MaxDifferenceFromRankZero(nets[rank]->parameters());
      EXPECT_EQ(group->SumAcrossRanks({1.0, static_cast<double>(rank)}),
                (std::vector<double>{2.0, 1.0}));
    } catch (const std::exception& e) {
      ADD_FAILURE() << "rank " << rank << ": " << e.what();
    }
  };
  std::thread rank1(rank_main, 1);
  rank_main(0);
  rank1.join();
  EXPECT_EQ(difference_from_zero[0], 0.0);
  EXPECT_EQ(difference_from_zero[1], 0.0);
  EXPECT_EQ(MaxDifference(nets[0], nets[1]), 0.0);
  EXPECT_LT(MaxDifference(nets[0], reference), 1e-5);
  // The test can fail: without the all-reduce, rank 0 alone on its half drifts away.
  torch::nn::Sequential alone = SmallNet(1);
  Train(alone, inputs, targets, 0, 2, nullptr);
  EXPECT_GT(MaxDifference(alone, reference), 1e-4);
}

// A rank that never arrives: the others fail within the timeout with one line naming the rank
// and the step, instead of waiting for Gloo's 30 minutes.
TEST_F(ProcessGroupTest, ARankThatNeverArrivesTimesOutWithOneLine) {
  DistributedGroupOptions options;
  options.timeout_s = 1.5;
  for (int rank : {0, 1}) {
    const auto start = std::chrono::steady_clock::now();
    std::string message;
    try {
      DistributedGroup::Connect(LocalEnv(rank, 2, FreePort()), options);
    } catch (const Error& e) {
      message = e.what();
    }
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_NE(message.find("distributed (gloo, rank " + std::to_string(rank) + " of 2)"),
              std::string::npos)
        << message;
    EXPECT_NE(message.find("rendezvous"), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
    EXPECT_LT(seconds, 20.0);
  }
}

// A rank that leaves mid-training: the other's next all-reduce fails with one line, never hangs.
TEST_F(ProcessGroupTest, ARankThatDiesMakesTheOtherFail) {
  const int port = FreePort();
  DistributedGroupOptions options;
  options.timeout_s = 5;
  std::promise<void> rank1_left;
  std::thread rank1([&] {
    std::unique_ptr<DistributedGroup> group =
        DistributedGroup::Connect(LocalEnv(1, 2, port), options);
    group.reset();  // its sockets close, as when the process dies
    rank1_left.set_value();
  });
  const std::unique_ptr<DistributedGroup> group =
      DistributedGroup::Connect(LocalEnv(0, 2, port), options);
  rank1_left.get_future().wait();
  torch::Tensor weight = torch::ones({16}, torch::requires_grad());
  weight.mutable_grad() = torch::ones({16});
  const auto start = std::chrono::steady_clock::now();
  std::string message;
  try {
    group->AverageGradients({weight});
  } catch (const Error& e) {
    message = e.what();
  }
  rank1.join();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_NE(message.find("distributed (gloo, rank 0 of 2): all-reducing the gradients failed"),
            std::string::npos)
      << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  EXPECT_LT(seconds, 20.0);
}

TEST(ProcessGroupOptionsTest, RefusesBadOptionsAndMissingBackends) {
  DistributedGroupOptions options;
  options.backend = "mpi";
  EXPECT_THROW(options.Check(), Error);
  options.backend = "gloo";
  options.timeout_s = 0;
  EXPECT_THROW(options.Check(), Error);
  if (!DistributedBackendAvailable("nccl")) {
    options.timeout_s = 1;
    options.backend = "nccl";
    try {
      DistributedGroup::Connect(LocalEnv(0, 1, 29999), options);
      ADD_FAILURE() << "--backend nccl connected without NCCL";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--backend nccl"), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace dnd
