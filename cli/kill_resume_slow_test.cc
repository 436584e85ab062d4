// Kill and resume (issue 17): `dnd` commands are sent SIGKILL at seeded points in time while
// they run. After each kill `dnd validate` must refuse whatever was left at the output path
// (unless the run had already finished it), every temporary folder left beside it must be
// refused too, and the rerun of the same command must finish with outputs byte-identical to an
// uninterrupted run, provenance and timings aside (--sparse none pins what COLMAP would not).
//   ingest kapture --stage all      4 kill points
//   ingest kapture --stage model    4 kill points (then frames and merge)
//   ingest kapture --stage frames --shard 0/2   4 kill points (then shard 1/2 and merge)
//   ingest kapture --stage merge    4 kill points
//   pack                            4 kill points
//   train --max-steps (mid-epoch)   4 kill points: the rerun with --resume continues from the
//                                   last checkpoint to the same step count, and log.csv holds
//                                   every step once (a build without Torch skips it)
// (`dnd experiment run`: benchmark/experiment_kill_resume_slow_test.cc.)
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "cli/dnd_process_testing.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/sha256.h"
#include "util/unit_lock.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;
using testing_dnd::RunDnd;
using testing_dnd::RunResult;

// Drops what differs between two equal runs: provenance records, timings and reuse counters.
void DropVolatile(nlohmann::json& j) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end();) {
      const std::string& key = it.key();
      if (key == "provenance" || key.find("seconds") != std::string::npos ||
          key == "frames_reused" || key == "created_utc" || key == "wall_s" || key == "argv" ||
          key == "command") {
        it = j.erase(it);
      } else {
        DropVolatile(*it);
        ++it;
      }
    }
  } else if (j.is_array()) {
    for (nlohmann::json& v : j) DropVolatile(v);
  }
}

// Relative path -> content of every file under `dir`: SHA-256 for data files; JSON and JSON
// lines parsed with DropVolatile applied (provenance.json itself is left out).
std::map<std::string, std::string> Contents(const fs::path& dir) {
  std::map<std::string, std::string> files;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    const std::string rel = fs::relative(e.path(), dir).string();
    const std::string ext = e.path().extension().string();
    if (e.path().filename() == "provenance.json") continue;
    if (ext == ".json" || ext == ".jsonl") {
      std::string text;
      for (const std::string& line : ReadLines(e.path())) {
        if (line.empty()) continue;
        nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded()) {
          // A pretty-printed file: parse it whole.
          j = nlohmann::json::parse(ReadFileToString(e.path()));
          DropVolatile(j);
          text = j.dump();
          break;
        }
        DropVolatile(j);
        text += j.dump() + "\n";
      }
      files[rel] = text;
    } else {
      files[rel] = Sha256File(e.path());
    }
  }
  return files;
}

// Lists the files whose contents differ between two Contents() maps.
std::string Differences(const std::map<std::string, std::string>& a,
                        const std::map<std::string, std::string>& b) {
  std::string out;
  for (const auto& [path, content] : a) {
    auto it = b.find(path);
    if (it == b.end()) {
      out += "  only in the reference: " + path + "\n";
    } else if (it->second != content) {
      out += "  differs: " + path + "\n";
    }
  }
  for (const auto& [path, content] : b) {
    if (a.count(path) == 0) out += "  only in the resumed run: " + path + "\n";
  }
  return out;
}

// Replaces "{out}" in each argument.
std::vector<std::string> WithOut(const std::vector<std::string>& args, const fs::path& out) {
  std::vector<std::string> expanded;
  for (std::string a : args) {
    if (a == "{out}") a = out.string();
    expanded.push_back(a);
  }
  return expanded;
}

