#include "reports/eval_report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "reports/audit_section.h"
#include "reports/colormap.h"
#include "reports/html_report.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"

namespace dnd {

namespace fs = std::filesystem;

void EvaluationReportOptions::Check() const {
  dnd::Check(num_examples >= 0 && num_examples <= 50, "report: num_examples must be in [0, 50]");
}

namespace {

std::string Cell(const EvaluationResult& result, double DepthMetrics::*member, bool percent) {
  const RegionSummary& fb = result.regions[kRegionFB];
  const RegionSummary& f = result.regions[kRegionF];
  char buffer[64];
  auto format = [&](const RegionSummary& region) {
    if (region.num_images == 0) return std::string("-");
    const double v = region.mean.*member;
    std::snprintf(buffer, sizeof(buffer), percent ? "%.3f" : "%.3f", v);
    return std::string(buffer);
  };
  return format(fb) + " / " + format(f);
}

DepthMap LoadDepthOrEmpty(const Split& split, const FrameRecord& frame, const std::string& kind,
                          const std::string& relative) {
  if (relative.empty()) return DepthMap();
  DepthEncoding encoding;
  const auto it = split.info.encodings.find(kind);
  encoding = it != split.info.encodings.end() ? it->second : DepthEncoding{"auto", 0};
  return ReadDepth(split.Resolve(relative), encoding, frame.camera.width, frame.camera.height);
}

// Returns `depth` with every valid pixel spread over its 3x3 neighbourhood where that has no
// value, so that single-pixel samples are visible in a figure (display only).
DepthMap DilateForDisplay(const DepthMap& depth) {
  DepthMap shown = depth;
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at(x, y);
      if (d <= 0) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx >= 0 && ny >= 0 && nx < depth.width && ny < depth.height &&
              depth.at(nx, ny) <= 0) {
            shown.at(nx, ny) = d;
          }
        }
      }
    }
  }
  return shown;
}

}  // namespace

