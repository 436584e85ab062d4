#include <cstdio>

#include "benchmark/baselines/completion.h"
#include "benchmark/baselines/run_baseline.h"
#include "cli/commands.h"
#include "util/option_parser.h"
#include "util/string_util.h"

namespace dnd {

int RunBaselineCommand(const CommandArgs& args) {
  BaselineRunOptions options;
  std::string split, out;
  std::vector<std::string> names;
  for (const BaselineMethod& method : BaselineMethods()) names.push_back(method.name);
  OptionParser parser("dnd baseline --method NAME --split SPLIT --out PRED [--partition test]",
                      "Run a classical depth-completion baseline on a split's sparse depth and "
                      "write predictions named by frame id (float32 TIFF, pred.json kind "
                      "metric_depth) for dnd eval.");
  parser.AddChoice("method", &options.method, names, "The baseline.", true);
  parser.AddString("split", &split, "The split folder.", true);
  parser.AddString("out", &out, "Prediction folder to write.", true);
  parser.AddChoice("partition", &options.partition, {"test", "train", "all"},
                   "The frames to predict.");
  parser.AddString("sparse-variant", &options.sparse_variant,
                   "Use this sparse variant of split.json instead of the default sparse files.");
  parser.AddInt("threads", &options.threads, "Threads over frames (0: all cores).");
  if (!parser.Parse(args)) return 0;
  options.split_dir = split;
  options.out_dir = out;
  const BaselineRunSummary summary = RunBaselineOnSplit(options);
  std::printf("%s: %lld of %lld frames written to %s in %.1f s (%.1f ms/frame)\n",
              options.method.c_str(), static_cast<long long>(summary.written),
              static_cast<long long>(summary.frames), out.c_str(), summary.seconds,
              summary.written > 0 ? 1e3 * summary.seconds / summary.written : 0.0);
  if (summary.no_sparse + summary.empty_sparse > 0) {
    std::vector<std::string> shown(
        summary.skipped_ids.begin(),
        summary.skipped_ids.begin() + std::min<size_t>(10, summary.skipped_ids.size()));
    std::printf("  no prediction: %lld without sparse file, %lld with no sparse point (%s%s)\n",
                static_cast<long long>(summary.no_sparse),
                static_cast<long long>(summary.empty_sparse), Join(shown, ", ").c_str(),
                summary.skipped_ids.size() > 10 ? ", ..." : "");
  }
  if (summary.written == 0) {
    std::fprintf(stderr, "error: %s: no frame had sparse input; nothing written\n", split.c_str());
    return 1;
  }
  return 0;
}

}  // namespace dnd
