#include <cstdio>

#include "benchmark/bench_registry.h"
#include "cli/commands.h"
#include "util/error.h"

namespace dnd {

int RunBenchCommand(const CommandArgs& args) {
  auto list = []() {
    std::printf("usage: dnd bench NAME [options]   (dnd bench NAME --help)\n\nbenchmarks:\n");
    for (const BenchEntry& entry : BenchTable()) {
      std::printf("  %-10s %s\n", entry.name, entry.summary);
    }
  };
  if (args.empty() || args[0] == "--help" || args[0] == "-h") {
    list();
    return args.empty() ? 1 : 0;
  }
  const BenchEntry* entry = FindBench(args[0]);
  if (entry == nullptr) {
    list();
    Fail("unknown benchmark '", args[0], "'");
  }
  return entry->run(std::vector<std::string>(args.begin() + 1, args.end()));
}

}  // namespace dnd