void WriteEvaluationReport(const Split& split, const std::vector<ReportMethod>& methods,
                           const EvaluationReportOptions& options, const fs::path& out_dir) {
  options.Check();
  std::vector<EvaluationResult> results;
  for (const ReportMethod& method : methods) {
    results.push_back(ReadResult(method.result_path));
    const std::string hash = SplitHash(split.dir);
    if (!results.back().split_hash.empty() && results.back().split_hash != hash) {
      Fail(method.result_path.string(), ": was evaluated on another split (hash ",
           results.back().split_hash.substr(0, 12), ", this split ", hash.substr(0, 12), ")");
    }
  }
  CreateDirectories(out_dir / "examples");
  HtmlReport report(options.title);
  for (const std::string& note : options.notes) report.AddParagraph(note);

  report.AddHeading("Results (each cell: F+B / F, per-image mean)");
  const std::vector<std::string> header = {"method",   "Abs Rel",  "Sq Rel",
                                           "RMSE (m)", "RMSE log", "δ<1.25",
                                           "δ<1.25²",  "δ<1.25³",  "images F+B / F"};
  std::vector<std::vector<std::string>> rows;
  for (const EvaluationResult& result : results) {
    rows.push_back(
        {result.method, Cell(result, &DepthMetrics::abs_rel, false),
         Cell(result, &DepthMetrics::sq_rel, false), Cell(result, &DepthMetrics::rmse_m, false),
         Cell(result, &DepthMetrics::rmse_log, false), Cell(result, &DepthMetrics::delta1, true),
         Cell(result, &DepthMetrics::delta2, true), Cell(result, &DepthMetrics::delta3, true),
         std::to_string(result.regions[kRegionFB].num_images) + " / " +
             std::to_string(result.regions[kRegionF].num_images)});
  }
  report.AddTable(header, rows, {0, 1, 1, 1, 1, -1, -1, -1, 0});
  if (!results.empty()) {
    report.AddHeading("Conventions");
    report.AddPreformatted(DescribeProtocol(results.front().protocol));
    report.AddHeading("Terminal table");
    report.AddPreformatted(FormatTable(results));
  }

  // The audits of the split's ground truth and sparse input, when `dnd audit` wrote them there.
  AddAuditSection(split.dir / kGtAuditFileName, &report);
  AddAuditSection(split.dir / kSparseAuditFileName, &report);

  // Examples: the test frames with ground truth and the most person pixels.
  std::vector<size_t> candidates;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const FrameRecord& frame = split.frames[i];
    if (frame.partition == Partition::kTest && !frame.gt.empty()) candidates.push_back(i);
  }
  std::stable_sort(candidates.begin(), candidates.end(), [&](size_t a, size_t b) {
    return split.frames[a].stats.crowd_density > split.frames[b].stats.crowd_density;
  });
  if (candidates.size() > static_cast<size_t>(options.num_examples)) {
    candidates.resize(static_cast<size_t>(options.num_examples));
  }
  std::vector<PredictionSource> sources;
  std::vector<std::string> names;
  for (size_t m = 0; m < methods.size(); ++m) {
    if (methods[m].prediction_path.empty()) continue;
    sources.push_back(PredictionSource::Open(methods[m].prediction_path));
    names.push_back(results[m].method);
  }
  if (!candidates.empty()) {
    report.AddHeading("Examples (jet: near = red, far = blue; grey = no value)");
  }
  for (size_t i : candidates) {
    const FrameRecord& frame = split.frames[i];
    const DepthMap gt = LoadDepthOrEmpty(split, frame, "gt", frame.gt);
    const auto range = DepthPercentiles(gt, 2, 98);
    std::vector<std::pair<std::string, std::string>> row;
    auto save = [&](const std::string& what, const RgbImage& image, const std::string& caption) {
      const std::string relative = "examples/" + frame.id + "_" + what + ".png";
      WriteRgb(out_dir / relative, image);
      row.emplace_back(relative, caption);
    };
    RgbImage rgb = ReadRgb(split.Resolve(frame.rgb));
    if (!frame.mask.empty()) OverlayMaskOutline(ReadInstanceMask(split.Resolve(frame.mask)), &rgb);
    char caption[128];
    std::snprintf(caption, sizeof(caption), "%s (%.1f %% person pixels)", frame.id.c_str(),
                  100.0 * std::max(0.0, frame.stats.crowd_density));
    save("rgb", rgb, caption);
    if (!frame.sparse.empty()) {
      // Sparse points are single pixels: dilate them for display only.
      const DepthMap sparse = LoadDepthOrEmpty(split, frame, "sparse", frame.sparse);
      const DepthMap shown = DilateForDisplay(sparse);
      save("sparse", ColorizeDepth(shown, range[0], range[1]),
           "sparse input (" + std::to_string(CountValidDepth(sparse)) + " px)");
    }
    save("gt", ColorizeDepth(DilateForDisplay(gt), range[0], range[1]),
         "ground truth (LiDAR; dilated for display)");
    report.AddImageRow(row);
    row.clear();
    for (size_t m = 0; m < sources.size(); ++m) {
      if (!sources[m].Has(frame.id)) continue;
      DepthMap pred = sources[m].Load(frame.id, frame.camera.width, frame.camera.height);
      if (pred.width != gt.width || pred.height != gt.height) continue;
      std::string safe = names[m];
      for (char& c : safe) {
        if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
      }
      save(safe, ColorizeDepth(pred, range[0], range[1]), names[m]);
      save(safe + "_err", ColorizeError(pred, gt, 0.3), names[m] + " |d-d*|/d* (0..0.3)");
    }
    if (!row.empty()) report.AddImageRow(row);
  }
  report.Write(out_dir / "index.html");
  Provenance provenance = Provenance::ForCurrentProcess();
  for (size_t m = 0; m < methods.size(); ++m) {
    provenance.AddInputFile("result_" + std::to_string(m), methods[m].result_path);
  }
  provenance.WriteToDirectory(out_dir);
}

}  // namespace dnd
