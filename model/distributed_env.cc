#include "model/distributed_env.h"

#include <cstdlib>
#include <optional>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {
namespace {

// The integer value of `name`, nullopt when unset; throws dnd::Error when set but not an integer.
std::optional<int64_t> IntVariable(const EnvLookup& lookup, const char* name) {
  const char* text = lookup(name);
  if (text == nullptr || *text == '\0') return std::nullopt;
  const std::optional<int64_t> value = ParseInt64(text);
  Check(value.has_value(), "--distributed: ", name, " must be an integer, got '", text, "'");
  return value;
}

int64_t RequiredInt(const EnvLookup& lookup, const char* name, const char* context) {
  const std::optional<int64_t> value = IntVariable(lookup, name);
  Check(value.has_value(), "--distributed: ", name, " is not set (", context, ")");
  return *value;
}

std::string StringVariable(const EnvLookup& lookup, const char* name) {
  const char* text = lookup(name);
  return text == nullptr ? std::string() : std::string(text);
}

}  // namespace

std::string FirstSlurmHost(const std::string& nodelist) {
  Check(!nodelist.empty(), "SLURM_JOB_NODELIST is empty");
  // The first entry ends at the first comma outside brackets.
  size_t end = 0;
  int depth = 0;
  for (; end < nodelist.size(); ++end) {
    const char c = nodelist[end];
    if (c == '[') ++depth;
    if (c == ']') --depth;
    Check(depth == 0 || depth == 1, "SLURM_JOB_NODELIST '", nodelist, "': unbalanced brackets");
    if (c == ',' && depth == 0) break;
  }
  Check(depth == 0, "SLURM_JOB_NODELIST '", nodelist, "': unbalanced brackets");
  const std::string entry = nodelist.substr(0, end);
  const size_t open = entry.find('[');
  if (open == std::string::npos) {
    Check(!entry.empty(), "SLURM_JOB_NODELIST '", nodelist, "': empty first host");
    return entry;
  }
  const size_t close = entry.find(']', open);
  Check(open > 0 && close != std::string::npos && close > open + 1, "SLURM_JOB_NODELIST '",
        nodelist, "': malformed range");
  // The first item of the bracket ("03-05" or "9"), its first number keeping its zero padding.
  const std::string range = entry.substr(open + 1, close - open - 1);
  const std::string first = range.substr(0, range.find_first_of(",-"));
  Check(!first.empty() && first.find_first_not_of("0123456789") == std::string::npos,
        "SLURM_JOB_NODELIST '", nodelist, "': malformed range");
  return entry.substr(0, open) + first + entry.substr(close + 1);
}

DistributedEnv ParseDistributedEnv(const EnvLookup& given) {
  const EnvLookup lookup =
      given ? given : [](const char* name) -> const char* { return std::getenv(name); };
  DistributedEnv env;
  const char* context = "";
  if (lookup("RANK") != nullptr || lookup("WORLD_SIZE") != nullptr) {
    env.source = "torchrun";
    context = "torchrun sets RANK, WORLD_SIZE, MASTER_ADDR and MASTER_PORT";
    env.rank = static_cast<int>(RequiredInt(lookup, "RANK", context));
    env.world_size = static_cast<int>(RequiredInt(lookup, "WORLD_SIZE", context));
    env.local_rank = static_cast<int>(IntVariable(lookup, "LOCAL_RANK").value_or(env.rank));
    env.master_addr = StringVariable(lookup, "MASTER_ADDR");
    Check(!env.master_addr.empty(), "--distributed: MASTER_ADDR is not set (", context, ")");
    env.master_port = static_cast<int>(RequiredInt(lookup, "MASTER_PORT", context));
  } else if (lookup("SLURM_PROCID") != nullptr) {
    env.source = "slurm";
    context = "srun sets SLURM_PROCID, SLURM_NTASKS, SLURM_LOCALID and SLURM_JOB_NODELIST";
    env.rank = static_cast<int>(RequiredInt(lookup, "SLURM_PROCID", context));
    env.world_size = static_cast<int>(RequiredInt(lookup, "SLURM_NTASKS", context));
    env.local_rank = static_cast<int>(IntVariable(lookup, "SLURM_LOCALID").value_or(0));
    env.master_addr = StringVariable(lookup, "MASTER_ADDR");
    if (env.master_addr.empty()) {
      std::string nodelist = StringVariable(lookup, "SLURM_JOB_NODELIST");
      if (nodelist.empty()) nodelist = StringVariable(lookup, "SLURM_NODELIST");
      Check(!nodelist.empty(), "--distributed: SLURM_JOB_NODELIST is not set (", context, ")");
      env.master_addr = FirstSlurmHost(nodelist);
    }
    const std::optional<int64_t> port = IntVariable(lookup, "MASTER_PORT");
    env.master_port = static_cast<int>(
        port ? *port : 29500 + IntVariable(lookup, "SLURM_JOB_ID").value_or(0) % 1000);
  } else {
    Fail(
        "--distributed: no rendezvous in the environment (set RANK, WORLD_SIZE, MASTER_ADDR and "
        "MASTER_PORT as torchrun does, or run under srun)");
  }
  Check(env.world_size >= 1, "--distributed: the world size must be >= 1, got ", env.world_size);
  Check(env.rank >= 0 && env.rank < env.world_size, "--distributed: the rank must be in 0..",
        env.world_size - 1, ", got ", env.rank);
  Check(env.local_rank >= 0, "--distributed: the local rank must be >= 0, got ", env.local_rank);
  Check(env.master_port >= 1 && env.master_port <= 65535,
        "--distributed: the master port must be in 1..65535, got ", env.master_port);
  return env;
}

std::vector<std::vector<int64_t>> ShardBatches(const std::vector<int64_t>& order, int64_t batch,
                                               int rank, int world_size) {
  Check(batch >= 1 && world_size >= 1 && rank >= 0 && rank < world_size, "ShardBatches: bad batch ",
        batch, ", rank ", rank, " or world size ", world_size);
  const int64_t global = batch * world_size;
  const int64_t steps = static_cast<int64_t>(order.size()) / global;
  std::vector<std::vector<int64_t>> batches;
  for (int64_t s = 0; s < steps; ++s) {
    const auto first = order.begin() + s * global + rank * batch;
    batches.emplace_back(first, first + batch);
  }
  return batches;
}

}  // namespace dnd
