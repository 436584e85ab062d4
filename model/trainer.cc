#include "model/trainer.h"

#include <torch/torch.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <numeric>
#include <optional>
#include <random>
#include <thread>
#include <vector>

#include "model/baseline_networks.h"
#include "model/batch.h"
#include "model/depth_range.h"
#include "model/distributed_env.h"
#include "model/losses.h"
#include "model/network.h"
#include "model/process_group.h"
#include "model/run_weights.h"
#include "model/torch_setup.h"
#include "pack/pack_format.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/json_fields.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"
#include "util/unit_lock.h"
#include "util/version.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

// Network, weights and reduction after the variant and --paper-weights are applied.
struct Resolved {
  NetworkOptions network;
  LossWeights weights;
  LossReduction reduction = LossReduction::kMean;
  DepthLossKind depth_loss = DepthLossKind::kL1;
  bool require_ground = true;
  bool bound_cut_people = false;
  double nsc_sample_fraction = 0.3;
  bool gravity = false;
  double threshold_deg = 15.0;
  bool fsc_both = false;
  FlowGradient fsc_gradient = FlowGradient::kAfterWarp;
  bool channels_last = false;
  // completion: the share of sparse points held out of the input (0: the input is all points).
  double holdout_share = 0;
};

// The SampleSeed stream of NSC's sampling (FSC's coin: kFlowShapeCoinStream).
constexpr uint64_t kNscSamplingStream = 2;

// What a run trains, for messages: the variant of dnd, or the baseline's method.
std::string RunName(const TrainOptions& o) { return o.method == "dnd" ? o.variant : o.method; }

// Returns the options with --preset applied (printing each setting it changed).
TrainOptions ApplyPreset(const TrainOptions& given) {
  TrainOptions o = given;
  if (o.preset != "paper") return o;
  auto set = [](const char* flag, std::string* value, const char* paper) {
    if (*value == paper) return;
    std::printf("--preset paper: --%s %s (not %s)\n", flag, paper, value->c_str());
    *value = paper;
  };
  set("loss-reduction", &o.loss_reduction, "paper");
  set("depth-loss", &o.depth_loss, "l1");
  set("sparse-input", &o.sparse_input, "range");
  set("nsc-mode", &o.nsc_mode, "paper");
  set("nsc-ground", &o.nsc_ground, "normals");
  set("nsc-cut", &o.nsc_cut, "skip");
  set("fsc-neighbours", &o.fsc_neighbours, "both");
  set("fsc-gradient", &o.fsc_gradient, "after-warp");
  if (!o.paper_weights) std::printf("--preset paper: --paper-weights\n");
  o.paper_weights = true;
  return o;
}

Resolved Resolve(const TrainOptions& options, const DepthRange& range) {
  Resolved r;
  r.network.sparse_input = options.sparse_input;
  r.depth_loss = DepthLossKindFromName(options.depth_loss);
  r.require_ground = NormalScaleRequiresGround(options.nsc_ground);
  r.bound_cut_people = NormalScaleBoundsCutPeople(options.nsc_cut);
  r.nsc_sample_fraction = options.nsc_sample_ratio;
  r.network.resnet_layers = options.resnet_layers;
  r.network.base_channels = options.base_channels;
  r.network.min_depth_m = range.min_depth_m;
  r.network.max_depth_m = range.max_depth_m;
  r.weights = options.weights;
  if (options.paper_weights) r.weights = LossWeights{0.001, 1.0, 0.3, 0.1, 0.001};
  r.reduction = LossReductionFromName(options.loss_reduction);
  r.fsc_both = options.fsc_neighbours == "both";
  r.fsc_gradient = FlowGradientFromName(options.fsc_gradient);
  r.channels_last = options.channels_last;
  const std::string& v = options.variant;
  if (v == "no-fsc" || v == "no-fsc-nsc" || v == "ph-only") r.weights.flow_shape = 0;
  if (v == "no-nsc" || v == "no-fsc-nsc" || v == "ph-only") r.weights.normal_scale = 0;
  if (v == "ph-only") {
    r.network.use_depth_encoder = false;
    r.weights.depth = 0;
  }
  if (options.method != "dnd") {  // the baselines: L_d alone
    r.weights = LossWeights{1.0, 0, 0, 0, 0};
    r.network.use_depth_encoder = options.method == "completion";
    r.holdout_share = options.method == "completion" ? options.holdout_share : 0;
  }
  r.gravity = options.nsc_mode == "gravity";
  r.threshold_deg =
      options.nsc_threshold_deg >= 0 ? options.nsc_threshold_deg : (r.gravity ? 8.0 : 15.0);
  return r;
}

