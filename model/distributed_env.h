// The rendezvous of `dnd train --distributed`, read from the environment that `torchrun` or
// Slurm sets, and the shard of an epoch's shuffled order that each rank trains on. No Torch here:
// model/process_group.h connects the ranks.
//
// Variables read, in this order of preference:
//   torchrun: RANK, WORLD_SIZE, LOCAL_RANK (optional, default RANK), MASTER_ADDR, MASTER_PORT
//   Slurm:    SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID; the address is MASTER_ADDR when set,
//             else the first host of SLURM_JOB_NODELIST (SLURM_NODELIST); the port is
//             MASTER_PORT when set, else 29500 + SLURM_JOB_ID % 1000 (so that two jobs on one
//             node do not collide)
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace dnd {

// Where this process sits in the group and where the group meets.
struct DistributedEnv {
  int rank = 0;
  int world_size = 1;
  int local_rank = 0;
  std::string master_addr;
  int master_port = 0;
  // "torchrun" or "slurm": which variables it came from.
  std::string source;
};

// Returns the value of an environment variable, or nullptr when it is unset.
using EnvLookup = std::function<const char*(const char* name)>;

// Reads the rendezvous through `lookup` (std::getenv by default). Throws dnd::Error naming the
// variable for a missing or bad value, e.g. RANK >= WORLD_SIZE or a port outside 1..65535.
DistributedEnv ParseDistributedEnv(const EnvLookup& lookup = nullptr);

// The first host of a Slurm host list: "node[03-05,9],gpu1" -> "node03", "a,b" -> "a".
// Throws dnd::Error for an empty or malformed list.
std::string FirstSlurmHost(const std::string& nodelist);

// The batches of one epoch that `rank` of `world_size` trains: the shuffled `order` is cut into
// global batches of world_size * batch samples (a short tail is dropped, so every rank takes the
// same number of steps) and rank r takes samples [r * batch, (r + 1) * batch) of each. The ranks'
// shards are disjoint, and their batches concatenated in rank order are the global batches.
std::vector<std::vector<int64_t>> ShardBatches(const std::vector<int64_t>& order, int64_t batch,
                                               int rank, int world_size);

}  // namespace dnd
