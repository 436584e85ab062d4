// `dnd train` and `dnd predict` entry points (no Torch in this header, so that cli/ compiles
// fast).
//
// A run folder RUN holds:
//   config.json          every TrainOptions value ("method": dnd | completion |
//                        supervised_mono, which `dnd predict` builds) plus the effective
//                        network and loss settings
//                        ("network": {resnet_layers, base_channels, use_depth_encoder,
//                        min_depth_m, max_depth_m}), "depth_range": {"min_source",
//                        "max_source"} (where the range came from: a flag, the pack's data, or
//                        the fallback), the pack's split_sha256 and resolution
//   provenance.json      util/provenance.h
//   log.csv              one line per step (with --distributed: the ranks' mean losses, the
//                        sums of their NSC counts, the group's images/s): step, epoch, lr,
//                        total, depth, photometric, smoothness, flow_shape, normal_scale (the
//                        weighted terms' unweighted values), images_per_s, nsc_people and
//                        nsc_active_people (person instances in the batch, and those whose patch B
//                        met the ground: NSC had a target), nsc_epoch_people_share and
//                        nsc_epoch_step_share (over the epoch so far: active / people, and steps
//                        with an active person; an epoch's last line holds the epoch's shares),
//                        nsc_bounded_people (instances cut by the bottom edge that got --nsc-cut
//                        bound's upper bound); 0 without NSC
//   checkpoint_model_stepN.pt, checkpoint_optimizer_stepN.pt, checkpoint_state.json
//                        ({"epoch": epochs done, "step": N, the steps done}): written at the end
//                        of every epoch, each file to a temporary name and renamed; the state
//                        file last, which commits the checkpoint, and then the older steps'
//                        files are removed, so a killed run always leaves a state whose N names
//                        two complete files; --resume continues from them (log.csv's lines
//                        after the checkpoint's step, from a killed run, are dropped and
//                        computed again)
//   rank_<r>.lock        while rank r (0 without --distributed) runs: its UnitLock
//                        (util/unit_lock.h), so that the same rank started twice refuses
//   model.pt             the final weights (torch::save of the network), read by `dnd predict`
//
// A prediction folder PRED holds a stack for `dnd eval --pred PRED/depth.npy` (the stack form
// of metrics/prediction.h):
//   depth.npy            float32 (N, H, W): predicted z-depth in metres at the split's image
//                        resolution (upsampled from the network's size as "upsampling" says)
//   pred.json            {"kind": "metric_depth" | "relative_depth" (ph-only: median-scaled by
//                        `dnd eval`), "format": "npy", "method": "dnd-<variant>" (or the
//                        run's --method: "completion", "supervised_mono"), "training_method":
//                        the run's --method, "file": "depth.npy", "frame_ids": [N ids, slice
//                        order of depth.npy],
//                        "split_hash" and "split_sha256": SplitHash() of the split the test pack
//                        was made from, "width", "height", "variant", "model": RUN,
//                        "depth_range_m": [min, max] of the network's output,
//                        "share_at_min_depth" / "share_at_max_depth": the share of depth.npy's
//                        pixels within 1 % of either end of that range, "network_size":
//                        [w, h] the network ran at, "upsampling": "none" (it ran at the split's
//                        size), "bilinear" or the guided upsampler's description}
//   provenance.json
#pragma once

#include <cstdint>
#include <functional>
#include <string>