nlohmann::ordered_json NetworkJson(const NetworkOptions& n) {
  return {{"resnet_layers", n.resnet_layers},
          {"base_channels", n.base_channels},
          {"use_depth_encoder", n.use_depth_encoder},
          {"min_depth_m", n.min_depth_m},
          {"max_depth_m", n.max_depth_m},
          {"sparse_input", n.sparse_input}};
}

std::string ConfigJson(const TrainOptions& o, const Resolved& r, const DepthRange& range,
                       const PackManifest& pack, int world_size) {
  nlohmann::ordered_json json;
  auto str = [&](const char* key, const std::string& value) { json[key] = value; };
  auto num = [&](const char* key, double value) { json[key] = value; };
  auto integer = [&](const char* key, int64_t value) { json[key] = value; };
  str("pack", o.pack_dir);
  str("method", o.method);
  if (o.method == "completion") num("holdout_share", o.holdout_share);
  str("variant", o.variant);
  str("kind", o.method == "dnd" && o.variant == "ph-only" ? "relative_depth" : "metric_depth");
  integer("epochs", o.epochs);
  integer("batch", o.batch);
  str("device", o.device);
  integer("seed", o.seed);
  num("learning_rate", o.learning_rate);
  str("init_weights", o.init_weights);
  str("loss_reduction", o.loss_reduction);
  str("preset", o.preset);
  str("depth_loss", o.depth_loss);
  str("nsc_ground", o.nsc_ground);
  json["freeze_batchnorm"] = o.freeze_batchnorm;
  str("nsc_cut", o.nsc_cut);
  num("nsc_sample_ratio", o.nsc_sample_ratio);
  str("fsc_neighbours", o.fsc_neighbours);
  str("fsc_gradient", o.fsc_gradient);
  json["channels_last"] = o.channels_last;
  json["weights"] = {{"depth", r.weights.depth},
                     {"photometric", r.weights.photometric},
                     {"smoothness", r.weights.smoothness},
                     {"flow_shape", r.weights.flow_shape},
                     {"normal_scale", r.weights.normal_scale}};
  str("nsc_mode", o.nsc_mode);
  num("nsc_threshold_deg", r.threshold_deg);
  integer("workers", o.workers);
  integer("prefetch", o.prefetch);
  if (o.distributed) {
    json["distributed"] = {{"world_size", world_size},
                           {"backend", o.backend},
                           {"global_batch", static_cast<int64_t>(o.batch) * world_size},
                           {"batchnorm", "per process (LibTorch has no C++ SyncBatchNorm)"}};
  }
  json["network"] = NetworkJson(r.network);
  json["depth_range"] = {{"min_source", range.min_source}, {"max_source", range.max_source}};
  str("split_sha256", pack.split_sha256);
  integer("width", pack.width);
  integer("height", pack.height);
  str("dnd_version", DndVersion());
  str("git_hash", DndGitHash());
  return DumpJsonLine(json);
}

// Unweighted values of the five terms of one step, and their weighted sum.
struct StepLosses {
  torch::Tensor total;
  double depth = 0, photometric = 0, smoothness = 0, flow_shape = 0, normal_scale = 0;
  NormalScaleStats nsc;  // people seen and with a target (0 when NSC is off)
};

LossTerm Combine(const LossTerm& a, const LossTerm& b) {
  return {a.sum + b.sum, a.count + b.count.to(a.count.scalar_type())};
}

