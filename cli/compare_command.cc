#include <cstdio>

#include "cli/commands.h"
#include "metrics/compare.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"

namespace dnd {

int RunCompareCommand(const CommandArgs& args) {
  std::string a_path, b_path, out;
  int bootstrap = 1000;
  int64_t seed = 0;
  OptionParser parser("dnd compare A.json B.json [--out COMPARE.json]",
                      "Paired comparison of two RESULT.json files: per region and metric, "
                      "mean(B - A) over images paired by frame id with a 95 % paired bootstrap "
                      "interval. Refuses different protocols, splits or image sets.");
  parser.AddPositional("A", &a_path, "The first RESULT.json (baseline).");
  parser.AddPositional("B", &b_path, "The second RESULT.json (the method compared to A).");
  parser.AddString("out", &out, "Also write the comparison as JSON.");
  parser.AddInt("bootstrap", &bootstrap, "Bootstrap resamples.");
  parser.AddInt("seed", &seed, "Bootstrap seed.");
  if (!parser.Parse(args)) return 0;
  Check(bootstrap >= 1, "--bootstrap must be >= 1");
  Check(seed >= 0, "--seed must be >= 0");
  const EvaluationResult a = ReadResult(a_path);
  const EvaluationResult b = ReadResult(b_path);
  BootstrapOptions options;
  options.samples = bootstrap;
  options.seed = static_cast<uint64_t>(seed);
  const Comparison comparison = CompareResults(a, b, options);
  std::printf("%s", FormatComparison(comparison).c_str());
  if (!out.empty()) {
    WriteFileAtomic(out, ComparisonToJson(comparison).dump(2) + "\n");
    std::printf("wrote %s\n", out.c_str());
  }
  return 0;
}

}  // namespace dnd