class KillResume : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / "kill_resume";
    fs::remove_all(root_);
    fs::create_directories(root_);
    // A synthetic capture (seed 7; seeds 20-49 are reserved) with LiDAR ground truth: cam0's
    // frames are the test partition, cam1's the training partition.
    const RunResult synth = RunDnd({"synth", "--preset", "store", "--out", "syn", "--format",
                                    "kapture", "--frames", "10", "--cameras", "2", "--width", "128",
                                    "--height", "96", "--seed", "7", "--no-ply", "--quiet"},
                                   root_);
    ASSERT_EQ(synth.exit_code, 0) << synth.err;
  }

  static void TearDownTestSuite() {
    if (!::testing::Test::HasFailure()) fs::remove_all(root_);
  }

  // `dnd` with the output folder "{out}".
  struct Command {
    std::string name;
    std::vector<std::string> args;
    // A temporary of a file the command owns (relative to its output; pid 1's, which is alive):
    // planted before each rerun, which must remove it. Empty: none.
    std::string planted_temporary;
  };

  // Starts `dnd args` (output in parent/log.txt), sends it SIGKILL after `delay_s` and returns
  // true when it was killed before it finished.
  static bool StartAndKill(const std::vector<std::string>& args, const fs::path& parent, int k,
                           double delay_s) {
    const pid_t pid = testing_dnd::StartDnd(args, root_, parent / "log.txt");
    std::this_thread::sleep_for(std::chrono::duration<double>(delay_s));
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    const bool was_killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    std::printf("  kill %d at %.2f s: %s\n", k, delay_s, was_killed ? "killed" : "had finished");
    return was_killed;
  }

  // Runs `command` uninterrupted into root/ref_<name> (after `prepare` filled it); returns the
  // wall seconds it took.
  static double RunReference(const Command& command,
                             const std::function<void(const fs::path&)>& prepare) {
    const fs::path out = root_ / ("ref_" + command.name);
    fs::remove_all(out);
    prepare(out);
    const auto start = std::chrono::steady_clock::now();
    const RunResult run = RunDnd(WithOut(command.args, out), root_);
    EXPECT_EQ(run.exit_code, 0) << run.err;
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }

  // Kills `command` `kills` times at seeded points of its reference duration, checks what was
  // left, reruns it and then `finish` (the stages after it), and compares with the reference
  // (finished the same way). Returns how many runs were killed before they finished.
  static int KillAndResume(const Command& command, int kills,
                           const std::function<void(const fs::path&)>& prepare,
                           const std::function<void(const fs::path&)>& finish, std::mt19937* rng) {
    const double reference_s = RunReference(command, prepare);
    const fs::path ref = root_ / ("ref_" + command.name);
    finish(ref);
    const std::map<std::string, std::string> expected = Contents(ref);
    EXPECT_FALSE(expected.empty());
    std::printf("%s: uninterrupted %.2f s\n", command.name.c_str(), reference_s);
    int killed = 0;
    // Kill points between 10% and 90% of the reference duration (process start included).
    std::uniform_real_distribution<double> when(0.1, 0.9);
    for (int k = 0; k < kills; ++k) {
      const double delay_s = when(*rng) * reference_s;
      SCOPED_TRACE(command.name + " kill " + std::to_string(k) + " at " + std::to_string(delay_s) +
                   " s of " + std::to_string(reference_s) + " s");
      const fs::path parent = root_ / (command.name + "_" + std::to_string(k));
      fs::remove_all(parent);
      fs::create_directories(parent);
      const fs::path out = parent / "out";
      prepare(out);
      const bool was_killed = StartAndKill(WithOut(command.args, out), parent, k, delay_s);
      if (was_killed) ++killed;
      // What the killed run left is refused, unless it is the finished output.
      if (was_killed && fs::exists(out)) {
        const RunResult validate = RunDnd({"validate", out.string()}, root_);
        if (validate.exit_code == 0) {
          finish(out);
          EXPECT_EQ(Differences(expected, Contents(out)), "")
              << "a killed run left an output that validates but differs";
          continue;
        }
      }
      for (const fs::directory_entry& e : fs::directory_iterator(parent)) {
        if (e.path().filename().string().find(".tmp-") == std::string::npos) continue;
        const RunResult validate = RunDnd({"validate", e.path().string()}, root_);
        EXPECT_NE(validate.exit_code, 0) << e.path() << " (a temporary folder) validates";
      }
      const fs::path planted = out / command.planted_temporary;
      if (!command.planted_temporary.empty() && fs::is_directory(planted.parent_path())) {
        WriteFileAtomic(planted, "a killed run's temporary");
      }
      const RunResult rerun = RunDnd(WithOut(command.args, out), root_);
      EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
      if (rerun.exit_code != 0) continue;
      // No temporary file is left inside the output: the rerun removed those of its own files.
      for (const fs::directory_entry& e : fs::recursive_directory_iterator(out)) {
        EXPECT_FALSE(IsTemporaryName(e.path().filename().string()))
            << e.path() << " (a temporary) is left after the rerun";
      }
      // The rerun removed the temporary folders and the lock that the killed run left beside
      // the output (dnd pack's), and the locks inside it (the ingest stages').
      for (const fs::directory_entry& e : fs::recursive_directory_iterator(parent)) {
        const std::string name = e.path().filename().string();
        EXPECT_FALSE(name.rfind("out.tmp-", 0) == 0 || e.path().extension() == ".lock")
            << e.path() << " is left after the rerun";
      }
      finish(out);
      EXPECT_EQ(Differences(expected, Contents(out)), "") << "the resumed run differs";
    }
    return killed;
  }

  static std::vector<std::string> Ingest(const std::vector<std::string>& stage) {
    std::vector<std::string> args = {"ingest",
                                     "kapture",
                                     "--input",
                                     (root_ / "syn/kapture").string(),
                                     "--out",
                                     "{out}",
                                     "--sparse",
                                     "none",
                                     "--test-sequences",
                                     "cam0",
                                     "--threads",
                                     "1",
                                     "--quiet"};
    args.insert(args.end(), stage.begin(), stage.end());
    return args;
  }

  // Runs `dnd ingest kapture` with `stage` into `out`.
  static void RunIngestStage(const std::vector<std::string>& stage, const fs::path& out) {
    const RunResult run = RunDnd(WithOut(Ingest(stage), out), root_);
    ASSERT_EQ(run.exit_code, 0) << run.err;
  }

  // A training pack of the synthetic capture (made once, for the tests below): root/train_pack.
  static fs::path TrainingPack() {
    const fs::path split = root_ / "train_split", pack = root_ / "train_pack";
    if (!fs::exists(split / "split.json")) RunIngestStage({}, split);
    if (!fs::exists(pack / "manifest.json")) {
      const RunResult run = RunDnd({"pack", "--split", split.string(), "--out", pack.string(),
                                    "--size", "96x64", "--partition", "train", "--quiet"},
                                   root_);
      EXPECT_EQ(run.exit_code, 0) << run.err;
    }
    return pack;
  }

  // Returns the number of complete step lines in RUN/log.csv (0 without the file).
  static int64_t StepLines(const fs::path& run) {
    std::error_code error;
    if (!fs::exists(run / "log.csv", error)) return 0;
    std::string text;
    try {
      text = ReadFileToString(run / "log.csv");
    } catch (const Error&) {
      return 0;
    }
    int64_t lines = 0;
    for (char c : text) lines += c == '\n' ? 1 : 0;
    return std::max<int64_t>(0, lines - 1);  // the header
  }

  // Starts `args`, SIGKILLs it as soon as `out`'s log.csv holds `kill_after_steps` steps (polled
  // every 2 ms, so the kill lands mid-training however loaded the machine is), waits for it,
  // and returns true when it was killed before it finished.
  static bool StartAndKillAfterSteps(const std::vector<std::string>& args, const fs::path& parent,
                                     const fs::path& out, int k, int64_t kill_after_steps) {
    const pid_t pid = testing_dnd::StartDnd(args, root_, parent / "log.txt");
    int status = 0;
    bool exited = false;
    int64_t seen = 0;
    while (!exited) {
      seen = StepLines(out);
      if (seen >= kill_after_steps) break;
      exited = ::waitpid(pid, &status, WNOHANG) == pid;
      if (!exited) std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    if (!exited) {
      ::kill(pid, SIGKILL);
      ::waitpid(pid, &status, 0);
    }
    const bool was_killed = WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
    std::printf("  kill %d after %lld logged steps (saw %lld): %s\n", k,
                static_cast<long long>(kill_after_steps), static_cast<long long>(seen),
                was_killed ? "killed" : "had finished");
    return was_killed;
  }

  // Kills `args` (a training) `kills` times, each after a seeded number of logged steps in
  // [1, last_kill_step], checks that the rerun finishes like the reference (`check`), and counts
  // the kills that left a checkpoint. Returns how many runs were killed before they finished.
  static int KillAndRerun(const std::string& name, const std::vector<std::string>& args, int kills,
                          int64_t last_kill_step, const std::function<void(const fs::path&)>& check,
                          std::mt19937* rng, int* left_checkpoint) {
    std::uniform_int_distribution<int64_t> when(1, last_kill_step);
    int killed = 0;
    for (int k = 0; k < kills; ++k) {
      const int64_t after_steps = when(*rng);
      SCOPED_TRACE(name + " kill " + std::to_string(k) + " after " + std::to_string(after_steps) +
                   " steps");
      const fs::path parent = root_ / (name + "_" + std::to_string(k));
      fs::remove_all(parent);
      fs::create_directories(parent);
      const fs::path out = parent / "out";
      if (StartAndKillAfterSteps(WithOut(args, out), parent, out, k, after_steps)) ++killed;
      if (fs::exists(out / "checkpoint_state.json")) {
        std::printf("    left checkpoint %s",
                    ReadFileToString(out / "checkpoint_state.json").c_str());
        ++*left_checkpoint;
      }
      const RunResult rerun = RunDnd(WithOut(args, out), root_);
      EXPECT_EQ(rerun.exit_code, 0) << rerun.err;
      if (rerun.exit_code == 0) check(out);
    }
    return killed;
  }

  static fs::path root_;
};

