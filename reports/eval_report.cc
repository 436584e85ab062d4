#include "reports/eval_report.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <mutex>

#include <malloc.h>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "reports/audit_section.h"
#include "reports/colormap.h"
#include "reports/frame_pages.h"
#include "reports/html_report.h"
#include "reports/qualitative_grid.h"
#include "reports/report_plots.h"
#include "reports/report_tables.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/provenance.h"
#include "util/string_util.h"
#include "util/version.h"

namespace dnd {

namespace fs = std::filesystem;

void EvaluationReportOptions::Check() const {
  dnd::Check(num_examples >= 0 && num_examples <= 50, "report: num_examples must be in [0, 50]");
  dnd::Check(worst_frames >= 0, "report: worst_frames must be >= 0");
  dnd::Check(threads >= 0, "report: threads must be >= 0");
  if (views_3d) view_3d_options.Check();
  dnd::Check(grid_frames_file.empty() || std::filesystem::exists(grid_frames_file),
             "report: ", grid_frames_file, ": no such file");
}

namespace {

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

// The figures decode and drop a dozen multi-megabyte maps per frame. With glibc's defaults each
// was mapped and unmapped (or trimmed off the heap) and faulted in again on every frame, which
// took about half the report's CPU time (README "Reports"); these thresholds keep the pages in
// the heap for reuse. Process-wide, set once; the heap then keeps up to 256 MiB of free memory.
void KeepLargeBuffersInHeap() {
  static std::once_flag once;
  std::call_once(once, [] {
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
  });
}

}  // namespace

void WriteEvaluationReport(const Split& split, const std::vector<ReportMethod>& methods,
                           const EvaluationReportOptions& options, const fs::path& out_dir) {
  options.Check();
  KeepLargeBuffersInHeap();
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
      "examples</a><a href=\"#worst\">worst frames</a><a href=\"#conventions\">conventions</a><a "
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

  // Figures: predictions opened once for the qualitative grid and the frame pages.
  std::vector<PredictionSource> sources;
  sources.reserve(methods.size());
  std::vector<FigureMethod> figure_methods;
  for (size_t m = 0; m < methods.size(); ++m) {
    if (!methods[m].prediction_path.empty()) {
      sources.push_back(PredictionSource::Open(methods[m].prediction_path));
    }
    figure_methods.push_back(
        {&results[m], methods[m].prediction_path.empty() ? nullptr : &sources.back()});
  }
  // The qualitative grid: the frames of the given list, else those with the largest spread.
  std::vector<FrameSpread> rows;
  if (!options.grid_frames_file.empty()) {
    for (const std::string& line : ReadLines(options.grid_frames_file)) {
      const std::vector<std::string> fields = SplitAndTrim(line, '\t');
      if (fields.empty() || fields[0].empty() || fields[0][0] == '#') continue;
      rows.push_back({fields[0], 0.0});
    }
  } else {
    rows = LargestSpreadFrames(results, static_cast<size_t>(options.num_examples));
  }
  // Their 3D views, linked from the grid and from their frame pages.
  ExampleViews3d views_3d;
  if (options.views_3d) {
    std::vector<std::string> ids;
    for (const FrameSpread& row : rows) ids.push_back(row.frame_id);
    views_3d = WriteExampleViews3d(split, ids, figure_methods, options.view_3d_options, out_dir);
  }
  std::map<std::string, std::string> pages;
  if (options.frame_pages) {
    FramePageOptions page_options;
    page_options.views_3d = &views_3d.frames;
    page_options.threads = options.threads;
    page_options.title = options.title;
    pages = WriteFramePages(split, results, figure_methods, page_options, out_dir);
    report.AddHtml("<a id=\"worst\"></a>");
    report.AddHeading("Worst " + std::to_string(options.worst_frames) +
                      " frames per method (F+B Abs Rel; each links to its page)");
    report.AddHtml(WorstFramesHtml(results, pages, static_cast<size_t>(options.worst_frames)));
  }

  report.AddHtml("<a id=\"examples\"></a>");
  if (!rows.empty()) {
    report.AddHeading(
        "Qualitative grid: frames with the largest spread between methods (listed "
        "in qualitative_frames.txt; jet: near = red, far = blue; grey = no value)");
  }
  if (!rows.empty() && !options.views_3d) {
    report.AddParagraph("3D views: not written (--no-3d).");
  } else if (!views_3d.note.empty()) {
    report.AddParagraph(views_3d.note);
  }
  AddQualitativeGrid(split, rows, figure_methods, views_3d.frames, out_dir, &report);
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
