#include <cstdio>

#include "cli/commands.h"
#include "model/trainer.h"
#include "util/error.h"
#include "util/option_parser.h"
#include "util/progress.h"
#include "util/string_util.h"

namespace dnd {
namespace {

// Parses "WxH" into width and height; throws dnd::Error naming the option.
void ParseSize(const std::string& text, const std::string& option, int* width, int* height) {
  const size_t x = text.find('x');
  const std::optional<int64_t> w =
      x == std::string::npos ? std::nullopt : ParseInt64(text.substr(0, x));
  const std::optional<int64_t> h =
      x == std::string::npos ? std::nullopt : ParseInt64(text.substr(x + 1));
  Check(w && h && *w > 0 && *h > 0 && *w % 32 == 0 && *h % 32 == 0, "--", option,
        " must be WxH with multiples of 32 (e.g. 256x192), got '", text, "'");
  *width = static_cast<int>(*w);
  *height = static_cast<int>(*h);
}

}  // namespace

int RunTrainCommand(const CommandArgs& args) {
  TrainOptions o;
  std::string speed_test;
  std::string infer_size = "1024x768";
  int speed_steps = 10;
  int infer_runs = 5;
  bool quiet = false;
  OptionParser parser(
      "dnd train --pack PACK --out RUN [--method dnd] [--variant full] [--epochs N] [--batch B] [--device D] "
      "[--seed S]",
      "Train the DnD network on a training pack (Adam, lr halved at half the epochs); writes "
      "config.json, log.csv, checkpoints and model.pt into RUN.");
  parser.AddString(
      "pack", &o.pack_dir,
      "Training pack from `dnd pack --partition train` (required but for --speed-test).");
  parser.AddString(
      "out", &o.run_dir,
      "Run folder to write, or to resume with --resume (required but for --speed-test).");
  parser.AddChoice("method", &o.method, {"dnd", "completion", "supervised_mono"},
                   "What to train: dnd (the reference method), or a learned baseline trained with "
                   "L1 on the pack's sparse depth: completion (RGB + sparse early fusion with "
                   "normalized convolutions, DepthComple's stand-in) or supervised_mono (RGB "
                   "only, metric; BTS's stand-in).");
  parser.AddDouble("holdout-share", &o.holdout_share,
                   "--method completion: share of each sample's sparse points held out of the "
                   "input (seeded per sample and step); the loss covers all points.");
  parser.AddChoice("variant", &o.variant, {"full", "no-fsc", "no-nsc", "no-fsc-nsc", "ph-only"},
                   "The network variant (ablations of FSC and NSC).");
  parser.AddInt("epochs", &o.epochs, "Epochs (the paper: 20; lr halved at half).");
  parser.AddInt("batch", &o.batch, "Batch size.");
  parser.AddString("device", &o.device, "cpu | cuda | cuda:N.");
  parser.AddInt("seed", &o.seed, "Seed of initialisation, shuffling, the FSC coin and NSC sampling (per sample: "
                "seed, step, frame).");
  parser.AddDouble("lr", &o.learning_rate, "Initial learning rate.");
  parser.AddInt("resnet", &o.resnet_layers, "RGB encoder: 34 (paper) or 18 (CPU runs).");
  parser.AddInt("base-channels", &o.base_channels, "Width of the first ResNet stage.");
  parser.AddString("init-weights", &o.init_weights,
                   "Initial weights: a finished run folder RUN (every weight of RUN/model.pt, e.g. "
                   "pretrained on other captures; the network must match, and RUN's depth range "
                   "is the default) or an ImageNet weights file for the RGB encoder "
                   "(model/bench/export_resnet_weights.py).");
  parser.AddDouble("min-depth", &o.min_depth_m,
                   "Smallest predictable depth in metres (-1: from the pack's data, "
                   "model/depth_range.h).");
  parser.AddDouble("max-depth", &o.max_depth_m,
                   "Largest predictable depth in metres (-1: the split's gt_valid_range_m).");
  parser.AddChoice("loss-reduction", &o.loss_reduction, {"mean", "paper"},
                   "Loss reduction (paper: sums scaled by 1024*768/(W*H)).");
  parser.AddFlag(
      "paper-weights", &o.paper_weights,
      "Use the paper's weights 0.001, 1, 0.3, 0.1, 0.001 (with --loss-reduction paper).");
  parser.AddDouble("w-depth", &o.weights.depth, "lambda_d.");
  parser.AddDouble("w-photometric", &o.weights.photometric, "lambda_p.");
  parser.AddDouble("w-smoothness", &o.weights.smoothness, "lambda_s.");
  parser.AddDouble("w-flow-shape", &o.weights.flow_shape, "lambda_f (FSC).");
  parser.AddDouble("w-normal-scale", &o.weights.normal_scale, "lambda_n (NSC).");
  parser.AddChoice("preset", &o.preset, {"none", "paper"},
                   "paper: the paper's settings (loss reduction, weights, depth loss, sparse "
                   "input, NSC, FSC), overriding those flags; none: the flags as given.");
  parser.AddChoice("depth-loss", &o.depth_loss, {"l1", "log"},
                   "L_d: l1 in metres (paper) or log (|ln D - ln D*|, relative).");
  parser.AddChoice("sparse-input", &o.sparse_input, {"range", "log"},
                   "Sparse depth as the depth encoder sees it: range (d / max depth, paper) or "
                   "log (ln d / ln 100, the same for every depth range).");
  parser.AddChoice("nsc-ground", &o.nsc_ground, {"normals", "patch"},
                   "NSC contact candidates: normals (pixels of B on predicted ground, paper) or "
                   "patch (every non-person pixel of B).");
  parser.AddChoice("nsc-cut", &o.nsc_cut, {"skip", "bound"},
                   "NSC for people cut by the bottom edge: skip (paper) or bound (no deeper than "
                   "the floor in the bottom rows beside them).");
  parser.AddDouble("nsc-sample-ratio", &o.nsc_sample_ratio,
                   "Share of each person's pixels NSC samples, in (0, 1] (the paper tried 0.1, "
                   "0.3, 0.5 and kept 0.3).");
  parser.AddChoice("fsc-neighbours", &o.fsc_neighbours, {"one", "both"},
                   "FSC pairs: one (a seeded coin per sample picks t-1 or t+1) or both (every "
                   "valid neighbour, the paper; one more forward image per sample).");
  parser.AddChoice("fsc-gradient", &o.fsc_gradient, {"after-warp", "before-warp"},
                   "L_f's neighbour gradient: of the flow-warped map (after-warp, the paper) or "
                   "taken in t' and then warped (before-warp).");
  parser.AddFlag("channels-last", &o.channels_last,
                 "Run the network in channels-last memory format (weights and inputs).");
  parser.AddChoice("nsc-mode", &o.nsc_mode, {"paper", "gravity"},
                   "NSC up direction: paper (-y of the camera, 15 deg) or gravity (world_up, 8 "
                   "deg).");
  parser.AddDouble("nsc-threshold-deg", &o.nsc_threshold_deg, "Ground threshold S_th.");
  parser.AddInt("workers", &o.workers, "Data loader threads.");
  parser.AddInt("prefetch", &o.prefetch, "Batches prepared ahead.");
  parser.AddInt("threads", &o.threads, "Torch threads (0: all cores).");
  parser.AddInt("max-steps", &o.max_steps, "Stop after this many steps in total (-1: none).");
  parser.AddDouble("max-minutes", &o.max_minutes, "Stop after this many minutes (-1: none).");
  parser.AddFlag("resume", &o.resume, "Continue from RUN's last checkpoint.");
  parser.AddFlag("freeze-batchnorm", &o.freeze_batchnorm,
                 "BatchNorm uses its running statistics (not the batch's) and does not update "
                 "them; scale and shift still train.");
  parser.AddFlag("distributed", &o.distributed,
                 "Train as one rank of a c10d group: rendezvous from RANK/WORLD_SIZE/MASTER_ADDR/"
                 "MASTER_PORT (torchrun) or SLURM_PROCID/SLURM_NTASKS (srun); --batch is per "
                 "rank; only rank 0 writes RUN.");
  parser.AddChoice("backend", &o.backend, {"gloo", "nccl"},
                   "--distributed backend: gloo (CPU) or nccl (CUDA, if the LibTorch has it).");
  parser.AddDouble("dist-timeout", &o.dist_timeout_s,
                   "Seconds the ranks wait for each other (rendezvous and every collective).");
  parser.AddFlag("quiet", &quiet, "No progress display.");
  parser.AddString("speed-test", &speed_test,
                   "WxH: only time the network (train images/s, inference ms/image) on random "
                   "data; needs no pack.");
  parser.AddString("infer-size", &infer_size, "WxH of the --speed-test inference timing.");
  parser.AddInt("speed-steps", &speed_steps, "Train steps timed by --speed-test.");
  parser.AddInt("infer-runs", &infer_runs, "Inference runs timed by --speed-test.");
  if (!parser.Parse(args)) return 0;
  if (quiet) Progress::SetQuiet(true);
  if (!speed_test.empty()) {
    SpeedTestOptions s;
    ParseSize(speed_test, "speed-test", &s.width, &s.height);
    ParseSize(infer_size, "infer-size", &s.infer_width, &s.infer_height);
    Check(speed_steps >= 1, "--speed-steps must be >= 1");
    s.steps = speed_steps;
    Check(infer_runs >= 1, "--infer-runs must be >= 1");
    s.infer_runs = infer_runs;
    s.batch = o.batch;
    s.resnet_layers = o.resnet_layers;
    s.device = o.device;
    s.threads = o.threads;
    s.channels_last = o.channels_last;
    RunSpeedTest(s);
    return 0;
  }
  RunTraining(o);
  return 0;
}

}  // namespace dnd
