#include "reports/svg_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>

#include "reports/colormap.h"
#include "reports/html_report.h"

namespace dnd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr int kLegendWidth = 140;
constexpr int kMarginLeft = 58;
constexpr int kMarginRight = 14;
constexpr int kMarginTop = 30;
constexpr int kMarginBottom = 44;

std::string Num(double v) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.1f", v);
  return buffer;
}

std::string Esc(const std::string& text) { return HtmlReport::Escape(text); }

// Cuts `text` to at most `max_chars` UTF-8 characters, ending in an ellipsis when cut.
std::string Shorten(const std::string& text, size_t max_chars) {
  std::vector<size_t> starts;  // byte offset of every character
  for (size_t i = 0; i < text.size(); ++i) {
    if ((static_cast<unsigned char>(text[i]) & 0xC0) != 0x80) starts.push_back(i);
  }
  if (starts.size() <= max_chars || max_chars == 0) return text;
  return text.substr(0, starts[max_chars - 1]) + "\u2026";
}

// The plotting area of one chart: data ranges, pixel mapping, axes, legend.
class Frame {
 public:
  Frame(const PlotOptions& options, bool legend) : options_(options), legend_(legend) {
    x0_ = kMarginLeft;
    x1_ = options.width - kMarginRight - (legend ? kLegendWidth : 0);
    y0_ = kMarginTop;
    y1_ = options.height - kMarginBottom;
  }

  // Sets the numeric x range (ticks included) from the data range.
  void SetX(double lo, double hi) {
    if (!std::isfinite(lo) || !std::isfinite(hi)) lo = hi = 0.5;
    x_ticks_ = NiceTicks(lo, hi);
    x_lo_ = std::min(lo, x_ticks_.front());
    x_hi_ = std::max(hi, x_ticks_.back());
  }
  // Sets the y range; with y_from_zero the axis starts at 0 (or ends there for negatives).
  void SetY(double lo, double hi) {
    if (!std::isfinite(lo) || !std::isfinite(hi)) lo = hi = 0.5;
    if (options_.y_from_zero) {
      lo = std::min(lo, 0.0);
      hi = std::max(hi, 0.0);
    }
    y_ticks_ = NiceTicks(lo, hi);
    y_lo_ = std::min(lo, y_ticks_.front());
    y_hi_ = std::max(hi, y_ticks_.back());
  }
  // Categorical x axis with these labels (one slot each).
  void SetCategories(const std::vector<std::string>& categories) {
    categories_ = categories;
    x_lo_ = 0;
    x_hi_ = static_cast<double>(std::max<size_t>(1, categories.size()));
  }

  double X(double x) const { return x0_ + (x - x_lo_) / (x_hi_ - x_lo_) * (x1_ - x0_); }
  double Y(double y) const { return y1_ - (y - y_lo_) / (y_hi_ - y_lo_) * (y1_ - y0_); }
  double Left() const { return x0_; }
  double Right() const { return x1_; }

