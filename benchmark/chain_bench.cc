// `dnd bench chain`: the demo's chain on a generated capture, stage by stage as child
// processes of the dnd binary (wall, CPU, peak RSS from wait4), with the peers beside it.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "benchmark/bench_registry.h"
#include "benchmark/chain_peers.h"
#include "benchmark/chain_record.h"
#include "benchmark/child_process.h"
#include "core/split.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kTrainBatch = 4;

struct ChainBenchOptions {
  int64_t frames = 24;  // per camera
  int64_t cameras = 2;
  int64_t width = 640;
  int64_t height = 480;
  int64_t seed = 1;
  int64_t train_steps = 20;
  std::string train_size = "128x96";
  int64_t threads = 2;
  std::string out;
  std::string python = "/usr/bin/python3";
  bool no_peers = false;

  void Check() const {
    dnd::Check(!out.empty(), "--out is required");
    dnd::Check(frames >= 10 && frames <= 2000, "--frames must be in [10, 2000], got ", frames);
    dnd::Check(cameras >= 1 && cameras <= 6, "--cameras must be in [1, 6], got ", cameras);
    dnd::Check(width >= 64 && height >= 48, "--width and --height must be >= 64x48");
    dnd::Check(seed < 20 || seed > 49, "--seed ", seed,
               ": seeds 20-49 are reserved for held-out evaluation");
    dnd::Check(train_steps >= 1, "--train-steps must be >= 1, got ", train_steps);
    dnd::Check(threads >= 1, "--threads must be >= 1, got ", threads);
  }
};

double LoadAverage() {
  std::ifstream in("/proc/loadavg");
  double load = -1;
  in >> load;
  return load;
}

// Runs dnd subcommands as child processes and keeps one record per stage.
class ChainRunner {
 public:
  ChainRunner(fs::path dnd, fs::path logs) : dnd_(std::move(dnd)), logs_(std::move(logs)) {
    CreateDirectories(logs_);
    const fs::path help_log = logs_ / "help.log";
    fs::remove(help_log);
    RunChildProcess({dnd_.string(), "help"}, help_log);
    const std::string help = ReadFileToString(help_log);
    help_ = help.substr(0, help.find("not in this build"));
  }

  // True when this build has the subcommand `name`.
  bool Has(const std::string& name) const {
    return help_.find("\n  " + name + " ") != std::string::npos;
  }

  // Runs `dnd NAME ARGS...` into the stage's log and adds its usage to the stage; throws when
  // it fails, naming the log.
  void Command(ChainStage* stage, const std::string& name, const std::vector<std::string>& args) {
    std::vector<std::string> argv = {dnd_.string()};
    for (const std::string& word : SplitAndTrim(name, ' ')) argv.push_back(word);
    argv.insert(argv.end(), args.begin(), args.end());
    std::string shown = "dnd " + name;
    for (const std::string& arg : args) shown += " " + arg;
    stage->commands.push_back(shown);
    std::printf("$ %s\n", shown.c_str());
    std::fflush(stdout);
    const fs::path log = LogOf(*stage);
    const ChildUsage usage = RunChildProcess(argv, log);
    stage->wall_s += usage.wall_s;
    stage->cpu_s = stage->cpu_s.value_or(0) + usage.cpu_s();
    stage->peak_rss_mib = std::max(stage->peak_rss_mib.value_or(0), usage.peak_rss_mib);
    if (usage.exit_code != 0) {
      Fail("bench chain: '", shown, "' failed with exit code ", usage.exit_code, " (see ",
           log.string(), ")");
    }
  }

  // Returns the path of the stage's log.
  fs::path LogOf(const ChainStage& stage) const { return logs_ / (stage.name + ".log"); }

  // Keeps a finished stage and prints its line.
  void Add(ChainStage stage) {
    if (stage.ran()) {
      std::printf("  %-16s %8.2f s wall, %.4g %s/s\n", stage.name.c_str(), stage.wall_s,
                  stage.per_s, stage.unit.c_str());
    } else {
      std::printf("  %-16s skipped: %s\n", stage.name.c_str(), stage.skipped.c_str());
    }
    std::fflush(stdout);
    stages_.push_back(std::move(stage));
  }

  const std::vector<ChainStage>& stages() const { return stages_; }