namespace dnd {

// Weights of the loss terms in L_total, for the default mean reduction. Chosen by the
// coordinate grid search of model/bench/grid_search.sh on a synthetic validation split
// (README, "The DnD reference method"): lambda_d 1 beat 0.1 and 0.01; the other terms kept
// their starting values, which beat x0.1 and x10.
struct LossWeights {
  double depth = 1.0;         // lambda_d (the paper, with its reduction: 0.001)
  double photometric = 1.0;   // lambda_p (paper: 1)
  double smoothness = 0.001;  // lambda_s (paper: 0.3)
  double flow_shape = 0.1;    // lambda_f (paper: 0.1)
  double normal_scale = 0.1;  // lambda_n (paper: 0.001)
};

// Everything `dnd train` takes.
struct TrainOptions {
  std::string pack_dir;
  std::string run_dir;
  // dnd (the reference method) | completion | supervised_mono: the learned baselines of
  // model/baseline_networks.h, trained with L1 on the pack's sparse depth alone (the loss
  // weights, --variant and --preset are DnD's and refused or unused for them).
  std::string method = "dnd";
  // completion: the share of each sample's sparse points held out of the network's input
  // (seeded per sample and step); the loss covers every point, held out or not.
  double holdout_share = 0.5;
  // full | no-fsc | no-nsc | no-fsc-nsc | ph-only (dnd only).
  std::string variant = "full";
  int epochs = 20;
  int batch = 4;
  std::string device = "cpu";
  int64_t seed = 0;
  double learning_rate = 1e-4;
  // RGB encoder: ResNet 34 (paper) or 18 (CPU runs); base width 64 (tests use less).
  int resnet_layers = 34;
  int base_channels = 64;
  // Initial weights: a finished run folder (every weight of its model.pt, model/run_weights.h;
  // its depth range is the default of min/max_depth_m) or ImageNet weights for the RGB encoder
  // (model/network.h SaveEncoderWeights format).
  std::string init_weights;
  // Output depth range in metres; -1 derives it from the pack (model/depth_range.h).
  double min_depth_m = -1;
  double max_depth_m = -1;
  // mean (default) | paper (sums scaled to 1024x768, to use with --paper-weights).
  std::string loss_reduction = "mean";
  // Use the paper's weights (0.001, 1, 0.3, 0.1, 0.001) instead of the defaults.
  bool paper_weights = false;
  LossWeights weights;
  // "none" (every setting as given) | "paper": the paper's settings, overriding the flags below
  // that differ from it: --loss-reduction paper, --paper-weights, --depth-loss l1,
  // --sparse-input range, --nsc-mode paper, --nsc-ground normals, --nsc-cut skip,
  // --fsc-neighbours both, --fsc-gradient after-warp.
  std::string preset = "none";
  // L_d: l1 (metres, the paper) | log (|ln D - ln D*|, model/losses.h DepthLossKind).
  std::string depth_loss = "l1";
  // The depth encoder's view of the sparse input: range (paper) | log (model/network.h).
  std::string sparse_input = "range";
  // NSC ground labelling: paper (up = (0, -1, 0), 15 deg) | gravity (world_up, 8 deg).
  std::string nsc_mode = "paper";
  // NSC contact candidates: normals (pixels of B the predicted normals call ground, the paper)
  // | patch (every non-person pixel of B; model/losses.h NormalScaleOptions::require_ground).
  std::string nsc_ground = "patch";
  // People cut by the image's bottom edge: skip (the paper: no contact point in view) | bound
  // (an upper bound from the floor in the bottom rows; model/losses.h bound_cut_people).
  std::string nsc_cut = "bound";
  // Share of each person's pixels NSC samples (M' of the paper's Eq. weqk_supervision; the paper
  // tried 0.1, 0.3 and 0.5 and kept 0.3), in (0, 1]; model/losses.h
  // NormalScaleOptions::sample_fraction. --preset paper leaves it (its 0.3 is the default).
  double nsc_sample_ratio = 0.3;
  // FSC's neighbours: one (a per-sample coin picks t-1 or t+1, one extra forward image per
  // sample) | both (every valid neighbour, L_f the mean over the union of the pairs' M; the
  // paper).
  std::string fsc_neighbours = "one";
  // Where L_f takes the neighbour's gradient: after-warp (of the flow-warped map, the paper) |
  // before-warp (in t', then sampled through the flow; model/losses.h FlowGradient).
  std::string fsc_gradient = "after-warp";
  // Run the network in channels-last memory format (weights and inputs).
  bool channels_last = false;
  // Ground threshold in degrees; < 0 picks the mode's default.
  double nsc_threshold_deg = -1;
  // Data loader worker threads and batches prefetched.
  int workers = 2;
  int prefetch = 4;
  // Torch intra-op threads (0: the number of hardware threads).
  int threads = 0;
  // Stop after this many steps (-1: no limit) or minutes (-1: no limit); a checkpoint is
  // written either way.
  int64_t max_steps = -1;
  double max_minutes = -1;
  // Continue from RUN's checkpoint.
  bool resume = false;
  // BatchNorm layers normalise with their running statistics (left at their start) instead of
  // the batch's, and do not update them; their scale and shift still train. For small batches
  // per rank, and for comparing a split batch with the whole one.
  bool freeze_batchnorm = false;
  // Train as one rank of a group (model/process_group.h), the rendezvous read from the
  // environment (model/distributed_env.h): rank 0's weights are broadcast, each rank takes a
  // disjoint shard of every epoch (--batch is per rank), gradients are averaged, and only
  // rank 0 writes RUN. RUN must be on a filesystem every rank reads (for --resume).
  bool distributed = false;
  // gloo (CPU) | nccl (CUDA, where the LibTorch has it). With --device cuda (no index) each
  // rank uses the GPU of its local rank.
  std::string backend = "gloo";
  // Seconds the rendezvous and each collective wait for the other ranks.
  double dist_timeout_s = 120;

