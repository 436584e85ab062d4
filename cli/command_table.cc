#include "cli/command_table.h"

#include "util/error.h"

namespace dnd {

const std::vector<CommandEntry>& CommandTable() {
  static const std::vector<CommandEntry> table = {
      {"help", "List the commands, or show one command's --help.", nullptr},
      {"version", "Print the suite's version, git hash and library versions.", RunVersionCommand},
#ifdef DND_HAVE_CMD_VALIDATE
      {"validate", "Check a split folder; list each problem with its frame id.",
       RunValidateCommand},
#endif
#ifdef DND_HAVE_CMD_SYNTH
      {"synth", "Generate a synthetic crowded indoor capture in kapture / TUM format.",
       RunSynthCommand},
#endif
#ifdef DND_HAVE_CMD_INGEST_KAPTURE
      {"ingest kapture", "Turn a kapture capture into a split (COLMAP model, LiDAR ground truth).",
       RunIngestKaptureCommand},
#endif
#ifdef DND_HAVE_CMD_INGEST_TUM
      {"ingest tum", "Turn a TUM RGB-D sequence into a split (Kinect ground truth, SIFT sparse).",
       RunIngestTumCommand},
#endif
#ifdef DND_HAVE_CMD_INGEST_NYU
      {"ingest nyu", "Turn NYUv2 (labelled .mat or raw dump) into a split.", RunIngestNyuCommand},
#endif
#ifdef DND_HAVE_CMD_SUBSET
      {"subset", "Make a crowd-density subset that points into its parent split.",
       RunSubsetCommand},
#endif
#ifdef DND_HAVE_CMD_SPARSIFY
      {"sparsify", "Write a named sparse variant by uniform subsampling.", RunSparsifyCommand},
#endif
#ifdef DND_HAVE_CMD_PACK
      {"pack", "Resize a split once into training tensors (.npy shards).", RunPackCommand},
#endif
#ifdef DND_HAVE_CMD_BASELINE
      {"baseline", "Run a classical depth-completion baseline on a split.", RunBaselineCommand},
#endif
#ifdef DND_HAVE_CMD_EVAL
      {"eval", "Evaluate predictions against a split's ground truth (F, B, F+B).", RunEvalCommand},
#endif
#ifdef DND_HAVE_CMD_COMPARE
      {"compare", "Paired comparison of two evaluation results with bootstrap intervals.",
       RunCompareCommand},
#endif
#ifdef DND_HAVE_CMD_TRAIN
      {"train", "Train the DnD reference network on a pack.", RunTrainCommand},
#endif
#ifdef DND_HAVE_CMD_PREDICT
      {"predict", "Predict dense depth for a test pack with a trained run.", RunPredictCommand},
#endif
#ifdef DND_HAVE_CMD_BENCH
      {"bench", "Run a named speed benchmark.", RunBenchCommand},
#endif
#ifdef DND_HAVE_CMD_REPORT
      {"report", "Write an HTML report from evaluation results.", RunReportCommand},
#endif
#ifdef DND_HAVE_CMD_AUDIT
      {"audit gt", "Measure a split's ground truth against a synthetic capture's exact depth.",
       RunAuditGtCommand},
      {"audit sparse", "Measure a split's sparse input against a synthetic capture's exact depth.",
       RunAuditSparseCommand},
#endif
#ifdef DND_HAVE_CMD_DEMO
      {"demo", "Run the end-to-end demo on the embedded synthetic dataset.", RunDemoCommand},
#endif
  };
  return table;
}

const std::vector<std::string>& ReservedCommandNames() {
  static const std::vector<std::string> names = {
      "synth",    "ingest kapture", "ingest tum", "ingest nyu", "subset",
      "sparsify", "pack",           "baseline",   "eval",       "compare",
      "train",    "predict",        "bench",      "report",     "demo",
      "audit gt", "audit sparse"};
  return names;
}

const CommandEntry* FindCommand(const std::string& name) {
  for (const CommandEntry& entry : CommandTable()) {
    if (name == entry.name) return &entry;
  }
  return nullptr;
}

bool HasCommand(const std::string& name) {
  const CommandEntry* entry = FindCommand(name);
  return entry != nullptr && entry->run != nullptr;
}

int RunCommandByName(const std::string& name, const CommandArgs& args) {
  const CommandEntry* entry = FindCommand(name);
  if (entry == nullptr || entry->run == nullptr) {
    Fail("command '", name, "' is not part of this build");
  }
  return entry->run(args);
}

}  // namespace dnd