// The step's losses; every random choice (FSC's coin, NSC's sampling) comes from SampleSeed of
// (run_seed, step, the sample's frame).
StepLosses ComputeLosses(DepthNetwork& net, const Batch& b, const Resolved& r, uint64_t run_seed,
                         int64_t step) {
  const int64_t n = b.rgb.size(0);
  const int64_t h = b.rgb.size(2);
  const int64_t w = b.rgb.size(3);
  const bool fsc = r.weights.flow_shape > 0;
  std::vector<torch::Tensor> rgb_parts = {b.rgb}, sparse_parts = {b.sparse};
  std::array<torch::Tensor, 2> fsc_rows;  // int64 rows of the batch, per neighbour
  std::array<int64_t, 2> fsc_offset = {0, 0};
  if (fsc) {
    const std::array<std::vector<int64_t>, 2> rows = FlowShapePairs(b, r.fsc_both, run_seed, step);
    int64_t offset = n;
    for (int k = 0; k < 2; ++k) {
      fsc_rows[k] = torch::tensor(rows[k], torch::kLong).to(b.rgb.device());
      fsc_offset[k] = offset;
      offset += static_cast<int64_t>(rows[k].size());
      if (rows[k].empty()) continue;
      rgb_parts.push_back(b.nb_rgb[k].index_select(0, fsc_rows[k]));
      sparse_parts.push_back(b.nb_sparse[k].index_select(0, fsc_rows[k]));
    }
  }
  torch::Tensor rgb_in = torch::cat(rgb_parts);
  if (r.holdout_share > 0) {  // completion: hide a seeded share of the points from the input
    std::vector<uint64_t> seeds;
    for (int64_t frame : b.frames) seeds.push_back(SampleSeed(run_seed, step, frame, kHoldoutStream));
    sparse_parts[0] = HoldOutSparse(b.sparse, r.holdout_share, seeds).input;
  }
  torch::Tensor sparse_in = torch::cat(sparse_parts);
  if (r.channels_last) {
    rgb_in = rgb_in.contiguous(at::MemoryFormat::ChannelsLast);
    sparse_in = sparse_in.contiguous(at::MemoryFormat::ChannelsLast);
  }
  const std::vector<torch::Tensor> outputs = net.forward(rgb_in, sparse_in);
  std::vector<torch::Tensor> inv;
  for (const torch::Tensor& o : outputs) inv.push_back(o.narrow(0, 0, n));
  const torch::Tensor depth0 = 1.0 / UpsampleTo(inv[0], h, w);
  const torch::Tensor person = b.instances > 0;
  StepLosses out;
  out.total = torch::zeros({}, b.rgb.options());
  // paper_mean: L_ph and L_f, which the paper reduces by a mean (model/losses.h).
  auto add = [&](double weight, const LossTerm& term, double* value, bool paper_mean = false) {
    const torch::Tensor reduced = term.Reduce(r.reduction, w, h, paper_mean);
    *value = reduced.item<double>();
    if (weight > 0) out.total = out.total + weight * reduced;
  };
  if (r.weights.depth > 0) {
    LossTerm term = SparseDepthLoss(1.0 / UpsampleTo(inv[0], h, w), b.sparse, r.depth_loss);
    for (size_t s = 1; s < inv.size(); ++s) {
      term = Combine(term, SparseDepthLoss(1.0 / UpsampleTo(inv[s], h, w), b.sparse, r.depth_loss));
    }
    add(r.weights.depth, term, &out.depth);
  }
  if (r.weights.photometric > 0) {
    add(r.weights.photometric,
        PhotometricLoss(inv, b.rgb, {b.nb_rgb[0], b.nb_rgb[1]}, {b.tp_from_t[0], b.tp_from_t[1]},
                        {b.nb_valid[0], b.nb_valid[1]}, b.intrinsics),
        &out.photometric, /*paper_mean=*/true);
  }
  if (r.weights.smoothness > 0) {
    add(r.weights.smoothness, SmoothnessLoss(inv, b.rgb, person), &out.smoothness);
  }
  if (fsc) {
    // L_f pooled over every (centre, neighbour) pair: the mean over the union of their M.
    LossTerm term{torch::zeros({}, b.rgb.options()), torch::zeros({}, b.rgb.options())};
    for (int k = 0; k < 2; ++k) {
      const int64_t pairs = fsc_rows[k].size(0);
      if (pairs == 0) continue;
      const torch::Tensor& rows = fsc_rows[k];
      term = Combine(
          term,
          FlowShapeLoss(inv[0].index_select(0, rows), outputs[0].narrow(0, fsc_offset[k], pairs),
                        b.flow[k].index_select(0, rows), person.index_select(0, rows),
                        b.nb_instances[k].index_select(0, rows) > 0,
                        torch::ones({pairs}, torch::kBool).to(b.rgb.device()), r.fsc_gradient));
    }
    add(r.weights.flow_shape, term, &out.flow_shape, /*paper_mean=*/true);
  }
  if (r.weights.normal_scale > 0) {
    const torch::Tensor normals = SurfaceNormals(depth0, b.intrinsics);
    torch::Tensor up = b.cam_up;
    if (!r.gravity) {
      up = torch::tensor({0.0f, -1.0f, 0.0f}, b.rgb.options()).view({1, 3}).expand({n, 3});
    }
    const torch::Tensor ground = GroundMask(normals, up, r.threshold_deg);
    NormalScaleOptions nsc;
    nsc.patch_size = NormalScalePatchSize(w);
    for (int64_t frame : b.frames) {
      nsc.sample_seeds.push_back(SampleSeed(run_seed, step, frame, kNscSamplingStream));
    }
    nsc.require_ground = r.require_ground;
    nsc.bound_cut_people = r.bound_cut_people;
    nsc.sample_fraction = r.nsc_sample_fraction;
    add(r.weights.normal_scale, NormalScaleLoss(depth0, ground, b.instances, nsc, &out.nsc),
        &out.normal_scale);
  }
  return out;
}