 private:
  fs::path dnd_;
  fs::path logs_;
  std::string help_;
  std::vector<ChainStage> stages_;
};

ChainStage Skipped(const std::string& name, const std::string& unit, const std::string& why) {
  ChainStage stage;
  stage.name = name;
  stage.unit = unit;
  stage.skipped = why;
  return stage;
}

ChainStage Named(const std::string& name, const std::string& unit) {
  ChainStage stage;
  stage.name = name;
  stage.unit = unit;
  return stage;
}

int64_t CountTestFrames(const fs::path& split_dir) {
  int64_t n = 0;
  for (const FrameRecord& frame : ReadSplit(split_dir).frames) {
    if (frame.partition == Partition::kTest && !frame.gt.empty()) ++n;
  }
  return n;
}

int64_t CountFrames(const fs::path& split_dir, Partition partition) {
  int64_t n = 0;
  for (const FrameRecord& frame : ReadSplit(split_dir).frames) n += frame.partition == partition;
  return n;
}

// The chain's stages after synth and ingest: fills, pack, train, predict, eval, report.
struct ChainContext {
  ChainBenchOptions options;
  fs::path out;
  fs::path split;
  int64_t test_frames = 0;
  // Method name and prediction path, for eval and report.
  std::vector<std::pair<std::string, fs::path>> methods;
};

void RunIngestStages(ChainRunner* runner, ChainContext* ctx) {
  const fs::path synth = ctx->out / "synth";
  ChainStage ingest = Named("ingest", "frames");
  runner->Command(&ingest, "ingest kapture",
                  {"--input", (synth / "kapture").string(), "--masks",
                   (synth / "oracle" / "kapture" / "masks").string(), "--mask-source", "oracle",
                   "--world-up-from", (synth / "oracle" / "scene.json").string(), "--out",
                   ctx->split.string(), "--test-last-share", "0.3"});
  const IngestTimings t =
      ParseIngestTimings(ReadFileToString(runner->LogOf(ingest)), runner->LogOf(ingest).string());
  ingest.work = static_cast<double>(t.frames_processed);
  ingest.per_s = ingest.work / std::max(1e-9, ingest.wall_s - t.colmap_s);
  ingest.note = "frames / (process wall - COLMAP seconds)";
  runner->Add(ingest);

  ChainStage colmap = Named("ingest.colmap", "images");
  colmap.commands = {"(inside dnd ingest kapture)"};
  colmap.wall_s = t.colmap_s;
  colmap.work = static_cast<double>(t.frames_processed);
  colmap.per_s = colmap.work / std::max(1e-9, t.colmap_s);
  colmap.note = "COLMAP subprocess seconds as the ingest summary prints them";
  runner->Add(colmap);

  ChainStage frames = Named("ingest.frames", "frames");
  frames.commands = colmap.commands;
  frames.wall_s = t.frames_s;
  frames.work = static_cast<double>(t.frames_processed);
  frames.per_s = frames.work / std::max(1e-9, t.frames_s);
  frames.note = "the kapture frame stage (COLMAP excluded), the ingest summary's frames seconds";
  runner->Add(frames);

  if (!t.has_lidar) {
    runner->Add(Skipped("ingest.lidar_gt", "points", "the ingest printed no LiDAR line"));
    return;
  }
  ChainStage lidar = Named("ingest.lidar_gt", "points");
  lidar.commands = colmap.commands;
  lidar.work = t.lidar_points;
  lidar.per_s = t.lidar_mpoints_per_s * 1e6;
  lidar.wall_s = lidar.work / std::max(1e-9, lidar.per_s);
  lidar.note = StrCat("loaded+de-skewed+projected points per second of worker CPU time on ",
                      ctx->options.threads, " threads (the ingest summary)");
  if (!ctx->options.no_peers)
    lidar.peers.push_back(RunPclLidarPeer(ctx->out / "synth", ctx->out / "peers"));
  runner->Add(lidar);
}

