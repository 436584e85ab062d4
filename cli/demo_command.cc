// `dnd demo`: the embedded synthetic dataset end to end, each stage timed.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>

#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "core/split.h"
#include "ingest/kapture/kapture_time_share.h"
#include "metrics/evaluate.h"
#include "reports/eval_report.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/provenance.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

constexpr const char* kNotBuilt = "not there yet (not in this build)";

struct DemoOptions {
  std::string out;
  int64_t frames = 120;  // per camera: 12 s at 10 frames/s
  int64_t cameras = 2;
  int64_t width = 640;
  int64_t height = 480;
  int64_t seed = 1;
  bool no_train = false;
  std::string model;
  int64_t epochs = 20;
  // The training budget in steps (batch 4); the wall-clock minutes are only a safety cap.
  int64_t max_steps = 400;
  int64_t train_minutes = 7;
  std::string train_size = "128x96";

  void Check() const {
    dnd::Check(!out.empty(), "--out is required");
    dnd::Check(frames >= 10 && frames <= 2000, "--frames must be in [10, 2000]");
    dnd::Check(cameras >= 1 && cameras <= 6, "--cameras must be in [1, 6]");
    dnd::Check(epochs >= 1, "--epochs must be >= 1");
    dnd::Check(max_steps >= 1, "--max-steps must be >= 1");
    dnd::Check(train_minutes >= 1, "--train-minutes must be >= 1");
  }
};

// Runs the demo's stages in order and keeps their times for the summary.
class StageRunner {
 public:
  // Runs `name`; `body` returns "" when it ran, else why it did not (e.g. not in this build).
  bool Run(const std::string& name, const std::function<std::string()>& body) {
    std::printf("\n== %s\n", name.c_str());
    std::fflush(stdout);
    const auto start = std::chrono::steady_clock::now();
    const std::string skipped = body();
    const bool ran = skipped.empty();
    if (!ran) std::printf("skipped: %s\n", skipped.c_str());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    char line[256];
    std::snprintf(line, sizeof(line), "%-28s %s", name.c_str(),
                  ran ? (std::to_string(static_cast<int>(seconds + 0.5)) + " s").c_str()
                      : ("skipped: " + skipped).c_str());
    lines_.push_back(line);
    total_s_ += seconds;
    return ran;
  }

  // Runs a dnd subcommand as a stage step; throws when it fails.
  static void Command(const std::string& name, const CommandArgs& args) {
    std::string shown = "dnd " + name;
    for (const std::string& arg : args) shown += " " + arg;
    std::printf("$ %s\n", shown.c_str());
    std::fflush(stdout);
    const int code = RunCommandByName(name, args);
    if (code != 0) Fail("demo: '", shown, "' failed with exit code ", code);
  }

  const std::vector<std::string>& lines() const { return lines_; }
  double total_s() const { return total_s_; }

 private:
  std::vector<std::string> lines_;
  double total_s_ = 0;
};

// Returns the synthetic capture's world up as "X,Y,Z" (from SYNTH/oracle/scene.json), for
// the ingest's --world-up: kapture has no field for it.
std::string SceneWorldUp(const fs::path& synth) {
  const fs::path path = synth / "oracle" / "scene.json";
  const nlohmann::json scene = nlohmann::json::parse(ReadFileToString(path));
  const auto it = scene.find("world_up");
  Check(it != scene.end() && it->is_array() && it->size() == 3, path.string(),
        ": no world_up [x, y, z]");
  return StrCat((*it)[0].get<double>(), ",", (*it)[1].get<double>(), ",", (*it)[2].get<double>());
}