void SaveAtomically(const fs::path& path, const std::function<void(const std::string&)>& save) {
  const fs::path temporary = TemporarySiblingPath(path);
  try {
    save(temporary.string());
  } catch (const c10::Error& e) {
    std::error_code ignored;
    fs::remove(temporary, ignored);
    Fail(path.string(), ": cannot write (", e.what_without_backtrace(), ")");
  }
  fs::rename(temporary, path);
}

// The checkpoint files of the checkpoint after `step` steps.
fs::path CheckpointModelPath(const fs::path& run, int64_t step) {
  return run / StrCat("checkpoint_model_step", step, ".pt");
}
fs::path CheckpointOptimizerPath(const fs::path& run, int64_t step) {
  return run / StrCat("checkpoint_optimizer_step", step, ".pt");
}

// Writes the weights and the optimizer under names that carry the step, then commits them by
// renaming checkpoint_state.json into place, then removes the older checkpoints' files. A kill
// at any moment leaves a state file whose step names two complete files of one checkpoint.
void SaveCheckpoint(const fs::path& run, const DepthNetwork& net, torch::optim::Adam& optimizer,
                    int epoch, int64_t step) {
  const fs::path model = CheckpointModelPath(run, step);
  const fs::path optimizer_path = CheckpointOptimizerPath(run, step);
  SaveAtomically(model, [&](const std::string& p) { torch::save(net.module, p); });
  SaveAtomically(optimizer_path, [&](const std::string& p) { torch::save(optimizer, p); });
  WriteFileAtomic(run / "checkpoint_state.json",
                  StrCat("{\"epoch\":", epoch, ",\"step\":", step, "}\n"));
  std::error_code ignored;
  for (const fs::directory_entry& e : fs::directory_iterator(run, ignored)) {
    const std::string name = e.path().filename().string();
    const bool checkpoint_file = name.rfind("checkpoint_model_step", 0) == 0 ||
                                 name.rfind("checkpoint_optimizer_step", 0) == 0;
    if (checkpoint_file && e.path() != model && e.path() != optimizer_path)
      fs::remove(e.path(), ignored);
  }
}

// With --resume: loads the weights, the optimizer and the epoch / step of the run's last
// checkpoint, when there is one (a run killed before its first checkpoint starts over); throws
// dnd::Error when the checkpoint cannot be read.
void ResumeFromCheckpoint(const fs::path& run, const torch::Device& device, DepthNetwork& net,
                          torch::optim::Adam& optimizer, int* start_epoch, int64_t* step) {
  const fs::path state_path = run / "checkpoint_state.json";
  if (!fs::exists(state_path)) {
    if (fs::exists(run / "log.csv")) {
      std::fprintf(stderr, "%s: --resume but no checkpoint yet: starting over\n",
                   run.string().c_str());
    }
    return;
  }
  const nlohmann::json state = ParseJsonText(ReadFileToString(state_path), state_path.string());
  *start_epoch = static_cast<int>(RequireInt(state, "epoch", state_path.string()));
  *step = RequireInt(state, "step", state_path.string());
  try {
    fs::path model = CheckpointModelPath(run, *step);
    fs::path optimizer_path = CheckpointOptimizerPath(run, *step);
    if (!fs::exists(model) && fs::exists(run / "checkpoint_model.pt")) {
      model = run / "checkpoint_model.pt";  // a run folder written before the step in the names
      optimizer_path = run / "checkpoint_optimizer.pt";
    }
    torch::load(net.module, model.string(), device);
    torch::load(optimizer, optimizer_path.string(), device);
  } catch (const c10::Error& e) {
    Fail(run.string(), ": cannot resume from the checkpoint (", e.what_without_backtrace(), ")");
  }
  std::fprintf(stderr, "resuming %s after epoch %d (step %lld)\n", run.string().c_str(),
               *start_epoch, static_cast<long long>(*step));
}

// With --distributed: connects to the group the environment describes; nullptr otherwise.
std::unique_ptr<DistributedGroup> ConnectIfDistributed(const TrainOptions& options) {
  if (!options.distributed) return nullptr;
  const DistributedEnv env = ParseDistributedEnv();
  DistributedGroupOptions group_options;
  group_options.backend = options.backend;
  group_options.timeout_s = options.dist_timeout_s;
  std::printf("distributed: rank %d of %d (local rank %d, from %s), %s at %s:%d, timeout %.0f s\n",
              env.rank, env.world_size, env.local_rank, env.source.c_str(), options.backend.c_str(),
              env.master_addr.c_str(), env.master_port, options.dist_timeout_s);
  std::fflush(stdout);
  return DistributedGroup::Connect(env, group_options);
}

