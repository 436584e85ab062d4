// Small inline-SVG charts for the HTML reports: axes with nice ticks, a legend, and four kinds
// of plot (lines, scatter with a least-squares trend line, histograms, grouped bars). Every
// string is escaped; NaN and infinite values are skipped. The output is one <svg> element
// that can be pasted into a page (no scripts, no external fonts).
#pragma once

#include <limits>
#include <string>
#include <utility>
#include <vector>

namespace dnd {

// Size and labels of a plot.
struct PlotOptions {
  std::string title;
  std::string x_label;
  std::string y_label;
  // Outer size in CSS pixels (the legend takes the right-hand 140 px when there is one).
  int width = 520;
  int height = 300;
  // Lower end of the y axis forced to 0 (bars, histograms and errors always start at 0).
  bool y_from_zero = false;
  // Fixed range of a histogram's bins (values outside fall into the end bins); NaN: the data's.
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
};

// One named series of (x, y) points, or of y values over categories (x ignored).
struct PlotSeries {
  std::string name;
  std::vector<double> x;
  std::vector<double> y;
};

// Returns about `target` "nice" tick values (steps of 1, 2 or 5 times a power of ten) that
// cover [lo, hi]; lo == hi gives a unit-wide range around the value.
std::vector<double> NiceTicks(double lo, double hi, int target = 5);

// Formats a tick value with no more digits than the tick step needs.
std::string FormatTick(double value, double step);

// Least-squares line y = slope * x + intercept over the finite pairs; {NaN, NaN} for fewer than
// two distinct x.
std::pair<double, double> LeastSquaresLine(const std::vector<double>& x,
                                           const std::vector<double>& y);

// Returns the colour of series `index` (a ten-colour palette, repeating).
const char* SeriesColor(size_t index);

// Lines with point markers, one per series, over numeric x.
std::string LinePlotSvg(const PlotOptions& options, const std::vector<PlotSeries>& series);

// Points, one colour per series; with `trend_lines`, each series's least-squares line is
// drawn dashed over its x range.
std::string ScatterPlotSvg(const PlotOptions& options, const std::vector<PlotSeries>& series,
                           bool trend_lines);

// Histograms of each series's y values over `num_bins` shared bins (outlined, overlaid).
std::string HistogramSvg(const PlotOptions& options, const std::vector<PlotSeries>& series,
                         int num_bins);

// Grouped bars: one group per category, one bar per series (series.y[i] for category i).
std::string GroupedBarSvg(const PlotOptions& options, const std::vector<std::string>& categories,
                          const std::vector<PlotSeries>& series);

// A horizontal colour bar for depth maps on [min_m, max_m] (jet, near = red) with ticks in
// metres and a grey "no value" swatch.
std::string DepthColorBarSvg(double min_m, double max_m);

// A horizontal colour bar for |d - d*| / d* error maps on [0, max_error].
std::string ErrorColorBarSvg(double max_error);

}  // namespace dnd
