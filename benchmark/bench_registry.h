// Named speed benchmarks run by `dnd bench NAME [options]`.
//
// To add one: write `int RunXxxBench(const std::vector<std::string>& args)` (parse args with
// OptionParser, print a short table, return the exit code), declare it here and add a line to
// BenchTable() in bench_registry.cc.
#pragma once

#include <string>
#include <vector>

namespace dnd {

// One benchmark: its name, a one-line summary and its entry point.
struct BenchEntry {
  const char* name;
  const char* summary;
  int (*run)(const std::vector<std::string>& args);
};

// Returns every benchmark of this build.
const std::vector<BenchEntry>& BenchTable();

// Returns the benchmark called `name`, or null.
const BenchEntry* FindBench(const std::string& name);

// Metric kernel Mpixel/s, end-to-end images/s and the NumPy side-by-side (benchmark/eval_bench.cc).
int RunEvalBench(const std::vector<std::string>& args);

// IP-Basic (and the other baselines) ms/image at 640x480 and 1024x768
// (benchmark/ipbasic_bench.cc).
int RunIpBasicBench(const std::vector<std::string>& args);

// `dnd report` wall time and folder size for a generated split and the classical fills
// (benchmark/report_bench.cc).
int RunReportBench(const std::vector<std::string>& args);

// The demo's chain on a generated capture, stage by stage, with its peers in the same run
// (benchmark/chain_bench.cc).
int RunChainBench(const std::vector<std::string>& args);

}  // namespace dnd