// The network's parameters and buffers (BatchNorm's running statistics), in registration order.
std::vector<torch::Tensor> ParametersAndBuffers(torch::nn::Module& net) {
  std::vector<torch::Tensor> tensors = net.parameters();
  for (const torch::Tensor& b : net.buffers()) tensors.push_back(b);
  return tensors;
}

// Checks that every rank resumes from the same epoch and step as rank 0 (they read RUN's
// checkpoint themselves), then gives every rank rank 0's weights.
void JoinGroup(DistributedGroup& group, torch::nn::Module& net, int start_epoch, int64_t step) {
  const torch::Tensor position =
      torch::tensor({static_cast<double>(start_epoch), static_cast<double>(step)});
  Check(group.MaxDifferenceFromRankZero({position}) == 0, "distributed (", group.Describe(),
        "): the ranks resume from different checkpoints (this one: epoch ", start_epoch, ", step ",
        step, "); RUN must be one folder every rank reads");
  group.BroadcastFromRankZero(ParametersAndBuffers(net));
}

// Writes config.json and provenance.json (rank 0 only).
void WriteRunFiles(const TrainOptions& options, const Resolved& resolved, const DepthRange& range,
                   const PackManifest& m, int world_size, size_t centres, int64_t with_neighbour) {
  const fs::path run(options.run_dir);
  WriteFileAtomic(run / "config.json", ConfigJson(options, resolved, range, m, world_size));
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputFile("pack_manifest", fs::path(options.pack_dir) / kPackManifestFileName);
  provenance.AddInputHash("split", m.split_dir, m.split_sha256);
  provenance.versions["libtorch"] = TORCH_VERSION;
  provenance.notes.push_back(StrCat("centres ", centres, ", with a neighbour ", with_neighbour,
                                    ", ", RunName(options)));
  if (options.distributed) {
    provenance.notes.push_back(StrCat("distributed: ", world_size, " ranks (", options.backend,
                                      "), batch ", options.batch, " per rank"));
  }
  provenance.WriteToDirectory(run);
}

// Opens RUN/log.csv (rank 0 only): new, or when resuming after step `resume_step` > 0, with
// the lines of steps 1 .. resume_step kept and those a killed run logged after its last
// checkpoint dropped (they are computed again), so that no step is missing or doubled.
void OpenLog(const fs::path& run, int64_t resume_step, std::ofstream* log) {
  const fs::path path = run / "log.csv";
  const bool append = resume_step > 0 && fs::exists(path);
  if (append) {
    const std::vector<std::string> lines = ReadLines(path);
    std::string kept;
    int64_t expected = 1;
    for (size_t i = 0; i < lines.size(); ++i) {
      if (i == 0) {
        kept += lines[i] + "\n";
        continue;
      }
      const std::optional<int64_t> line_step = ParseInt64(lines[i].substr(0, lines[i].find(',')));
      if (!line_step || *line_step > resume_step) break;  // after the checkpoint, or cut short
      Check(*line_step == expected, path.string(), ":", i + 1, ": step ", *line_step,
            " where step ", expected, " was expected");
      kept += lines[i] + "\n";
      ++expected;
    }
    Check(expected == resume_step + 1, path.string(), ": has steps 1 .. ", expected - 1,
          " but the checkpoint is at step ", resume_step);
    WriteFileAtomic(path, kept);
  }
  log->open(path, append ? std::ios::app : std::ios::trunc);
  Check(static_cast<bool>(*log), (run / "log.csv").string(), ": cannot open for writing");
  if (!append) {
    *log << "step,epoch,lr,total,depth,photometric,smoothness,flow_shape,normal_scale,images_per_"
            "s,nsc_people,nsc_active_people,nsc_epoch_people_share,nsc_epoch_step_share,"
            "nsc_bounded_people\n";
  }
}

// Replaces one step's losses by the ranks' means and NSC counts by their sums; `out_of_time`
// becomes true on every rank when it is true on any (so that all stop at the same step).
void MeanOverRanks(DistributedGroup& group, StepLosses* losses, double* total, bool* out_of_time) {
  const std::vector<double> sums = group.SumAcrossRanks(
      {*total, losses->depth, losses->photometric, losses->smoothness, losses->flow_shape,
       losses->normal_scale, static_cast<double>(losses->nsc.people),
       static_cast<double>(losses->nsc.active_people), *out_of_time ? 1.0 : 0.0,
       static_cast<double>(losses->nsc.bounded_people)});
  const double n = group.world_size();
  *total = sums[0] / n;
  losses->depth = sums[1] / n;
  losses->photometric = sums[2] / n;
  losses->smoothness = sums[3] / n;
  losses->flow_shape = sums[4] / n;
  losses->normal_scale = sums[5] / n;
  losses->nsc.people = static_cast<int64_t>(sums[6]);
  losses->nsc.active_people = static_cast<int64_t>(sums[7]);
  *out_of_time = sums[8] > 0;
  losses->nsc.bounded_people = static_cast<int64_t>(sums[9]);
}