  // The opening tag, title, grid, axes, ticks and labels.
  std::string Begin() const {
    std::string s = "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\" width=\"" +
                    std::to_string(options_.width) + "\" height=\"" +
                    std::to_string(options_.height) + "\" viewBox=\"0 0 " +
                    std::to_string(options_.width) + " " + std::to_string(options_.height) +
                    "\" font-family=\"sans-serif\" font-size=\"11\" role=\"img\">";
    s += "<title>" + Esc(options_.title) + "</title>";
    s += "<rect width=\"100%\" height=\"100%\" fill=\"#fff\"/>";
    s += "<text x=\"" + Num((x0_ + x1_) / 2) +
         "\" y=\"18\" text-anchor=\"middle\" font-size=\"13\" font-weight=\"bold\">" +
         Esc(options_.title) + "</text>";
    const double y_step = y_ticks_.size() > 1 ? y_ticks_[1] - y_ticks_[0] : 1;
    for (double t : y_ticks_) {
      const std::string y = Num(Y(t));
      s += "<line class=\"grid\" x1=\"" + Num(x0_) + "\" x2=\"" + Num(x1_) + "\" y1=\"" + y +
           "\" y2=\"" + y + "\" stroke=\"#e5e5e5\"/>";
      s += "<text class=\"tick\" x=\"" + Num(x0_ - 5) + "\" y=\"" + Num(Y(t) + 4) +
           "\" text-anchor=\"end\">" + FormatTick(t, y_step) + "</text>";
    }
    if (categories_.empty()) {
      const double x_step = x_ticks_.size() > 1 ? x_ticks_[1] - x_ticks_[0] : 1;
      for (double t : x_ticks_) {
        const std::string x = Num(X(t));
        s += "<line x1=\"" + x + "\" x2=\"" + x + "\" y1=\"" + Num(y1_) + "\" y2=\"" +
             Num(y1_ + 4) + "\" stroke=\"#444\"/>";
        s += "<text class=\"tick\" x=\"" + x + "\" y=\"" + Num(y1_ + 16) +
             "\" text-anchor=\"middle\">" + FormatTick(t, x_step) + "</text>";
      }
    } else {
      for (size_t i = 0; i < categories_.size(); ++i) {
        s += "<text class=\"tick\" x=\"" + Num(X(i + 0.5)) + "\" y=\"" + Num(y1_ + 16) +
             "\" text-anchor=\"middle\">" + Esc(categories_[i]) + "</text>";
      }
    }
    s += "<line x1=\"" + Num(x0_) + "\" x2=\"" + Num(x1_) + "\" y1=\"" + Num(y1_) + "\" y2=\"" +
         Num(y1_) + "\" stroke=\"#444\"/>";
    s += "<line x1=\"" + Num(x0_) + "\" x2=\"" + Num(x0_) + "\" y1=\"" + Num(y0_) + "\" y2=\"" +
         Num(y1_) + "\" stroke=\"#444\"/>";
    s += "<text x=\"" + Num((x0_ + x1_) / 2) + "\" y=\"" + Num(options_.height - 8.0) +
         "\" text-anchor=\"middle\">" + Esc(options_.x_label) + "</text>";
    s += "<text transform=\"translate(14," + Num((y0_ + y1_) / 2) +
         ") rotate(-90)\" text-anchor=\"middle\">" + Esc(options_.y_label) + "</text>";
    return s;
  }

  // The legend (one swatch per name) and the closing tag.
  std::string End(const std::vector<std::string>& names) const {
    std::string s;
    if (legend_) {
      const double lx = x1_ + 14;
      for (size_t i = 0; i < names.size(); ++i) {
        const double ly = y0_ + 4 + 16.0 * i;
        s += "<g class=\"legend\"><rect x=\"" + Num(lx) + "\" y=\"" + Num(ly) +
             "\" width=\"10\" height=\"10\" fill=\"" + SeriesColor(i) + "\"/><text x=\"" +
             Num(lx + 14) + "\" y=\"" + Num(ly + 9) + "\">" + Esc(Shorten(names[i], 20)) +
             "<title>" + Esc(names[i]) + "</title></text></g>";
      }
    }
    return s + "</svg>";
  }

  // A "no data" placeholder inside the frame.
  std::string NoData() const {
    return "<text x=\"" + Num((x0_ + x1_) / 2) + "\" y=\"" + Num((y0_ + y1_) / 2) +
           "\" text-anchor=\"middle\" fill=\"#888\">no data</text>";
  }

 private:
  PlotOptions options_;
  bool legend_;
  double x0_, x1_, y0_, y1_;
  double x_lo_ = 0, x_hi_ = 1, y_lo_ = 0, y_hi_ = 1;
  std::vector<double> x_ticks_ = {0, 1}, y_ticks_ = {0, 1};
  std::vector<std::string> categories_;
};

// Finite min and max of `values` over all series; {NaN, NaN} when there is none.
std::pair<double, double> Range(const std::vector<PlotSeries>& series, bool use_x) {
  double lo = kNaN, hi = kNaN;
  for (const PlotSeries& s : series) {
    for (double v : use_x ? s.x : s.y) {
      if (!std::isfinite(v)) continue;
      lo = std::isnan(lo) ? v : std::min(lo, v);
      hi = std::isnan(hi) ? v : std::max(hi, v);
    }
  }
  return {lo, hi};
}