// Returns the "step,epoch,lr" columns of each line of RUN/log.csv after its header.
std::vector<std::string> LoggedSteps(const fs::path& run) {
  std::vector<std::string> steps;
  const std::vector<std::string> lines = ReadLines(run / "log.csv");
  for (size_t i = 1; i < lines.size(); ++i) {
    if (lines[i].empty()) continue;
    size_t end = 0;
    for (int comma = 0; comma < 3 && end != std::string::npos; ++comma) {
      end = lines[i].find(',', end + (comma > 0 ? 1 : 0));
    }
    steps.push_back(lines[i].substr(0, end));
  }
  return steps;
}

fs::path KillResume::root_;

const auto kNothing = [](const fs::path&) {};

TEST_F(KillResume, IngestAllStagesAndPackResumeAfterSigkill) {
  std::mt19937 rng(17);
  int killed = 0, points = 0;
  // --stage all.
  killed += KillAndResume({"ingest_all", Ingest({}), "gt_reason/cam0_000000.tmp-1-0-0.png"}, 4,
                          kNothing, kNothing, &rng);
  points += 4;
  // --stage model, then the frames of both shards and the merge.
  const auto frames_and_merge = [](const fs::path& out) {
    RunIngestStage({"--stage", "frames", "--shard", "0/2"}, out);
    RunIngestStage({"--stage", "frames", "--shard", "1/2"}, out);
    RunIngestStage({"--stage", "merge"}, out);
  };
  killed +=
      KillAndResume({"ingest_model", Ingest({"--stage", "model"}), "rgb/cam0_000000.tmp-1-0-0.png"},
                    4, kNothing, frames_and_merge, &rng);
  points += 4;
  // --stage frames --shard 0/2 after the model stage, then shard 1/2 and the merge.
  const auto model = [](const fs::path& out) { RunIngestStage({"--stage", "model"}, out); };
  const auto shard1_and_merge = [](const fs::path& out) {
    RunIngestStage({"--stage", "frames", "--shard", "1/2"}, out);
    RunIngestStage({"--stage", "merge"}, out);
  };
  killed += KillAndResume({"ingest_shard", Ingest({"--stage", "frames", "--shard", "0/2"}),
                           "gt/cam0_000000.tmp-1-0-0.png"},
                          4, model, shard1_and_merge, &rng);
  points += 4;
  // --stage merge after every shard.
  const auto model_and_frames = [](const fs::path& out) {
    RunIngestStage({"--stage", "model"}, out);
    RunIngestStage({"--stage", "frames", "--shard", "0/2"}, out);
    RunIngestStage({"--stage", "frames", "--shard", "1/2"}, out);
  };
  killed += KillAndResume({"ingest_merge", Ingest({"--stage", "merge"}), "split.tmp-1-0-0.json"}, 4,
                          model_and_frames, kNothing, &rng);
  points += 4;
  // dnd pack of the reference split's training frames (with DIS flow: the slow part).
  const std::string split = (root_ / "ref_ingest_all").string();
  killed += KillAndResume({"pack",
                           {"pack", "--split", split, "--out", "{out}", "--size", "96x64",
                            "--partition", "train", "--quiet"},
                           ""},
                          4, kNothing, kNothing, &rng);
  points += 4;
  std::printf("kill points: %d, killed before finishing: %d\n", points, killed);
  EXPECT_EQ(points, 20);
  // A kill that comes after the run finished tests nothing: most must land mid-run.
  EXPECT_GE(killed, 16);
}

