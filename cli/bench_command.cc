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
  if (args[0].rfind("-", 0) == 0) Fail("unknown option ", args[0], " (see --help)");
  const BenchEntry* entry = FindBench(args[0]);
  if (entry == nullptr) {
    std::string names;
    for (const BenchEntry& known : BenchTable())
      names += (names.empty() ? "" : ", ") + std::string(known.name);
    Fail("bench: '", args[0], "' is not one of ", names, " (see dnd bench --help)");
  }
  return entry->run(std::vector<std::string>(args.begin() + 1, args.end()));
}

}  // namespace dnd
