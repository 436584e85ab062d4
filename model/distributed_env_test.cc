#include "model/distributed_env.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <numeric>

#include "util/error.h"

namespace dnd {
namespace {

// An environment made of the given variables only.
EnvLookup Env(const std::map<std::string, std::string>& vars) {
  return [vars](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

std::string ErrorOf(const std::map<std::string, std::string>& vars) {
  try {
    ParseDistributedEnv(Env(vars));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(DistributedEnvTest, ReadsTorchrunVariables) {
  const DistributedEnv env = ParseDistributedEnv(Env({{"RANK", "3"},
                                                      {"WORLD_SIZE", "4"},
                                                      {"LOCAL_RANK", "1"},
                                                      {"MASTER_ADDR", "10.0.0.7"},
                                                      {"MASTER_PORT", "29400"}}));
  EXPECT_EQ(env.rank, 3);
  EXPECT_EQ(env.world_size, 4);
  EXPECT_EQ(env.local_rank, 1);
  EXPECT_EQ(env.master_addr, "10.0.0.7");
  EXPECT_EQ(env.master_port, 29400);
  EXPECT_EQ(env.source, "torchrun");
}

TEST(DistributedEnvTest, TorchrunWinsOverSlurmAndLocalRankDefaultsToRank) {
  const DistributedEnv env = ParseDistributedEnv(Env({{"RANK", "1"},
                                                      {"WORLD_SIZE", "2"},
                                                      {"MASTER_ADDR", "localhost"},
                                                      {"MASTER_PORT", "1234"},
                                                      {"SLURM_PROCID", "0"},
                                                      {"SLURM_NTASKS", "8"}}));
  EXPECT_EQ(env.source, "torchrun");
  EXPECT_EQ(env.world_size, 2);
  EXPECT_EQ(env.local_rank, 1);
}

TEST(DistributedEnvTest, ReadsSlurmVariablesAndTheFirstHost) {
  const DistributedEnv env =
      ParseDistributedEnv(Env({{"SLURM_PROCID", "5"},
                               {"SLURM_NTASKS", "8"},
                               {"SLURM_LOCALID", "1"},
                               {"SLURM_JOB_ID", "123456"},
                               {"SLURM_JOB_NODELIST", "gpu[07-10,12],cpu1"}}));
  EXPECT_EQ(env.source, "slurm");
  EXPECT_EQ(env.rank, 5);
  EXPECT_EQ(env.world_size, 8);
  EXPECT_EQ(env.local_rank, 1);
  EXPECT_EQ(env.master_addr, "gpu07");
  EXPECT_EQ(env.master_port, 29500 + 456);
  // MASTER_ADDR and MASTER_PORT override the node list and the job id.
  const DistributedEnv given = ParseDistributedEnv(Env({{"SLURM_PROCID", "0"},
                                                        {"SLURM_NTASKS", "2"},
                                                        {"SLURM_NODELIST", "n1"},
                                                        {"MASTER_ADDR", "head"},
                                                        {"MASTER_PORT", "4000"}}));
  EXPECT_EQ(given.master_addr, "head");
  EXPECT_EQ(given.master_port, 4000);
}

TEST(DistributedEnvTest, FirstSlurmHost) {
  EXPECT_EQ(FirstSlurmHost("node1"), "node1");
  EXPECT_EQ(FirstSlurmHost("a,b,c"), "a");
  EXPECT_EQ(FirstSlurmHost("node[003-005]"), "node003");
  EXPECT_EQ(FirstSlurmHost("node[9,11-12],x[1-2]"), "node9");
  EXPECT_EQ(FirstSlurmHost("rack[2]-n1"), "rack2-n1");
  EXPECT_THROW(FirstSlurmHost(""), Error);
  EXPECT_THROW(FirstSlurmHost("node[1-2"), Error);
  EXPECT_THROW(FirstSlurmHost("node[]"), Error);
  EXPECT_THROW(FirstSlurmHost("node[a-b]"), Error);
  EXPECT_THROW(FirstSlurmHost("[1-2]"), Error);
}

TEST(DistributedEnvTest, BadEnvironmentsNameTheVariable) {
  EXPECT_NE(ErrorOf({}).find("no rendezvous"), std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}).find("WORLD_SIZE"),
            std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "x"}, {"WORLD_SIZE", "2"}}).find("RANK must be an integer"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}})
          .find("rank must be in 0..1, got 2"),
      std::string::npos);
  EXPECT_NE(ErrorOf({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_PORT", "1"}}).find("MASTER_ADDR"),
            std::string::npos);
  EXPECT_NE(
      ErrorOf({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "70000"}})
          .find("master port"),
      std::string::npos);
  EXPECT_NE(ErrorOf({{"SLURM_PROCID", "0"}, {"SLURM_NTASKS", "2"}}).find("SLURM_JOB_NODELIST"),
            std::string::npos);
}

TEST(DistributedEnvTest, ShardsAreDisjointAndConcatenateToTheGlobalBatches) {
  std::vector<int64_t> order(23);
  std::iota(order.begin(), order.end(), 100);
  const std::vector<std::vector<int64_t>> global = ShardBatches(order, 6, 0, 1);
  ASSERT_EQ(global.size(), 3u);  // 23 / 6; the tail of 5 is dropped
  std::vector<int64_t> seen;
  for (int rank = 0; rank < 3; ++rank) {
    const std::vector<std::vector<int64_t>> shard = ShardBatches(order, 2, rank, 3);
    ASSERT_EQ(shard.size(), global.size());
    for (size_t s = 0; s < shard.size(); ++s) {
      ASSERT_EQ(shard[s].size(), 2u);
      for (int k = 0; k < 2; ++k) {
        EXPECT_EQ(shard[s][k], global[s][rank * 2 + k]);
        seen.push_back(shard[s][k]);
      }
    }
  }
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end());
  EXPECT_EQ(seen.size(), 18u);
  EXPECT_THROW(ShardBatches(order, 2, 3, 3), Error);
}

}  // namespace
}  // namespace dnd