TEST_F(KillResume, ASecondRunOfAShardOrPackRefusesAndAStaleLockIsTakenOver) {
  const fs::path out = root_ / "locks" / "split";
  fs::remove_all(out.parent_path());
  RunIngestStage({"--stage", "model"}, out);
  // Shard 0/2 held by a live process (this test, standing in for a second job), written as
  // `dnd` writes it: one error line naming the lock, pid and host; shard 1/2 is another unit.
  const std::string me = std::to_string(getpid()) + " " + HostName() + "\n";
  const fs::path shard_lock = out / "shards" / "shard_0_of_2.lock";
  WriteFileAtomic(shard_lock, me);
  const RunResult refused =
      RunDnd(WithOut(Ingest({"--stage", "frames", "--shard", "0/2"}), out), root_);
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_EQ(refused.err.substr(refused.err.find("error: ")),
            "error: " + shard_lock.string() + ": ingest shard 0/2 is held by pid " +
                std::to_string(getpid()) + " on host " + HostName() +
                " (remove the lock file if that process is gone)\n");
  EXPECT_FALSE(fs::exists(out / "shards" / "shard_0_of_2.json"));
  RunIngestStage({"--stage", "frames", "--shard", "1/2"}, out);
  // A lock whose process is gone (pid beyond pid_max) is taken over.
  WriteFileAtomic(shard_lock, "99999999 " + HostName() + "\n");
  RunIngestStage({"--stage", "frames", "--shard", "0/2"}, out);
  EXPECT_FALSE(fs::exists(shard_lock));
  RunIngestStage({"--stage", "merge"}, out);
  EXPECT_EQ(RunDnd({"validate", out.string()}, root_).exit_code, 0);
  // dnd pack: <out>.lock beside the pack.
  const fs::path pack = root_ / "locks" / "pack";
  const std::vector<std::string> pack_args = {"pack",  "--split",     out.string(),
                                              "--out", pack.string(), "--size",
                                              "96x64", "--no-flow",   "--quiet"};
  WriteFileAtomic(pack.string() + ".lock", me);
  const RunResult pack_refused = RunDnd(pack_args, root_);
  EXPECT_EQ(pack_refused.exit_code, 1);
  EXPECT_NE(pack_refused.err.find("pack.lock: the pack " + pack.string() + " is held by pid " +
                                  std::to_string(getpid())),
            std::string::npos)
      << pack_refused.err;
  EXPECT_FALSE(fs::exists(pack));
  WriteFileAtomic(pack.string() + ".lock", "99999999 " + HostName() + "\n");
  EXPECT_EQ(RunDnd(pack_args, root_).exit_code, 0);
  EXPECT_FALSE(fs::exists(pack.string() + ".lock"));
  EXPECT_TRUE(fs::exists(pack / "manifest.json"));
}

