#include "benchmark/chain_record.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <regex>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {

namespace {

using nlohmann::json;

json OptionalNumber(const std::optional<double>& value) {
  return value ? json(*value) : json(nullptr);
}

std::string Format(const char* format, double value) {
  char text[64];
  std::snprintf(text, sizeof(text), format, value);
  return text;
}

// Formats a throughput with three significant digits.
std::string Rate(double value) {
  if (value >= 100) return Format("%.0f", value);
  if (value >= 10) return Format("%.1f", value);
  return Format("%.2f", value);
}

}  // namespace

IngestTimings ParseIngestTimings(const std::string& log, const std::string& source) {
  IngestTimings timings;
  static const std::regex seconds_line(
      R"(seconds: frames ([0-9.]+) \([0-9.]+ frames/s, ([0-9]+) frames processed\), colmap )"
      R"(([0-9.]+))");
  std::smatch match;
  Check(std::regex_search(log, match, seconds_line), source,
        ": no 'seconds: frames ..., colmap ...' line (did dnd ingest kapture finish?)");
  timings.frames_s = std::stod(match[1]);
  timings.frames_processed = std::stoll(match[2]);
  timings.colmap_s = std::stod(match[3]);
  static const std::regex lidar_line(
      R"(ground truth: ([0-9.]+) M points loaded.*LiDAR points \(loaded\+de-skewed\+projected\)/s )"
      R"(on [0-9]+ threads: ([0-9.]+) M)");
  if (std::regex_search(log, match, lidar_line)) {
    timings.has_lidar = true;
    timings.lidar_points = std::stod(match[1]) * 1e6;
    timings.lidar_mpoints_per_s = std::stod(match[2]);
  }
  return timings;
}

double SumEvalKernelSeconds(const std::string& log) {
  static const std::regex kernel_line(R"(\n  metric kernel +([0-9.]+) s)");
  double total = 0;
  for (auto it = std::sregex_iterator(log.begin(), log.end(), kernel_line);
       it != std::sregex_iterator(); ++it) {
    total += std::stod((*it)[1]);
  }
  return total;
}

double PeerRatio(const ChainStage& stage, const ChainPeer& peer) {
  if (!stage.ran() || !peer.skipped.empty() || stage.per_s <= 0 || peer.per_s <= 0) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  return stage.per_s / peer.per_s;
}

json ChainStagesToJson(const std::vector<ChainStage>& stages) {
  json out = json::array();
  for (const ChainStage& stage : stages) {
    json s;
    s["name"] = stage.name;
    s["ran"] = stage.ran();
    if (!stage.ran()) s["skipped"] = stage.skipped;
    s["command"] = stage.commands;
    s["wall_s"] = stage.wall_s;
    s["cpu_s"] = OptionalNumber(stage.cpu_s);
    s["peak_rss_mib"] = OptionalNumber(stage.peak_rss_mib);
    s["unit"] = stage.unit;
    s["work"] = stage.work;
    s["per_s"] = stage.per_s;
    s["per_cpu_s"] =
        stage.cpu_s && *stage.cpu_s > 0 ? json(stage.work / *stage.cpu_s) : json(nullptr);
    s["note"] = stage.note;
    json peers = json::array();
    for (const ChainPeer& peer : stage.peers) {
      json p;
      p["name"] = peer.name;
      p["ran"] = peer.skipped.empty();
      if (!peer.skipped.empty()) p["skipped"] = peer.skipped;
      p["per_s"] = peer.per_s;
      const double ratio = PeerRatio(stage, peer);
      p["ratio"] = std::isnan(ratio) ? json(nullptr) : json(ratio);
      p["note"] = peer.note;
      peers.push_back(p);
    }
    s["peers"] = peers;
    out.push_back(s);
  }
  return out;
}

std::string ChainStagesMarkdown(const std::vector<ChainStage>& stages) {
  std::string out =
      "| stage | wall s | CPU s | peak RSS MiB | throughput | per CPU-s | peers (ratio = dnd / "
      "peer) |\n"
      "|---|---:|---:|---:|---|---:|---|\n";
  for (const ChainStage& stage : stages) {
    if (!stage.ran()) {
      out += StrCat("| ", stage.name, " | | | | skipped: ", stage.skipped, " | | |\n");
      continue;
    }
    std::vector<std::string> peers;
    for (const ChainPeer& peer : stage.peers) {
      const double ratio = PeerRatio(stage, peer);
      if (std::isnan(ratio)) {
        peers.push_back(StrCat(peer.name, ": skipped (", peer.skipped, ")"));
      } else {
        peers.push_back(StrCat(peer.name, " ", Rate(peer.per_s), " ", stage.unit,
                               "/s: ", Format("%.2fx", ratio)));
      }
    }
    out += StrCat("| ", stage.name, " | ", Format("%.2f", stage.wall_s), " | ",
                  stage.cpu_s ? Format("%.2f", *stage.cpu_s) : "-", " | ",
                  stage.peak_rss_mib ? Format("%.0f", *stage.peak_rss_mib) : "-", " | ",
                  Rate(stage.per_s), " ", stage.unit, "/s | ",
                  stage.cpu_s && *stage.cpu_s > 0 ? Rate(stage.work / *stage.cpu_s) : "-", " | ",
                  Join(peers, "; "), " |\n");
  }
  return out;
}

}  // namespace dnd