void RunFillStages(ChainRunner* runner, ChainContext* ctx) {
  for (const std::string method : {"nearest", "delaunay", "ip_basic", "bilateral"}) {
    const std::string name = "fill." + method;
    if (!runner->Has("baseline")) {
      runner->Add(Skipped(name, "images", "dnd baseline is not in this build"));
      continue;
    }
    ChainStage stage = Named(name, "images");
    const fs::path pred = ctx->out / "pred" / method;
    runner->Command(&stage, "baseline",
                    {"--method", method, "--split", ctx->split.string(), "--out", pred.string(),
                     "--threads", std::to_string(ctx->options.threads)});
    stage.work = static_cast<double>(CountFrames(ctx->split, Partition::kTest));
    stage.per_s = stage.work / stage.wall_s;
    stage.note = "test frames / process wall (reading the split, filling, writing TIFFs)";
    if (method == "ip_basic" && !ctx->options.no_peers) {
      stage.peers.push_back(RunPythonIpBasicPeer(ctx->options.python, ctx->split, pred,
                                                 ctx->out / "peers" / "ip_basic"));
    }
    ctx->methods.emplace_back(method, pred);
    runner->Add(stage);
  }
}

void RunNetworkStages(ChainRunner* runner, ChainContext* ctx) {
  const ChainBenchOptions& o = ctx->options;
  const std::string threads = std::to_string(o.threads);
  if (!runner->Has("pack")) {
    for (const char* name : {"pack", "train", "predict"})
      runner->Add(Skipped(name, "frames", "dnd pack is not in this build"));
    return;
  }
  ChainStage pack = Named("pack", "frames");
  runner->Command(&pack, "pack",
                  {"--split", ctx->split.string(), "--size", o.train_size, "--out",
                   (ctx->out / "pack_train").string(), "--quiet"});
  runner->Command(&pack, "pack",
                  {"--split", ctx->split.string(), "--size", o.train_size, "--partition", "test",
                   "--out", (ctx->out / "pack_test").string(), "--quiet"});
  pack.work = static_cast<double>(CountFrames(ctx->split, Partition::kTrain) +
                                  CountFrames(ctx->split, Partition::kTest));
  pack.per_s = pack.work / pack.wall_s;
  pack.note = "train + test centre frames / wall of both packs (resize, DIS flow, shards)";
  runner->Add(pack);

  const std::string no_torch = "dnd train/predict are not in this build (configured without Torch)";
  if (!runner->Has("train") || !runner->Has("predict")) {
    ChainStage train = Skipped("train", "images", no_torch);
    ChainStage predict = Skipped("predict", "images", no_torch);
    runner->Add(train);
    runner->Add(predict);
    return;
  }
  const ChainPeer torch_train_skipped{"pytorch", "--no-peers", 0, ""};
  ChainPeer torch_train = torch_train_skipped, torch_infer = torch_train_skipped;
  if (!o.no_peers) {
    RunPytorchPeer(o.python, o.train_size, kTrainBatch, static_cast<int>(o.train_steps),
                   static_cast<int>(o.threads), ctx->out / "peers" / "pytorch", &torch_train,
                   &torch_infer);
  }
  ChainStage train = Named("train", "images");
  const fs::path run = ctx->out / "run";
  runner->Command(&train, "train",
                  {"--pack", (ctx->out / "pack_train").string(), "--out", run.string(), "--epochs",
                   "1000", "--resnet", "18", "--batch", std::to_string(kTrainBatch), "--max-steps",
                   std::to_string(o.train_steps), "--threads", threads, "--quiet"});
  train.work = static_cast<double>(o.train_steps * kTrainBatch);
  train.per_s = train.work / train.wall_s;
  train.note = StrCat(o.train_steps, " steps of batch ", kTrainBatch,
                      " / process wall (loading, losses, checkpoint)");
  train.peers.push_back(torch_train);
  runner->Add(train);

  ChainStage predict = Named("predict", "images");
  runner->Command(&predict, "predict",
                  {"--model", run.string(), "--pack", (ctx->out / "pack_test").string(), "--out",
                   (ctx->out / "pred" / "dnd").string(), "--threads", threads, "--quiet"});
  predict.work = static_cast<double>(CountFrames(ctx->split, Partition::kTest));
  predict.per_s = predict.work / predict.wall_s;
  predict.note = "test frames / process wall (network at the pack size, guided upsampling)";
  predict.peers.push_back(torch_infer);
  ctx->methods.emplace_back("dnd", ctx->out / "pred" / "dnd");
  runner->Add(predict);
}