std::vector<std::string> Names(const std::vector<PlotSeries>& series) {
  std::vector<std::string> names;
  for (const PlotSeries& s : series) names.push_back(s.name);
  return names;
}

bool Finite(double x, double y) { return std::isfinite(x) && std::isfinite(y); }

// Sets the frame's ranges from the series' x and y and returns the frame's opening.
std::string BeginXY(const std::vector<PlotSeries>& series, Frame* frame) {
  const auto [x_lo, x_hi] = Range(series, true);
  const auto [y_lo, y_hi] = Range(series, false);
  frame->SetX(x_lo, x_hi);
  frame->SetY(y_lo, y_hi);
  std::string s = frame->Begin();
  if (std::isnan(x_lo) || std::isnan(y_lo)) s += frame->NoData();
  return s;
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0, 1};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo < 1e-12 * std::max(1.0, std::fabs(hi))) {
    lo -= 0.5;
    hi += 0.5;
  }
  target = std::max(target, 2);
  const double raw = (hi - lo) / target;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  double step = power;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * power;
    if (raw <= step) break;
  }
  std::vector<double> ticks;
  const double first = std::floor(lo / step + 1e-9) * step;
  for (double t = first; t <= hi + step * (1 - 1e-9); t += step) {
    ticks.push_back(std::fabs(t) < step * 1e-9 ? 0.0 : t);
    if (t >= hi - step * 1e-9) break;
  }
  return ticks;
}

std::string FormatTick(double value, double step) {
  int decimals = 0;
  if (step > 0 && std::isfinite(step)) {
    decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  }
  char buffer[48];
  std::snprintf(buffer, sizeof(buffer), "%.*f", std::min(decimals, 8), value);
  return buffer;
}

std::pair<double, double> LeastSquaresLine(const std::vector<double>& x,
                                           const std::vector<double>& y) {
  double n = 0, sx = 0, sy = 0;
  for (size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (!Finite(x[i], y[i])) continue;
    n += 1;
    sx += x[i];
    sy += y[i];
  }
  if (n < 2) return {kNaN, kNaN};
  const double mx = sx / n, my = sy / n;
  double sxx = 0, sxy = 0;
  for (size_t i = 0; i < std::min(x.size(), y.size()); ++i) {
    if (!Finite(x[i], y[i])) continue;
    sxx += (x[i] - mx) * (x[i] - mx);
    sxy += (x[i] - mx) * (y[i] - my);
  }
  if (sxx <= 0) return {kNaN, kNaN};
  const double slope = sxy / sxx;
  return {slope, my - slope * mx};
}

const char* SeriesColor(size_t index) {
  static const char* const kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                         "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return kPalette[index % 10];
}

std::string LinePlotSvg(const PlotOptions& options, const std::vector<PlotSeries>& series) {
  Frame frame(options, !series.empty());
  std::string s = BeginXY(series, &frame);
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& line = series[k];
    std::string points, markers;
    for (size_t i = 0; i < std::min(line.x.size(), line.y.size()); ++i) {
      if (!Finite(line.x[i], line.y[i])) continue;
      const std::string px = Num(frame.X(line.x[i])), py = Num(frame.Y(line.y[i]));
      points += px + "," + py + " ";
      markers +=
          "<circle cx=\"" + px + "\" cy=\"" + py + "\" r=\"3\" fill=\"" + SeriesColor(k) + "\"/>";
    }
    s += "<g class=\"series\"><polyline fill=\"none\" stroke-width=\"2\" stroke=\"" +
         std::string(SeriesColor(k)) + "\" points=\"" + points + "\"/>" + markers + "</g>";
  }
  return s + frame.End(Names(series));
}

