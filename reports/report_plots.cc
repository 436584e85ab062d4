#include "reports/report_plots.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "metrics/depth_bins.h"
#include "reports/svg_plot.h"

namespace dnd {

std::string DepthBinPlotsHtml(const std::vector<EvaluationResult>& results) {
  std::vector<double> edges;
  for (const EvaluationResult& result : results) {
    if (!result.depth_bin_edges_m.empty()) {
      edges = result.depth_bin_edges_m;
      break;
    }
  }
  if (edges.empty()) return "";
  std::vector<std::string> labels;
  for (size_t k = 0; k < edges.size(); ++k) labels.push_back(DepthBinLabel(edges, k));
  std::string html = "<div class=\"plots\">";
  const MetricField abs_rel = MetricFields()[0];
  const MetricField rmse = MetricFields()[2];
  for (const MetricField& field : {abs_rel, rmse}) {
    for (int region : {kRegionF, kRegionB}) {
      std::vector<PlotSeries> series;
      for (const EvaluationResult& result : results) {
        PlotSeries s;
        s.name = result.method;
        // Results binned differently contribute no bars (their bins are other bins).
        if (result.depth_bin_edges_m == edges) {
          for (const DepthBinSummary& bin : SummarizeDepthBins(result, region)) {
            s.y.push_back(bin.num_images > 0 ? bin.mean.*field.member
                                             : std::numeric_limits<double>::quiet_NaN());
          }
        }
        series.push_back(s);
      }
      PlotOptions options;
      options.title = std::string(field.heading) + " per depth bin, " +
                      (region == kRegionF ? "F (people)" : "B (background)");
      options.x_label = "ground-truth depth";
      options.y_label = std::string(field.heading) + " (per-image mean)";
      html += GroupedBarSvg(options, labels, series);
    }
  }
  return html + "</div>";
}

std::string CrowdDensityPlotHtml(const std::vector<EvaluationResult>& results, const Split& split) {
  std::map<std::string, double> density;
  for (const FrameRecord& frame : split.frames) {
    if (frame.stats.crowd_density >= 0) density[frame.id] = 100.0 * frame.stats.crowd_density;
  }
  std::vector<PlotSeries> series;
  for (const EvaluationResult& result : results) {
    PlotSeries s;
    s.name = result.method;
    for (const ImageResult& image : result.images) {
      const auto it = density.find(image.frame_id);
      if (it == density.end() || !image.in_average[kRegionFB]) continue;
      s.x.push_back(it->second);
      s.y.push_back(image.metrics[kRegionFB].abs_rel);
    }
    series.push_back(s);
  }
  PlotOptions options;
  options.title = "Abs Rel (F+B) against crowd density, per image";
  options.x_label = "crowd density (% person pixels)";
  options.y_label = "Abs Rel";
  options.width = 720;
  options.height = 340;
  return "<div class=\"plots\">" + ScatterPlotSvg(options, series, true) + "</div>";
}

std::string AbsRelHistogramsHtml(const std::vector<EvaluationResult>& results) {
  // A shared range [0, 99th percentile of all values] so panels compare; outliers fall into the
  // last bin.
  std::vector<double> all;
  for (const EvaluationResult& result : results) {
    for (const ImageResult& image : result.images) {
      const double v = image.metrics[kRegionFB].abs_rel;
      if (image.in_average[kRegionFB] && std::isfinite(v)) all.push_back(v);
    }
  }
  if (all.empty()) return "";
  std::sort(all.begin(), all.end());
  const double cap = all[std::min(all.size() - 1, static_cast<size_t>(0.99 * all.size()))];
  std::string html = "<div class=\"plots\">";
  for (const EvaluationResult& result : results) {
    PlotSeries s;
    s.name = result.method;
    for (const ImageResult& image : result.images) {
      const double v = image.metrics[kRegionFB].abs_rel;
      if (image.in_average[kRegionFB] && std::isfinite(v)) s.y.push_back(v);
    }
    PlotOptions options;
    options.title = result.method;
    options.x_label = "per-image Abs Rel (F+B)";
    options.y_label = "images";
    options.width = 340;
    options.height = 220;
    options.x_min = 0;
    options.x_max = cap > 0 ? cap : 1;
    html += HistogramSvg(options, {s}, 20);
  }
  return html + "</div>";
}

}  // namespace dnd