void RunEvalStages(ChainRunner* runner, ChainContext* ctx) {
  if (!runner->Has("eval") || ctx->methods.empty()) {
    const std::string why =
        ctx->methods.empty() ? "no predictions" : "dnd eval is not in this build";
    runner->Add(Skipped("eval", "Mpixel", why));
    runner->Add(Skipped("report", "images", why));
    return;
  }
  ChainStage eval = Named("eval", "Mpixel");
  std::vector<std::string> results, preds;
  for (const auto& [name, pred] : ctx->methods) {
    const fs::path result = ctx->out / "results" / (name + ".json");
    runner->Command(
        &eval, "eval",
        {"--split", ctx->split.string(), "--pred", pred.string(), "--out", result.string(),
         "--name", name, "--threads", std::to_string(ctx->options.threads), "--timings"});
    results.push_back(result.string());
    preds.push_back(pred.string());
  }
  const double images = static_cast<double>(ctx->test_frames * ctx->methods.size());
  eval.work = images * static_cast<double>(ctx->options.width * ctx->options.height) / 1e6;
  eval.per_s = eval.work / eval.wall_s;
  eval.note = StrCat(images, " images (", ctx->methods.size(),
                     " methods) / process wall, end to end (reading, kernel, bootstrap, JSON)");
  // Its own kernel in the same run: the metric pass's CPU seconds that --timings printed.
  const double kernel_s = SumEvalKernelSeconds(ReadFileToString(runner->LogOf(eval)));
  ChainPeer own_kernel;
  own_kernel.name = "own_kernel";
  if (kernel_s > 0 && eval.cpu_s && *eval.cpu_s > 0) {
    // Compared per CPU-second (ratio = kernel_s / cpu_s): per_s is the kernel's rate scaled by
    // the stage's wall / CPU, so that stage per_s / peer per_s is that ratio.
    own_kernel.per_s = eval.per_s * *eval.cpu_s / kernel_s;
    own_kernel.note = StrCat(
        "the metric pass alone (with depth bins) inside the same dnd eval runs: ",
        eval.work / kernel_s, " Mpixel per kernel CPU-second against ", eval.work / *eval.cpu_s,
        " Mpixel per CPU-second of the whole processes (start-up included); ratio = end "
        "to end / kernel per CPU-second");
  } else {
    own_kernel.skipped = "dnd eval --timings printed no kernel seconds";
  }
  eval.peers.push_back(own_kernel);
  if (!ctx->options.no_peers) {
    eval.peers.push_back(RunNumpyEvalPeer(ctx->options.python, ctx->split,
                                          ctx->methods.front().second,
                                          ctx->out / "peers" / "numpy"));
  }
  runner->Add(eval);

  ChainStage report = Named("report", "images");
  runner->Command(
      &report, "report",
      {"--split", ctx->split.string(), "--results", Join(results, ","), "--preds", Join(preds, ","),
       "--out", (ctx->out / "report").string(), "--threads", std::to_string(ctx->options.threads)});
  report.work = images;
  report.per_s = report.work / report.wall_s;
  report.note = "test frames x methods / process wall (index, frame pages, images)";
  runner->Add(report);
}

}  // namespace

