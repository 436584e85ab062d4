#include "benchmark/bench_registry.h"

namespace dnd {

const std::vector<BenchEntry>& BenchTable() {
  static const std::vector<BenchEntry> table = {
#ifndef DND_NO_REPORT_BENCH
      {"report", "dnd report seconds and MB for a generated split and the classical fills",
       RunReportBench},
#endif
      {"eval", "metric kernel Mpixel/s, end-to-end images/s, NumPy side by side", RunEvalBench},
      {"chain", "the demo's chain stage by stage (wall, CPU, peak RSS, throughput) beside its peers",
       RunChainBench},
      {"ipbasic", "IP-Basic (and other baselines) ms/image at 640x480 and 1024x768",
       RunIpBasicBench},
  };
  return table;
}

const BenchEntry* FindBench(const std::string& name) {
  for (const BenchEntry& entry : BenchTable()) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

}  // namespace dnd