// Prints how far this rank's parameters are from rank 0's (0: the same weights) and fails when
// they differ (BatchNorm's running statistics are per rank and not compared).
void CheckRanksAgree(DistributedGroup& group, torch::nn::Module& net) {
  const double difference = group.MaxDifferenceFromRankZero(net.parameters());
  std::printf("distributed (%s): max |weight - rank 0's| = %.3g\n", group.Describe().c_str(),
              difference);
  Check(difference <= 1e-6, "distributed (", group.Describe(),
        "): the ranks' weights differ from rank 0's by up to ", difference);
}

// The output range: the flags where given, else that of an --init-weights run (its weights encode
// it), else from the pack (model/depth_range.h).
DepthRange ChooseTrainingDepthRange(const TrainOptions& options, const PackManifest& manifest) {
  if (options.init_weights.empty() || !IsRunFolder(options.init_weights)) {
    return ChooseDepthRange(options.min_depth_m, options.max_depth_m, manifest);
  }
  const NetworkOptions init = ReadRunNetworkOptions(options.init_weights);
  DepthRange range =
      ChooseDepthRange(options.min_depth_m > 0 ? options.min_depth_m : init.min_depth_m,
                       options.max_depth_m > 0 ? options.max_depth_m : init.max_depth_m, manifest);
  if (options.min_depth_m <= 0) range.min_source = "the --init-weights run";
  if (options.max_depth_m <= 0) range.max_source = "the --init-weights run";
  return range;
}

}  // namespace

void TrainOptions::Check() const {
  dnd::Check(!pack_dir.empty(), "--pack is required");
  dnd::Check(preset == "none" || preset == "paper", "--preset must be none or paper, got '", preset,
             "'");
  DepthLossKindFromName(depth_loss);
  NormalScaleRequiresGround(nsc_ground);
  NormalScaleBoundsCutPeople(nsc_cut);
  dnd::Check(nsc_sample_ratio > 0 && nsc_sample_ratio <= 1,
             "--nsc-sample-ratio must be in (0, 1], got ", nsc_sample_ratio);
  dnd::Check(fsc_neighbours == "one" || fsc_neighbours == "both",
             "--fsc-neighbours must be one or both, got '", fsc_neighbours, "'");
  FlowGradientFromName(fsc_gradient);
  dnd::Check(!run_dir.empty(), "--out is required");
  dnd::Check(method == "dnd" || method == "completion" || method == "supervised_mono",
             "--method must be dnd, completion or supervised_mono, got '", method, "'");
  dnd::Check(method == "dnd" || (variant == "full" && preset == "none"), "--method ", method,
             ": --variant and --preset are DnD's (leave them at full and none)");
  dnd::Check(method != "completion" || init_weights.empty() || IsRunFolder(init_weights),
             "--method completion: --init-weights takes a completion run's folder; an encoder "
             "file loads a ResNet's first layer, which the completion network replaces");
  dnd::Check(holdout_share >= 0 && holdout_share < 1, "--holdout-share must be in [0, 1), got ",
             holdout_share);
  dnd::Check(variant == "full" || variant == "no-fsc" || variant == "no-nsc" ||
                 variant == "no-fsc-nsc" || variant == "ph-only",
             "--variant must be full, no-fsc, no-nsc, no-fsc-nsc or ph-only, got '", variant, "'");
  dnd::Check(epochs >= 1, "--epochs must be >= 1, got ", epochs);
  dnd::Check(batch >= 1, "--batch must be >= 1, got ", batch);
  dnd::Check(learning_rate > 0, "--lr must be > 0");
  dnd::Check(nsc_mode == "paper" || nsc_mode == "gravity",
             "--nsc-mode must be paper or gravity, got '", nsc_mode, "'");
  dnd::Check(nsc_threshold_deg < 90, "--nsc-threshold-deg must be < 90");
  dnd::Check(workers >= 1 && prefetch >= 1, "--workers and --prefetch must be >= 1");
  dnd::Check(threads >= 0, "--threads must be >= 0");
  DistributedGroupOptions group;
  group.backend = backend;
  group.timeout_s = dist_timeout_s;
  group.Check();
  dnd::Check(weights.depth >= 0 && weights.photometric >= 0 && weights.smoothness >= 0 &&
                 weights.flow_shape >= 0 && weights.normal_scale >= 0,
             "loss weights must be >= 0");
  LossReductionFromName(loss_reduction);
  dnd::Check((min_depth_m == -1 || min_depth_m > 0) && (max_depth_m == -1 || max_depth_m > 0),
             "--min-depth and --max-depth must be > 0 (or -1: from the pack)");
  dnd::Check(min_depth_m <= 0 || max_depth_m <= 0 || min_depth_m < max_depth_m,
             "need --min-depth < --max-depth, got ", min_depth_m, " and ", max_depth_m);
  NetworkOptions network;
  network.resnet_layers = resnet_layers;
  network.base_channels = base_channels;
  network.sparse_input = sparse_input;
  network.Check();
}