TEST_F(KillResume, TrainResumesFromItsLastCheckpointAfterSigkill) {
  if (RunDnd({"train", "--help"}, root_).exit_code != 0) GTEST_SKIP() << "no dnd train here";
  const fs::path pack = TrainingPack();
  // Epochs of 5 steps (10 centres, batch 2), stopped by --max-steps in the middle of the third:
  // kills land before the first checkpoint (written at each epoch's end; the rerun starts over)
  // and after one (the rerun resumes from step 5 or 10).
  const int64_t max_steps = 13;
  const std::vector<std::string> train = {
      "train",     "--pack", pack.string(),     "--out", "{out}",       "--resume",
      "--epochs",  "3",      "--batch",         "2",     "--max-steps", std::to_string(max_steps),
      "--resnet",  "18",     "--base-channels", "8",     "--max-depth", "10",
      "--threads", "1",      "--workers",       "1",     "--quiet"};
  const fs::path ref = root_ / "ref_train";
  fs::remove_all(ref);
  const auto start = std::chrono::steady_clock::now();
  const RunResult reference = RunDnd(WithOut(train, ref), root_);
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  const double reference_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("train: uninterrupted %.2f s\n", reference_s);
  const std::vector<std::string> expected = LoggedSteps(ref);
  ASSERT_EQ(expected.size(), static_cast<size_t>(max_steps));
  ASSERT_EQ(expected.back().substr(0, 5), "13,2,") << "the last step is not in the 3rd epoch";
  const auto check = [&](const fs::path& out) {
    // The same steps, epochs and learning rates, each once and in order.
    EXPECT_EQ(LoggedSteps(out), expected);
    EXPECT_EQ(ReadFileToString(out / "checkpoint_state.json"),
              "{\"epoch\":2,\"step\":" + std::to_string(max_steps) + "}\n");
    EXPECT_TRUE(fs::exists(out / "model.pt"));
    EXPECT_FALSE(fs::exists(out / "rank_0.lock"));
  };
  std::mt19937 rng(1701);
  int left_checkpoint = 0;
  // Kill points after 1 .. 11 logged steps: before the first checkpoint (step 5) and after it.
  const int killed = KillAndRerun("train", train, 4, max_steps - 2, check, &rng, &left_checkpoint);
  std::printf("train kill points: 4, killed before finishing: %d, after a checkpoint: %d\n", killed,
              left_checkpoint);
  EXPECT_GE(killed, 3);
  EXPECT_GE(left_checkpoint, 1) << "no kill came after a checkpoint: resuming was not tested";
}

}  // namespace
}  // namespace dnd