// Parses the demo's flags into `options` and their values (for the provenance) into `values`;
// false when --help was printed.
bool ParseDemoOptions(const CommandArgs& args, DemoOptions* options,
                      std::map<std::string, std::string>* values) {
  OptionParser parser("dnd demo --out DIR [options]",
                      "Run the embedded synthetic dataset end to end: generate a metro capture, "
                      "ingest it (COLMAP with known poses, LiDAR ground truth, oracle masks), run "
                      "the classical baselines and a short DnD training, evaluate, and write the "
                      "table and an HTML page.");
  parser.AddString("out", &options->out, "Output folder (created; stages write sub-folders).", true);
  parser.AddInt("frames", &options->frames, "Frames per camera.");
  parser.AddInt("cameras", &options->cameras, "Cameras on the rig.");
  parser.AddInt("width", &options->width, "Image width.");
  parser.AddInt("height", &options->height, "Image height.");
  parser.AddInt("seed", &options->seed, "Seed of the synthetic scene.");
  parser.AddFlag("no-train", &options->no_train, "Skip the DnD training run.");
  parser.AddString("model", &options->model, "Use this trained run instead of training.");
  parser.AddInt("epochs", &options->epochs, "Epochs of the short training run (at most).");
  parser.AddInt("max-steps", &options->max_steps,
                "Training budget in steps (batch 4); sized for the 10-minute demo on 2 cores.");
  parser.AddInt("train-minutes", &options->train_minutes,
                "Safety cap on the training run's wall time (minutes); --max-steps decides.");
  parser.AddString("train-size", &options->train_size, "Training resolution WxH.");
  if (!parser.Parse(args)) return false;
  *values = parser.Values();
  return true;
}

}  // namespace