TrainSummary RunTraining(const TrainOptions& given) {
  given.Check();
  const TrainOptions options = ApplyPreset(given);
  torch::Device device = ParseDevice(options.device);
  SetTorchThreads(options.threads);
  const std::unique_ptr<DistributedGroup> group = ConnectIfDistributed(options);
  // With --distributed, --device cuda (no index) is the GPU of this rank's local rank.
  if (group && device.is_cuda() && !device.has_index()) {
    device = torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(group->local_rank()));
  }
  const int rank = group ? group->rank() : 0;
  const int world_size = group ? group->world_size() : 1;
  if (rank != 0) Progress::SetQuiet(true);
  // Each rank of a run is one unit of work: the same rank started twice on RUN refuses.
  CreateDirectories(options.run_dir);
  const UnitLock lock(fs::path(options.run_dir) / StrCat("rank_", rank, ".lock"),
                      StrCat("rank ", rank, " of the training ", options.run_dir));
  if (lock.took_over_stale()) {
    std::printf("%s: took over a stale lock (its process is gone)\n", lock.path().c_str());
  }
  PackData pack = ReadPack(options.pack_dir);
  const PackManifest& m = pack.manifest;
  const DepthRange range = ChooseTrainingDepthRange(options, m);
  const Resolved resolved = Resolve(options, range);
  std::printf("depth range %.4g .. %.4g m (min: %s; max: %s)\n", range.min_depth_m,
              range.max_depth_m, range.min_source.c_str(), range.max_source.c_str());
  Check(m.partition == "train", options.pack_dir, ": a ", m.partition,
        " pack; `dnd train` needs a training pack (dnd pack --partition train)");
  Check(m.width % 32 == 0 && m.height % 32 == 0, options.pack_dir, ": pack size ", m.width, "x",
        m.height, " must be multiples of 32");
  if (resolved.gravity && resolved.weights.normal_scale > 0) {
    Check(m.world_up.has_value(), options.pack_dir,
          ": --nsc-mode gravity needs world_up, which this split does not have (null)");
  }
  const std::vector<int64_t> centres = pack.CentreIndices();
  Check(!centres.empty(), options.pack_dir, ": the pack has no centre frames");
  Check(static_cast<int64_t>(centres.size()) >= world_size, options.pack_dir, ": ", centres.size(),
        " centre frames cannot be shared by ", world_size, " ranks");
  int64_t with_neighbour = 0;
  for (int64_t i : centres) {
    const int32_t* nb = pack.neighbors.As<int32_t>() + 2 * i;
    with_neighbour += (nb[0] >= 0 || nb[1] >= 0) ? 1 : 0;
  }

  const fs::path run(options.run_dir);
  torch::manual_seed(static_cast<uint64_t>(options.seed));
  DepthNetwork net = MakeDepthNetwork(options.method, resolved.network);
  if (!options.init_weights.empty()) {
    InitialiseWeights(options.init_weights, options.method, resolved.network, net);
  }
  net.module->to(device);
  torch::optim::Adam optimizer(
      net.module->parameters(),
      torch::optim::AdamOptions(options.learning_rate).betas(std::make_tuple(0.9, 0.999)));

  int start_epoch = 0;
  int64_t step = 0;
  if (options.resume) ResumeFromCheckpoint(run, device, net, optimizer, &start_epoch, &step);
  if (group) JoinGroup(*group, *net.module, start_epoch, step);
  if (options.channels_last) ToChannelsLast(*net.module);
  if (rank == 0)
    WriteRunFiles(options, resolved, range, m, world_size, centres.size(), with_neighbour);
  std::ofstream log;
  if (rank == 0) OpenLog(run, options.resume ? step : 0, &log);

  const int64_t batch =
      std::min<int64_t>(options.batch, static_cast<int64_t>(centres.size()) / world_size);
  const int64_t steps_per_epoch = static_cast<int64_t>(centres.size()) / (batch * world_size);
  int64_t total_steps = steps_per_epoch * (options.epochs - start_epoch);
  if (options.max_steps >= 0) total_steps = std::min(total_steps, options.max_steps - step);
  total_steps = std::max<int64_t>(0, total_steps);
  Progress progress(StrCat("train ", RunName(options), " (images)"),
                    total_steps * batch * world_size);
  const auto start = std::chrono::steady_clock::now();
  TrainSummary summary;
  summary.epochs_done = start_epoch;
  int64_t images = 0;
  bool stop = total_steps == 0;
  net.module->train();
  if (options.freeze_batchnorm) {
    for (const std::shared_ptr<torch::nn::Module>& module :
         net.module->modules(/*include_self=*/false)) {
      if (module->as<torch::nn::BatchNorm2d>() != nullptr) module->eval();
    }
  }
  for (int epoch = start_epoch; epoch < options.epochs && !stop; ++epoch) {
    const double lr = epoch >= std::max(1, options.epochs / 2) ? options.learning_rate / 2
                                                               : options.learning_rate;
    for (auto& group : optimizer.param_groups()) {
      static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
    }
    std::vector<int64_t> order = centres;
    std::mt19937_64 rng(static_cast<uint64_t>(options.seed) * 1000003u +
                        static_cast<uint64_t>(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    BatchLoader loader(pack, ShardBatches(order, batch, rank, world_size), options.workers,
                       options.prefetch);
    Batch cpu_batch;
    NormalScaleStats epoch_nsc;  // this epoch so far
    int64_t epoch_steps = 0, epoch_active_steps = 0;
    while (loader.Next(&cpu_batch)) {
      const Batch b = cpu_batch.To(device);
      optimizer.zero_grad();
      StepLosses losses =
          ComputeLosses(net, b, resolved, static_cast<uint64_t>(options.seed), step);
      losses.total.backward();
      if (group) group->AverageGradients(net.module->parameters());
      optimizer.step();
      ++step;
      images += b.rgb.size(0) * world_size;
      progress.Advance(b.rgb.size(0) * world_size);
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      summary.last_total_loss = losses.total.item<double>();
      bool out_of_time = options.max_minutes > 0 && seconds > 60.0 * options.max_minutes;
      if (group) MeanOverRanks(*group, &losses, &summary.last_total_loss, &out_of_time);
      Check(std::isfinite(summary.last_total_loss), "step ", step, ": the loss is not finite (",
            summary.last_total_loss, "); lower --lr or check the pack");
      epoch_nsc.people += losses.nsc.people;
      epoch_nsc.active_people += losses.nsc.active_people;
      ++epoch_steps;
      epoch_active_steps += losses.nsc.active_people > 0 ? 1 : 0;
      char line[512];
      std::snprintf(line, sizeof(line),
                    "%lld,%d,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.3f,%lld,%lld,%.4f,%.4f,%lld\n",
                    static_cast<long long>(step), epoch, lr, summary.last_total_loss, losses.depth,
                    losses.photometric, losses.smoothness, losses.flow_shape, losses.normal_scale,
                    seconds > 0 ? images / seconds : 0.0, static_cast<long long>(losses.nsc.people),
                    static_cast<long long>(losses.nsc.active_people),
                    epoch_nsc.people > 0
                        ? static_cast<double>(epoch_nsc.active_people) / epoch_nsc.people
                        : 0.0,
                    static_cast<double>(epoch_active_steps) / static_cast<double>(epoch_steps),
                    static_cast<long long>(losses.nsc.bounded_people));
      if (rank == 0) {
        log << line;
        log.flush();
      }
      if ((options.max_steps >= 0 && step >= options.max_steps) || out_of_time) {
        stop = true;
        break;
      }
    }
    summary.epochs_done = stop ? epoch : epoch + 1;
    if (rank == 0) SaveCheckpoint(run, net, optimizer, summary.epochs_done, step);
  }
  progress.Finish();
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary.steps = step;
  summary.images_per_s = seconds > 0 ? images / seconds : 0;
  if (group) CheckRanksAgree(*group, *net.module);
  if (rank != 0) return summary;
  SaveAtomically(run / "model.pt", [&](const std::string& p) { torch::save(net.module, p); });
  std::printf("trained %s: %lld steps, %d epochs, %.2f images/s, last loss %.6g -> %s\n",
              RunName(options).c_str(), static_cast<long long>(step), summary.epochs_done,
              summary.images_per_s, summary.last_total_loss, run.string().c_str());
  return summary;
}

}  // namespace dnd