  // Throws dnd::Error naming the option for a bad value.
  void Check() const;
};

// What a training run did.
struct TrainSummary {
  int64_t steps = 0;
  int epochs_done = 0;
  double images_per_s = 0;
  double last_total_loss = 0;
};

// Trains on a pack and writes RUN (see above). Throws dnd::Error for a bad pack or options,
// and refuses a pack with ground truth (pack/pack_format.h ReadPack).
TrainSummary RunTraining(const TrainOptions& options);

// Upsamples one predicted map from the network's size to the split's: `inverse_depth_in`
// (1/m, in_w x in_h, row-major) of the frame `frame_id` of the test pack's split into
// `depth_out` (metres, out_w x out_h). `dnd predict` passes one guided by the frame's RGB
// (benchmark/baselines/joint_bilateral_upsample.h); without one the inverse depth is upsampled
// bilinearly.
using DepthUpsampler = std::function<void(const std::string& frame_id, int64_t in_w, int64_t in_h,
                                          const float* inverse_depth_in, int64_t out_w,
                                          int64_t out_h, float* depth_out)>;

// Refines a prediction in place at the split's size (`depth_inout`, metres, width x height,
// row-major), e.g. anchoring it to the frame's sparse input
// (benchmark/baselines/sparse_anchor.h).
using DepthRefiner = std::function<void(const std::string& frame_id, int64_t width,
                                        int64_t height, float* depth_inout)>;

// Everything `dnd predict` takes.
struct PredictOptions {
  std::string model_dir;
  std::string pack_dir;
  std::string out_dir;
  std::string device = "cpu";
  int threads = 0;
  // The network's input size: "pack" (the test pack's resolution), "train" (the training
  // resolution), "full" (the split's image size, each side rounded to the nearest multiple of
  // 32) or "WxH" (multiples of 32). Inputs are resized from the test pack when it differs: RGB
  // area-averaged (bilinear when enlarging), sparse points moved to the pixel they fall in.
  std::string predict_size = "pack";
  // Upsampling to the split's size when the network ran smaller (empty: bilinear) and its name
  // for pred.json ("upsampling").
  DepthUpsampler upsampler;
  std::string upsampler_name;
  // Applied to every frame after upsampling (empty: none) and its name for pred.json
  // ("sparse_anchor").
  DepthRefiner refiner;
  std::string refiner_name;

  // Throws dnd::Error naming the option for a bad value.
  void Check() const;
};

// What a prediction run did.
struct PredictSummary {
  int64_t frames = 0;
  double ms_per_image = 0;  // network forward and upsampling, batch 1, after one warm-up
};

// Predicts every centre frame of a test pack and writes PRED (see above).
PredictSummary RunPrediction(const PredictOptions& options);

// What the speed test measures: the network alone (forward, an L1 loss, backward, Adam step)
// on random inputs, the same work as model/bench/speed.py does in PyTorch Python.
struct SpeedTestOptions {
  int width = 256;
  int height = 192;
  int batch = 4;
  int steps = 10;
  int resnet_layers = 34;
  std::string device = "cpu";
  int threads = 0;
  // Weights and inputs in channels-last memory format (`dnd train --channels-last`).
  bool channels_last = false;
  // Inference timing resolution (batch 1).
  int infer_width = 1024;
  int infer_height = 768;
  int infer_runs = 5;
};

// Prints and returns (train images/s, inference ms/image).
std::pair<double, double> RunSpeedTest(const SpeedTestOptions& options);

}  // namespace dnd
