#include "cli/commands.h"
#include "model/trainer.h"
#include "util/option_parser.h"
#include "util/progress.h"

namespace dnd {

int RunPredictCommand(const CommandArgs& args) {
  PredictOptions o;
  bool quiet = false;
  OptionParser parser("dnd predict --model RUN --pack TEST_PACK --out PRED [--device D]",
                      "Predict depth for every frame of a test pack, upsampled to the split's "
                      "image size; writes depth.npy and pred.json for `dnd eval`.");
  parser.AddString("model", &o.model_dir, "Run folder of `dnd train` (config.json, model.pt).");
  parser.AddString("pack", &o.pack_dir, "Test pack from `dnd pack --partition test`.");
  parser.AddString("out", &o.out_dir, "Prediction folder to write.");
  parser.AddString("device", &o.device, "cpu | cuda | cuda:N.");
  parser.AddInt("threads", &o.threads, "Torch threads (0: all cores).");
  parser.AddFlag("quiet", &quiet, "No progress display.");
  if (!parser.Parse(args)) return 0;
  if (quiet) Progress::SetQuiet(true);
  RunPrediction(o);
  return 0;
}

}  // namespace dnd