std::string ScatterPlotSvg(const PlotOptions& options, const std::vector<PlotSeries>& series,
                           bool trend_lines) {
  Frame frame(options, !series.empty());
  std::string s = BeginXY(series, &frame);
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& points = series[k];
    s += "<g class=\"series\" fill=\"" + std::string(SeriesColor(k)) + "\" fill-opacity=\"0.6\">";
    double lo = kNaN, hi = kNaN;
    for (size_t i = 0; i < std::min(points.x.size(), points.y.size()); ++i) {
      if (!Finite(points.x[i], points.y[i])) continue;
      lo = std::isnan(lo) ? points.x[i] : std::min(lo, points.x[i]);
      hi = std::isnan(hi) ? points.x[i] : std::max(hi, points.x[i]);
      s += "<circle cx=\"" + Num(frame.X(points.x[i])) + "\" cy=\"" + Num(frame.Y(points.y[i])) +
           "\" r=\"2.5\"/>";
    }
    s += "</g>";
    if (!trend_lines) continue;
    const auto [slope, intercept] = LeastSquaresLine(points.x, points.y);
    if (std::isnan(slope)) continue;
    s += "<line class=\"trend\" stroke-dasharray=\"6 3\" stroke-width=\"2\" stroke=\"" +
         std::string(SeriesColor(k)) + "\" x1=\"" + Num(frame.X(lo)) + "\" y1=\"" +
         Num(frame.Y(slope * lo + intercept)) + "\" x2=\"" + Num(frame.X(hi)) + "\" y2=\"" +
         Num(frame.Y(slope * hi + intercept)) + "\"/>";
  }
  return s + frame.End(Names(series));
}

std::string HistogramSvg(const PlotOptions& options, const std::vector<PlotSeries>& series,
                         int num_bins) {
  num_bins = std::max(1, num_bins);
  PlotOptions o = options;
  o.y_from_zero = true;
  Frame frame(o, series.size() > 1);
  auto [lo, hi] = Range(series, false);
  if (!std::isnan(lo) && std::isfinite(options.x_min) && std::isfinite(options.x_max)) {
    lo = options.x_min;
    hi = options.x_max;
  }
  if (!std::isnan(lo) && hi <= lo) hi = lo + 1;
  std::vector<std::vector<int>> counts(series.size(), std::vector<int>(num_bins, 0));
  int max_count = 0;
  for (size_t k = 0; k < series.size(); ++k) {
    for (double v : series[k].y) {
      if (!std::isfinite(v)) continue;
      const int b = std::clamp(static_cast<int>(std::floor((v - lo) / (hi - lo) * num_bins)), 0,
                               num_bins - 1);
      max_count = std::max(max_count, ++counts[k][b]);
    }
  }
  frame.SetX(lo, hi);
  frame.SetY(0, std::max(1, max_count));
  std::string s = frame.Begin();
  if (std::isnan(lo)) return s + frame.NoData() + frame.End(Names(series));
  const double width = (hi - lo) / num_bins;
  for (size_t k = 0; k < series.size(); ++k) {
    s += "<g class=\"series\" fill=\"" + std::string(SeriesColor(k)) +
         "\" fill-opacity=\"0.25\" stroke=\"" + SeriesColor(k) + "\">";
    for (int b = 0; b < num_bins; ++b) {
      if (counts[k][b] == 0) continue;
      const double left = frame.X(lo + b * width), right = frame.X(lo + (b + 1) * width);
      const double top = frame.Y(counts[k][b]);
      s += "<rect x=\"" + Num(left) + "\" y=\"" + Num(top) + "\" width=\"" + Num(right - left) +
           "\" height=\"" + Num(frame.Y(0) - top) + "\"/>";
    }
    s += "</g>";
  }
  return s + frame.End(Names(series));
}