int RunDemoCommand(const CommandArgs& args) {
  DemoOptions options;
  std::map<std::string, std::string> option_values;
  if (!ParseDemoOptions(args, &options, &option_values)) return 0;
  options.Check();
  const fs::path out = options.out;
  CreateDirectories(out);
  // The demo owns these sub-folders of --out: a rerun starts them afresh (the generator refuses
  // to write into an earlier output, and stale predictions must not enter the table).
  for (const char* stage_dir :
       {"synth", "split", "pred", "results", "pack_train", "pack_test", "run", "report"}) {
    if (!options.model.empty() && std::string(stage_dir) == "run") continue;  // --model may be it
    std::error_code ignored;
    fs::remove_all(out / stage_dir, ignored);
  }
  const fs::path synth = out / "synth";
  const fs::path split = out / "split";
  const fs::path preds = out / "pred";
  const fs::path results_dir = out / "results";
  StageRunner stages;
  std::vector<std::pair<std::string, fs::path>> methods;  // name, prediction

  stages.Run("generate (dnd synth)", [&] {
    if (!HasCommand("synth")) return std::string(kNotBuilt);
    StageRunner::Command(
        "synth", {"--preset", "metro", "--out", synth.string(), "--format", "kapture", "--frames",
                  std::to_string(options.frames), "--cameras", std::to_string(options.cameras),
                  "--width", std::to_string(options.width), "--height",
                  std::to_string(options.height), "--seed", std::to_string(options.seed)});
    return std::string();
  });
  const bool have_split = stages.Run("ingest (dnd ingest kapture)", [&] {
    if (!HasCommand("ingest kapture")) return std::string(kNotBuilt);
    if (!fs::exists(synth / "kapture")) return std::string("no synthetic capture");
    // The last 30 % of the capture's time is the test partition; all images build the model.
    const auto [test_start, test_end] = LastShareOfImageTimes(synth / "kapture", 0.3);
    std::printf("test partition: timestamps %lld..%lld (the last 30 %% of the capture)\n",
                static_cast<long long>(test_start), static_cast<long long>(test_end));
    StageRunner::Command(
        "ingest kapture",
        {"--input", (synth / "kapture").string(), "--masks",
         (synth / "oracle" / "kapture" / "masks").string(), "--mask-source", "oracle",
         "--world-up", SceneWorldUp(synth), "--out", split.string(),
         "--test-time-range", std::to_string(test_start) + "," + std::to_string(test_end)});
    return std::string();
  });
  // The ground truth measured against the generator's exact depth (the report shows it too).
  stages.Run("audit (dnd audit gt)", [&] {
    if (!HasCommand("audit gt")) return std::string(kNotBuilt);
    if (!have_split) return std::string("no split");
    StageRunner::Command("audit gt", {"--split", split.string(), "--oracle", synth.string(),
                                      "--out", (split / "audit_gt.json").string(), "--no-images"});
    return std::string();
  });
  stages.Run("classical baselines", [&] {
    if (!HasCommand("baseline")) return std::string(kNotBuilt);
    if (!have_split) return std::string("no split");
    for (const std::string method : {"nearest", "delaunay", "ip_basic", "bilateral"}) {
      const fs::path pred = preds / method;
      StageRunner::Command("baseline",
                           {"--method", method, "--split", split.string(), "--out", pred.string()});
      methods.emplace_back(method, pred);
    }
    return std::string();
  });
  stages.Run("DnD (pack, train, predict)", [&] {
    if (options.no_train && options.model.empty()) return std::string("--no-train");
    if (!HasCommand("pack") || !HasCommand("predict")) return std::string(kNotBuilt);
    if (!have_split) return std::string("no split");
    fs::path run = options.model;
    if (run.empty()) {
      if (!HasCommand("train")) return std::string(kNotBuilt);
      StageRunner::Command("pack", {"--split", split.string(), "--size", options.train_size,
                                    "--out", (out / "pack_train").string()});
      run = out / "run";
      StageRunner::Command(
          "train", {"--pack", (out / "pack_train").string(), "--out", run.string(), "--epochs",
                    std::to_string(options.epochs), "--resnet", "18", "--max-steps",
                    std::to_string(options.max_steps), "--max-minutes",
                    std::to_string(options.train_minutes)});
    }
    // The network runs at the training size; `dnd predict` upsamples guided by the RGB (at
    // 640x480 the network did worse: README, "The demo").
    StageRunner::Command("pack", {"--split", split.string(), "--size", options.train_size,
                                  "--partition", "test", "--out", (out / "pack_test").string()});
    StageRunner::Command("predict",
                         {"--model", run.string(), "--pack", (out / "pack_test").string(), "--out",
                          (preds / "dnd").string()});
    methods.emplace_back("dnd", preds / "dnd" / "depth.npy");
    return std::string();
  });
  std::vector<ReportMethod> report_methods;
  stages.Run("evaluate (dnd eval)", [&] {
    if (!HasCommand("eval")) return std::string(kNotBuilt);
    if (methods.empty()) return std::string("no predictions");
    for (const auto& [name, pred] : methods) {
      const fs::path result = results_dir / (name + ".json");
      StageRunner::Command("eval", {"--split", split.string(), "--pred", pred.string(), "--out",
                                    result.string(), "--name", name});
      report_methods.push_back({result, pred});
    }
    return std::string();
  });
  stages.Run("report (table + HTML)", [&] {
    if (report_methods.empty()) return std::string("no results");
    std::vector<EvaluationResult> results;
    for (const ReportMethod& method : report_methods)
      results.push_back(ReadResult(method.result_path));
    std::printf("\n%s\n", FormatTable(results).c_str());
    EvaluationReportOptions report;
    report.title = "dnd demo: synthetic metro station";
    report.notes.push_back("Synthetic metro capture (" + std::to_string(options.cameras) +
                           " cameras x " + std::to_string(options.frames) + " frames, " +
                           std::to_string(options.width) + "x" + std::to_string(options.height) +
                           ", seed " + std::to_string(options.seed) + ").");
    for (const std::string& line : stages.lines()) report.notes.push_back("stage: " + line);
    WriteEvaluationReport(ReadSplit(split), report_methods, report, out / "report");
    return std::string();
  });

  std::printf("\n== demo summary (stage times)\n");
  for (const std::string& line : stages.lines()) std::printf("  %s\n", line.c_str());
  std::printf("  %-28s %d s\n", "total", static_cast<int>(stages.total_s() + 0.5));
  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.options = option_values;
  provenance.notes = stages.lines();
  provenance.WriteToDirectory(out);
  if (fs::exists(out / "report" / "index.html")) {
    std::printf("\nresult: %s\n", fs::absolute(out / "report" / "index.html").string().c_str());
  } else {
    std::printf("\nresult: %s (no report: see the skipped stages above)\n",
                fs::absolute(out).string().c_str());
  }
  return 0;
}

}  // namespace dnd
