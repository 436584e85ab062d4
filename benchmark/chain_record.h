// The record of `dnd bench chain`: per stage its cost and throughput, and the peers beside it.
//
// DIR/chain.json (schema "dnd.bench_chain"), field by field:
//   schema, version        "dnd.bench_chain", 1
//   command                the command line
//   frames, cameras, width, height, seed, train_steps, train_size, threads   the options
//   machine                {threads: hardware threads, loadavg_1min_start, loadavg_1min_end}
//   stages                 one object per stage, in chain order:
//     name                 e.g. "synth", "ingest.colmap", "fill.ip_basic", "eval"
//     ran                  true when it ran; false with `skipped` saying why
//     skipped              the reason (absent when it ran)
//     command              the dnd command(s) it ran (shown form)
//     wall_s, cpu_s        wall and CPU seconds (user + system of its child processes);
//                          sub-stages measured inside a process (ingest.*) have cpu_s null
//     peak_rss_mib         the largest peak RSS of its child processes (null for sub-stages)
//     unit                 what `work` counts: frames, images, points, steps, Mpixel
//     work                 how many units it processed
//     per_s                work / seconds: the throughput in the stage's unit
//     per_cpu_s            work / cpu_s (null without cpu_s): what a loaded machine distorts less
//     note                 how per_s was measured (which seconds)
//     peers                [{name, ran, skipped, per_s (same unit), ratio (stage per_s /
//                          peer per_s), note}]
//   provenance             Provenance::ForCurrentProcess() with the options
// DIR/chain.md             the same as a markdown table.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace dnd {

// The program a user would otherwise run for a stage, measured in the same run.
struct ChainPeer {
  std::string name;
  // Empty when it ran; otherwise why not.
  std::string skipped;
  // Throughput in the stage's unit.
  double per_s = 0;
  std::string note;
};

// One stage of the chain.
struct ChainStage {
  std::string name;
  // Empty when it ran; otherwise why not.
  std::string skipped;
  std::vector<std::string> commands;
  double wall_s = 0;
  // Unset for sub-stages timed inside another stage's process.
  std::optional<double> cpu_s;
  std::optional<double> peak_rss_mib;
  std::string unit;
  double work = 0;
  double per_s = 0;
  std::string note;
  std::vector<ChainPeer> peers;

  // True when the stage ran.
  bool ran() const { return skipped.empty(); }
};

// The timings `dnd ingest kapture` prints in its summary (kapture_ingest_options.cc).
struct IngestTimings {
  double frames_s = 0;
  int64_t frames_processed = 0;
  double colmap_s = 0;
  // LiDAR points loaded and their (loaded + de-skewed + projected) rate on the ingest's threads.
  double lidar_points = 0;
  double lidar_mpoints_per_s = 0;
  bool has_lidar = false;
};

// Parses the "seconds: frames ..." and "ground truth: ..." lines of an ingest log; throws
// dnd::Error naming `source` when the seconds line is missing.
IngestTimings ParseIngestTimings(const std::string& log, const std::string& source);

// Returns the sum of the "metric kernel N s" lines that `dnd eval --timings` printed into `log`
// (0 when there are none).
double SumEvalKernelSeconds(const std::string& log);

// Returns stage.per_s / peer.per_s, or NaN when either is not positive or the peer did not run.
double PeerRatio(const ChainStage& stage, const ChainPeer& peer);

// Converts the stages to chain.json's `stages` array.
nlohmann::json ChainStagesToJson(const std::vector<ChainStage>& stages);

// Returns the markdown table of the stages (one row per stage, its peers in the last column).
std::string ChainStagesMarkdown(const std::vector<ChainStage>& stages);

}  // namespace dnd