std::string GroupedBarSvg(const PlotOptions& options, const std::vector<std::string>& categories,
                          const std::vector<PlotSeries>& series) {
  PlotOptions o = options;
  o.y_from_zero = true;
  Frame frame(o, !series.empty());
  frame.SetCategories(categories);
  const auto [y_lo, y_hi] = Range(series, false);
  frame.SetY(std::isnan(y_lo) ? 0 : y_lo, std::isnan(y_hi) ? 1 : y_hi);
  std::string s = frame.Begin();
  if (std::isnan(y_lo)) s += frame.NoData();
  const double slot = (frame.Right() - frame.Left()) / std::max<size_t>(1, categories.size());
  const double bar = slot * 0.8 / std::max<size_t>(1, series.size());
  for (size_t k = 0; k < series.size(); ++k) {
    s += "<g class=\"series\" fill=\"" + std::string(SeriesColor(k)) + "\">";
    for (size_t i = 0; i < categories.size() && i < series[k].y.size(); ++i) {
      const double v = series[k].y[i];
      if (!std::isfinite(v)) continue;
      const double left = frame.Left() + slot * i + slot * 0.1 + bar * k;
      const double top = frame.Y(std::max(v, 0.0)), bottom = frame.Y(std::min(v, 0.0));
      char value[32];
      std::snprintf(value, sizeof(value), "%.4g", v);
      s += "<rect x=\"" + Num(left) + "\" y=\"" + Num(top) + "\" width=\"" + Num(bar) +
           "\" height=\"" + Num(bottom - top) + "\"><title>" + Esc(series[k].name) + ", " +
           Esc(categories[i]) + ": " + value + "</title></rect>";
    }
    s += "</g>";
  }
  return s + frame.End(Names(series));
}

namespace {

std::string Hex(const std::array<uint8_t, 3>& c) {
  char buffer[8];
  std::snprintf(buffer, sizeof(buffer), "#%02x%02x%02x", c[0], c[1], c[2]);
  return buffer;
}

// A 300 px bar of `colour(t)`, t in [0, 1] left to right, ticks over [lo, hi] with `unit`.
std::string ColorBar(const std::function<std::array<uint8_t, 3>(double)>& colour, double lo,
                     double hi, const std::string& unit, const std::string& id) {
  constexpr double kX = 8, kWidth = 300;
  std::string s =
      "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"colorbar\" width=\"440\" "
      "height=\"40\" font-family=\"sans-serif\" font-size=\"10\"><defs><linearGradient id=\"" +
      id + "\">";
  for (int k = 0; k <= 10; ++k) {
    s += "<stop offset=\"" + Num(k * 10.0) + "%\" stop-color=\"" + Hex(colour(k / 10.0)) + "\"/>";
  }
  s += "</linearGradient></defs><rect x=\"" + Num(kX) + "\" y=\"2\" width=\"" + Num(kWidth) +
       "\" height=\"14\" fill=\"url(#" + id + ")\"/>";
  const std::vector<double> ticks = NiceTicks(lo, hi, 5);
  const double step = ticks.size() > 1 ? ticks[1] - ticks[0] : 1;
  for (double t : ticks) {
    if (t < lo - 1e-9 || t > hi + 1e-9) continue;
    const double x = kX + (t - lo) / (hi - lo) * kWidth;
    s += "<line x1=\"" + Num(x) + "\" x2=\"" + Num(x) +
         "\" y1=\"16\" y2=\"20\" stroke=\"#333\"/>"
         "<text x=\"" +
         Num(x) + "\" y=\"31\" text-anchor=\"middle\">" + FormatTick(t, step) + "</text>";
  }
  s += "<text x=\"" + Num(kX + kWidth + 6) + "\" y=\"13\">" + Esc(unit) + "</text>";
  s += "<rect x=\"" + Num(kX + kWidth + 70) + "\" y=\"2\" width=\"14\" height=\"14\" fill=\"" +
       Hex(kNoValueGrey) + "\"/><text x=\"" + Num(kX + kWidth + 70) +
       "\" y=\"31\">no value</text></svg>";
  return s;
}

}  // namespace

std::string DepthColorBarSvg(double min_m, double max_m) {
  if (!(max_m > min_m)) max_m = min_m + 1;
  char id[64];
  std::snprintf(id, sizeof(id), "jet_%.0f_%.0f", min_m * 1000, max_m * 1000);
  return ColorBar([](double t) { return JetColor(1.0 - t); }, min_m, max_m, "m", id);
}

std::string ErrorColorBarSvg(double max_error) {
  if (!(max_error > 0)) max_error = 1;
  return ColorBar(ErrorColor, 0, max_error, "|d-d*|/d*", "error_bar");
}

}  // namespace dnd
