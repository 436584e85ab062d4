#include <cstdio>
#include <filesystem>

#include "cli/commands.h"
#include "core/split.h"
#include "ingest/audit/gt_audit.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/option_parser.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace {

std::vector<double> ParseEdges(const std::string& text, const std::string& flag) {
  std::vector<double> edges;
  for (const std::string& part : SplitAndTrim(text, ',')) {
    const std::optional<double> v = ParseDouble(part);
    Check(v.has_value(), "--", flag, ": '", part, "' is not a number");
    edges.push_back(*v);
  }
  return edges;
}

int RunAudit(const CommandArgs& args, const std::string& kind) {
  std::string split_dir, oracle, out, images, partition = "train,test";
  std::string depth_bins = "0,5,10,20", speed_bins = "0,0.1,0.5,1.0,1.3";
  int64_t limit_frames = 0;
  bool no_images = false;
  OptionParser parser(
      "dnd audit " + kind + " --split SPLIT --oracle DIR [--out AUDIT.json] [--images DIR]",
      "Measure the split's " + std::string(kind == "gt" ? "ground truth" : "sparse input") +
          " against the exact depth of a synthetic capture's oracle, per region (F = person "
          "pixels, B = the rest), depth bin and person-speed bin.");
  parser.AddString("split", &split_dir, "The split to audit.", true);
  parser.AddString("oracle", &oracle, "A `dnd synth` output folder (or its oracle/ folder).",
                   true);
  parser.AddString("out", &out, "AUDIT.json to write (default: print only).");
  parser.AddString("images", &images,
                   "Folder for one PNG per frame with the bad pixels marked (default: beside "
                   "--out, <out without .json>_images).");
  parser.AddFlag("no-images", &no_images, "Write no per-frame PNGs.");
  parser.AddString("partition", &partition, "Comma list of partitions to audit: train, test.");
  parser.AddString("depth-bins", &depth_bins, "Lower edges of the depth bins in metres.");
  parser.AddString("speed-bins", &speed_bins, "Lower edges of the person-speed bins in m/s.");
  parser.AddInt("limit-frames", &limit_frames, "Audit at most N frames, spread evenly (0 = all).");
  if (!parser.Parse(args)) return 0;
  OracleAuditOptions options;
  options.kind = kind;
  options.partitions = SplitAndTrim(partition, ',');
  options.depth_bins_m = ParseEdges(depth_bins, "depth-bins");
  options.speed_bins_mps = ParseEdges(speed_bins, "speed-bins");
  options.limit_frames = limit_frames;
  if (!no_images) {
    if (!images.empty()) {
      options.image_dir = images;
    } else if (!out.empty()) {
      std::filesystem::path base = out;
      options.image_dir = base.replace_extension().string() + "_images";
    }
  }
  options.Check();
  const dnd::Split split = ReadSplit(split_dir);
  const OracleAudit audit = AuditAgainstOracle(split, oracle, options);
  std::printf("audit %s of %s: %lld frames (%lld without oracle, %lld without %s)\n", kind.c_str(),
              split_dir.c_str(), static_cast<long long>(audit.frames),
              static_cast<long long>(audit.frames_without_oracle),
              static_cast<long long>(audit.frames_without_value), kind.c_str());
  for (const std::string region : {"F", "B"}) {
    std::printf("%s\n", AuditSummaryLine(audit.Find(region, "all", "all")).c_str());
  }
  if (!out.empty()) {
    nlohmann::json j = OracleAuditToJson(audit, split, oracle, options);
    Provenance provenance = Provenance::ForCurrentProcess();
    provenance.options = parser.Values();
    provenance.AddInputHash("split", split_dir, SplitHash(split_dir));
    j["provenance"] = nlohmann::json::parse(provenance.ToJson());
    WriteFileAtomic(out, j.dump(2) + "\n");
    std::printf("wrote %s\n", out.c_str());
  }
  return 0;
}

}  // namespace

int RunAuditGtCommand(const CommandArgs& args) { return RunAudit(args, "gt"); }

int RunAuditSparseCommand(const CommandArgs& args) { return RunAudit(args, "sparse"); }

}  // namespace dnd
