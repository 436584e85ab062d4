#include "benchmark/experiment_curves.h"

#include <cmath>
#include <map>

#include "metrics/evaluate.h"
#include "reports/report_tables.h"
#include "reports/svg_plot.h"

namespace dnd {

std::string SweepCurvesHtml(const TableInput& input, const ExperimentDataset& dataset) {
  const ExperimentSpec& spec = *input.spec;
  if (spec.sweep.points.empty()) return "";
  const auto x_of = [&](double x) { return spec.sweep.log_x ? std::log10(x) : x; };
  std::string html;
  bool any = false;
  for (const char* metric : {"delta1", "rmse_m"}) {
    const MetricField& field = MetricFieldByName(metric);
    for (int region : {kRegionFB, kRegionF}) {
      // One series per swept method, in the file's order.
      std::vector<PlotSeries> series;
      std::map<std::string, size_t> index;
      for (const ExperimentMethod& method : spec.methods) {
        if (method.sweep_base.empty() || !std::isfinite(method.sweep_x)) continue;
        std::vector<const TableCell*> cells;
        for (const TableCell& cell : input.cells) {
          if (cell.dataset == dataset.name && cell.method == method.name) cells.push_back(&cell);
        }
        const CellStatistic s = SummarizeCells(cells, region, field);
        if (!std::isfinite(s.mean)) continue;
        if (index.count(method.sweep_base) == 0) {
          index[method.sweep_base] = series.size();
          series.push_back({method.sweep_base_label, {}, {}});
        }
        PlotSeries& line = series[index[method.sweep_base]];
        line.x.push_back(x_of(method.sweep_x));
        line.y.push_back(s.mean);
        any = true;
      }
      if (!spec.sweep.paper_parameter.empty() && !dataset.paper_dataset.empty()) {
        std::map<std::string, PlotSeries> paper;
        for (const PaperTableRow& row : input.paper) {
          const auto p = row.parameters.find(spec.sweep.paper_parameter);
          const auto r = row.numbers.find(region == kRegionF ? "F" : "F+B");
          if (row.dataset != dataset.paper_dataset || p == row.parameters.end() ||
              r == row.numbers.end() || r->second.count(metric) == 0 ||
              (spec.sweep.log_x && p->second <= 0)) {
            continue;
          }
          // The row's method without its variant: one line per published method.
          const std::string name =
              row.method.substr(0, row.method.find(" [")) + " (paper, real data)";
          PlotSeries& line = paper[name];
          line.name = name;
          line.x.push_back(x_of(p->second));
          line.y.push_back(r->second.at(metric));
        }
        for (auto& [name, line] : paper) series.push_back(line);
      }
      PlotOptions options;
      options.title =
          std::string(field.heading) + " (" + RegionName(region) + ") against " + spec.sweep.name;
      options.x_label = spec.sweep.x_label + (spec.sweep.log_x ? " (log10)" : "");
      options.y_label = std::string(field.heading) + " (per-image mean)";
      html += LinePlotSvg(options, series);
    }
  }
  return any ? "<div class=\"plots\">" + html + "</div>" : "";
}

void AddCrowdSplitTables(const std::vector<EvaluationResult>& results, const Split& split,
                         double threshold, HtmlReport* report) {
  std::map<std::string, double> density;
  for (const FrameRecord& frame : split.frames) {
    if (frame.stats.crowd_density >= 0) density[frame.id] = frame.stats.crowd_density;
  }
  std::vector<EvaluationResult> dense, rest;
  size_t unknown = 0;
  for (const EvaluationResult& result : results) {
    EvaluationResult above = result, below = result;
    above.images.clear();
    below.images.clear();
    for (const ImageResult& image : result.images) {
      const auto it = density.find(image.frame_id);
      if (it == density.end()) {
        ++unknown;
        continue;
      }
      (it->second >= threshold ? above : below).images.push_back(image);
    }
    SummarizeRegions(&above);
    SummarizeRegions(&below);
    dense.push_back(std::move(above));
    rest.push_back(std::move(below));
  }
  char share[32];
  std::snprintf(share, sizeof(share), "%g", 100 * threshold);
  report->AddParagraph("Frames with crowd density >= " + std::string(share) +
                       " % (person pixels; F+B / F, second line: 95 % bootstrap interval):");
  AddResultsTable(dense, report);
  report->AddParagraph("The other frames (crowd density < " + std::string(share) + " %):");
  AddResultsTable(rest, report);
  if (unknown > 0) {
    report->AddParagraph(std::to_string(unknown) +
                         " image results have no crowd density in the split and are in neither.");
  }
}

}  // namespace dnd