int RunChainBench(const std::vector<std::string>& args) {
  ChainContext ctx;
  ChainBenchOptions& o = ctx.options;
  OptionParser parser(
      "dnd bench chain --out DIR [options]",
      "Run the demo's chain on a generated capture (synth, ingest with COLMAP timed "
      "apart, the fills, pack, a fixed number of training steps, predict, eval, "
      "report) as child processes, and beside each stage its peer where one is on "
      "this machine (NumPy metrics, Python IP-Basic, PyTorch, PCL). Writes "
      "DIR/chain.json and DIR/chain.md.");
  parser.AddString("out", &o.out, "Output folder (its stage folders are started afresh).", true);
  parser.AddInt("frames", &o.frames, "Frames per camera of the generated capture.");
  parser.AddInt("cameras", &o.cameras, "Cameras on the rig.");
  parser.AddInt("width", &o.width, "Image width.");
  parser.AddInt("height", &o.height, "Image height.");
  parser.AddInt("seed", &o.seed, "Seed of the synthetic scene (20-49 are reserved).");
  parser.AddInt("train-steps", &o.train_steps, "Training steps (batch 4) of the train stage.");
  parser.AddString("train-size", &o.train_size, "Pack and training resolution WxH.");
  parser.AddInt("threads", &o.threads, "Threads of every stage and peer.");
  parser.AddString("python", &o.python, "Python with NumPy, OpenCV and PyTorch for the peers.");
  parser.AddFlag("no-peers", &o.no_peers, "Skip the peers.");
  if (!parser.Parse(args)) return 0;
  o.Check();
  ctx.out = fs::absolute(o.out).lexically_normal();
  ctx.split = ctx.out / "split";
  CreateDirectories(ctx.out);
  for (const char* dir : {"synth", "split", "pred", "results", "pack_train", "pack_test", "run",
                          "report", "peers", "logs"}) {
    std::error_code ignored;
    fs::remove_all(ctx.out / dir, ignored);
  }
  const double load_start = LoadAverage();
  ChainRunner runner(fs::read_symlink("/proc/self/exe"), ctx.out / "logs");
  std::printf("bench chain: %lld frames x %lld cameras at %lldx%lld into %s (load average %.2f)\n",
              static_cast<long long>(o.frames), static_cast<long long>(o.cameras),
              static_cast<long long>(o.width), static_cast<long long>(o.height),
              ctx.out.string().c_str(), load_start);

  if (!runner.Has("synth") || !runner.Has("ingest kapture")) {
    Fail("bench chain: this build has no dnd synth / dnd ingest kapture, which every stage needs");
  }
  ChainStage synth = Named("synth", "frames");
  runner.Command(&synth, "synth",
                 {"--preset", "metro", "--out", (ctx.out / "synth").string(), "--format", "kapture",
                  "--frames", std::to_string(o.frames), "--cameras", std::to_string(o.cameras),
                  "--width", std::to_string(o.width), "--height", std::to_string(o.height),
                  "--seed", std::to_string(o.seed), "--threads", std::to_string(o.threads)});
  synth.work = static_cast<double>(o.frames * o.cameras);
  synth.per_s = synth.work / synth.wall_s;
  synth.note = "images / process wall (render, LiDAR sweeps, oracle depth and masks)";
  runner.Add(synth);
  RunIngestStages(&runner, &ctx);
  ctx.test_frames = CountTestFrames(ctx.split);
  RunFillStages(&runner, &ctx);
  RunNetworkStages(&runner, &ctx);
  RunEvalStages(&runner, &ctx);

  json record;
  record["schema"] = "dnd.bench_chain";
  record["version"] = 1;
  record["command"] = "dnd bench chain " + Join(args, " ");
  record["frames"] = o.frames;
  record["cameras"] = o.cameras;
  record["width"] = o.width;
  record["height"] = o.height;
  record["seed"] = o.seed;
  record["train_steps"] = o.train_steps;
  record["train_size"] = o.train_size;
  record["threads"] = o.threads;
  record["machine"] = {{"threads", std::thread::hardware_concurrency()},
                       {"loadavg_1min_start", load_start},
                       {"loadavg_1min_end", LoadAverage()}};
  record["stages"] = ChainStagesToJson(runner.stages());
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = parser.Values();
  record["provenance"] = json::parse(provenance.ToJson());
  WriteFileAtomic(ctx.out / "chain.json", record.dump(2) + "\n");
  const std::string table = ChainStagesMarkdown(runner.stages());
  WriteFileAtomic(ctx.out / "chain.md", table);
  std::printf("\n%s\nratios to the peers (dnd / peer, > 1: dnd is faster):\n", table.c_str());
  for (const ChainStage& stage : runner.stages()) {
    for (const ChainPeer& peer : stage.peers) {
      const double ratio = PeerRatio(stage, peer);
      if (std::isnan(ratio)) {
        std::printf("  %-16s vs %-10s skipped: %s\n", stage.name.c_str(), peer.name.c_str(),
                    peer.skipped.c_str());
      } else {
        std::printf("  %-16s vs %-10s %.2fx\n", stage.name.c_str(), peer.name.c_str(), ratio);
      }
    }
  }
  std::printf("wrote %s and chain.md\n", (ctx.out / "chain.json").string().c_str());
  return 0;
}

}  // namespace dnd
