#include "reports/eval_report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "reports/audit_section.h"
#include "reports/colormap.h"
#include "reports/html_report.h"
#include "reports/report_plots.h"
#include "reports/report_tables.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"
#include "util/version.h"

namespace dnd {

namespace fs = std::filesystem;

void EvaluationReportOptions::Check() const {
  dnd::Check(num_examples >= 0 && num_examples <= 50, "report: num_examples must be in [0, 50]");
}

namespace {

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

// The conventions of the first result (and a warning when others differ), then the provenance:
// this report's command and inputs, and the command that made each RESULT.
void AddConventionsAndProvenance(const std::vector<EvaluationResult>& results,
                                 const Provenance& provenance, HtmlReport* report) {
  report->AddHtml("<a id=\"conventions\"></a>");
  if (!results.empty()) {
    report->AddHeading("Conventions");
    report->AddPreformatted(DescribeProtocol(results.front().protocol));
    for (const EvaluationResult& result : results) {
      if (ResolvedProtocolToJson(result.protocol) != ResolvedProtocolToJson(results[0].protocol)) {
        report->AddParagraph("warning: " + result.method + " was evaluated with other conventions");
      }
    }
  }
  report->AddHtml("<a id=\"provenance\"></a>");
  report->AddHeading("Provenance");
  std::string text = "report: " + provenance.command_line + "\ndnd " + DndVersion() + " (git " +
                     DndGitHash() + ")\n";
  for (const auto& [name, input] : provenance.inputs) {
    text += name + ": " + input.first + " sha256 " + input.second + "\n";
  }
  for (const EvaluationResult& result : results) {
    text += "\n" + result.method + ": " + result.prediction_path + " (" + result.prediction_kind +
            ", alignment " + result.alignment +
            ")\n  evaluated by: " + result.provenance.value("command_line", std::string("?")) +
            "\n  dnd " + result.provenance.value("version", std::string("?")) + " (git " +
            result.provenance.value("git_hash", std::string("?")) + ")\n";
  }
  report->AddPreformatted(text);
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
  size_t reference = 0;
  if (!options.reference.empty()) {
    reference = results.size();
    for (size_t m = 0; m < results.size(); ++m) {
      if (results[m].method == options.reference) reference = m;
    }
    Check(reference < results.size(), "report: --reference ", options.reference,
          " is not one of the methods");
  }
  HtmlReport report(options.title);
  for (const std::string& note : options.notes) report.AddParagraph(note);
  const bool has_audit =
      fs::exists(split.dir / kGtAuditFileName) || fs::exists(split.dir / kSparseAuditFileName);
  std::string nav =
      "<nav><a href=\"#results\">results</a><a href=\"#compare\">paired "
      "differences</a><a href=\"#plots\">plots</a><a href=\"#examples\">"
      "examples</a><a href=\"#conventions\">conventions</a><a "
      "href=\"#provenance\">provenance</a>";
  if (has_audit) nav += "<a href=\"audit.html\">ground-truth audit</a>";
  report.AddHtml(nav + "</nav>");

  // One table per dataset (results of one split share it; kept in the given order).
  std::vector<std::string> datasets;
  for (const EvaluationResult& result : results) {
    if (std::find(datasets.begin(), datasets.end(), result.dataset) == datasets.end()) {
      datasets.push_back(result.dataset);
    }
  }
  report.AddHtml("<a id=\"results\"></a>");
  for (const std::string& dataset : datasets) {
    std::vector<EvaluationResult> rows;
    for (const EvaluationResult& result : results) {
      if (result.dataset == dataset) rows.push_back(result);
    }
    report.AddHeading("Results" + (dataset.empty() ? std::string() : " on " + dataset) +
                      " (each cell: F+B / F, per-image mean; second line: 95 % bootstrap "
                      "interval; best in bold; click a heading to sort)");
    AddResultsTable(rows, &report);
  }
  if (results.size() > 1) {
    report.AddHtml("<a id=\"compare\"></a>");
    report.AddHeading("Paired differences against " + results[reference].method +
                      " (dnd compare: method - reference, F+B / F; green: better, red: worse, "
                      "95 % paired bootstrap interval excludes 0)");
    AddComparisonMatrix(results, reference, &report);
  }
  report.AddHtml("<a id=\"plots\"></a>");
  const std::string bins = DepthBinPlotsHtml(results);
  report.AddHeading("Error per ground-truth depth bin");
  if (bins.empty()) {
    report.AddParagraph(
        "No depth bins in these RESULT files (evaluate with dnd eval --depth-bins).");
  } else {
    report.AddHtml(bins);
  }
  report.AddHeading("Error against crowd density");
  report.AddHtml(CrowdDensityPlotHtml(results, split));
  report.AddHeading("Per-image Abs Rel (F+B)");
  report.AddHtml(AbsRelHistogramsHtml(results));

  // The audits of the split's ground truth and sparse input, when `dnd audit` wrote them there,
  // on a page of their own.
  if (has_audit) {
    HtmlReport audit(options.title + ": ground-truth audit");
    audit.AddHtml("<nav><a href=\"index.html\">back to the report</a></nav>");
    AddAuditSection(split.dir / kGtAuditFileName, &audit);
    AddAuditSection(split.dir / kSparseAuditFileName, &audit);
    audit.Write(out_dir / "audit.html");
  }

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
  report.AddHtml("<a id=\"examples\"></a>");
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
  Provenance provenance = Provenance::ForCurrentProcess();
  for (size_t m = 0; m < methods.size(); ++m) {
    provenance.AddInputFile("result_" + std::to_string(m), methods[m].result_path);
  }
  provenance.AddInputHash("split", split.dir.string(), SplitHash(split.dir));
  AddConventionsAndProvenance(results, provenance, &report);
  report.Write(out_dir / "index.html");
  provenance.WriteToDirectory(out_dir);
}

}  // namespace dnd
