#include "reports/svg_plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <regex>

namespace dnd {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// Tags open and close in balance (a cheap well-formedness check).
void ExpectBalanced(const std::string& svg) {
  EXPECT_EQ(Count(svg, "<svg"), 1);
  EXPECT_EQ(Count(svg, "</svg>"), 1);
  EXPECT_EQ(Count(svg, "<g"), Count(svg, "</g>"));
  EXPECT_EQ(Count(svg, "<text"), Count(svg, "</text>"));
  EXPECT_EQ(svg.find("nan"), std::string::npos) << svg;
  EXPECT_EQ(svg.find("inf"), std::string::npos) << svg;
}

// The values of attribute `name` in order of appearance in `text`.
std::vector<double> Attribute(const std::string& text, const std::string& name) {
  std::vector<double> values;
  const std::regex pattern(" " + name + "=\"([-0-9.]+)\"");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), pattern);
       it != std::sregex_iterator(); ++it) {
    values.push_back(std::stod((*it)[1]));
  }
  return values;
}

TEST(SvgPlot, NiceTicksCoverTheRangeWithRoundSteps) {
  EXPECT_EQ(NiceTicks(0, 0.97), (std::vector<double>{0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0}));
  const auto ticks = NiceTicks(3.2, 47.9);
  ASSERT_GE(ticks.size(), 3u);
  EXPECT_LE(ticks.front(), 3.2);
  EXPECT_GE(ticks.back(), 47.9);
  EXPECT_DOUBLE_EQ(ticks[1] - ticks[0], 10.0);
  const auto flat = NiceTicks(2, 2);
  EXPECT_LE(flat.front(), 2);
  EXPECT_GE(flat.back(), 2);
  EXPECT_GT(flat.back(), flat.front());
  EXPECT_EQ(NiceTicks(kNaN, 1), (std::vector<double>{0, 1}));
}

TEST(SvgPlot, TickLabelsUseTheStepsDigits) {
  EXPECT_EQ(FormatTick(0.2, 0.2), "0.2");
  EXPECT_EQ(FormatTick(0.05, 0.05), "0.05");
  EXPECT_EQ(FormatTick(20, 10), "20");
  EXPECT_EQ(FormatTick(0.6000000000000001, 0.2), "0.6");
}

TEST(SvgPlot, LeastSquaresLineSkipsNaN) {
  const auto [slope, intercept] = LeastSquaresLine({0, 1, 2, 3, kNaN}, {1, 3, 5, 7, 100});
  EXPECT_NEAR(slope, 2.0, 1e-12);
  EXPECT_NEAR(intercept, 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(LeastSquaresLine({1, 1}, {2, 3}).first));
  EXPECT_TRUE(std::isnan(LeastSquaresLine({1}, {2}).first));
}

TEST(SvgPlot, ScatterDrawsFinitePointsAndATrendLine) {
  PlotOptions options;
  options.title = "error vs density";
  const std::string svg =
      ScatterPlotSvg(options, {{"a", {0, 1, 2, kNaN}, {0, 1, 2, 5}}, {"b", {0, 2}, {2, 0}}}, true);
  ExpectBalanced(svg);
  EXPECT_EQ(Count(svg, "<circle"), 5);
  EXPECT_EQ(Count(svg, "class=\"trend\""), 2);
  EXPECT_EQ(Count(svg, "class=\"legend\""), 2);
  // Series a lies on y = x: its trend line runs from its first to its last point.
  const size_t trend = svg.find("class=\"trend\"");
  const std::string line = svg.substr(trend, svg.find("/>", trend) - trend);
  const auto cx = Attribute(svg, "cx"), cy = Attribute(svg, "cy");
  EXPECT_NEAR(Attribute(line, "x1")[0], cx[0], 0.11);
  EXPECT_NEAR(Attribute(line, "y1")[0], cy[0], 0.11);
  EXPECT_NEAR(Attribute(line, "x2")[0], cx[2], 0.11);
  EXPECT_NEAR(Attribute(line, "y2")[0], cy[2], 0.11);
  EXPECT_EQ(Count(ScatterPlotSvg(options, {{"a", {0, 1}, {0, 1}}}, false), "trend"), 0);
}

TEST(SvgPlot, LinePlotEscapesNamesAndLabels) {
  PlotOptions options;
  options.title = "<b>t</b>";
  options.x_label = "x & y";
  const std::string svg = LinePlotSvg(options, {{"<script>alert(1)</script>", {0, 1}, {1, 2}}});
  ExpectBalanced(svg);
  EXPECT_EQ(svg.find("<script>"), std::string::npos);
  EXPECT_NE(svg.find("&lt;script&gt;alert(1)&lt;/script&gt;"), std::string::npos);
  EXPECT_NE(svg.find("&lt;b&gt;t&lt;/b&gt;"), std::string::npos);
  EXPECT_NE(svg.find("x &amp; y"), std::string::npos);
  EXPECT_EQ(Count(svg, "<polyline"), 1);
  EXPECT_EQ(Count(svg, "<circle"), 2);
}

TEST(SvgPlot, HistogramBarHeightsFollowTheCounts) {
  PlotOptions options;
  const std::string svg = HistogramSvg(options, {{"m", {}, {0.0, 0.1, 0.2, 1.0, kNaN}}}, 2);
  ExpectBalanced(svg);
  const size_t group = svg.find("class=\"series\"");
  ASSERT_NE(group, std::string::npos);
  const std::string bars = svg.substr(group, svg.find("</g>", group) - group);
  const auto heights = Attribute(bars, "height");
  ASSERT_EQ(heights.size(), 2u);  // three values in the first bin, one in the second
  EXPECT_NEAR(heights[0], 3 * heights[1], 0.2);
  // A fixed range: values beyond it count in the end bins.
  options.x_min = 0;
  options.x_max = 0.5;
  const std::string fixed = HistogramSvg(options, {{"m", {}, {0.1, 0.2, 0.3, 7.0}}}, 2);
  const size_t g2 = fixed.find("class=\"series\"");
  const auto h2 = Attribute(fixed.substr(g2, fixed.find("</g>", g2) - g2), "height");
  ASSERT_EQ(h2.size(), 2u);
  EXPECT_NEAR(h2[0], h2[1], 0.2);  // 0.1, 0.2 | 0.3, 7.0
}

TEST(SvgPlot, GroupedBarsOnePerFiniteValue) {
  PlotOptions options;
  const std::string svg =
      GroupedBarSvg(options, {"0-5 m", "5-10 m"}, {{"a", {}, {0.1, 0.2}}, {"b", {}, {kNaN, 0.4}}});
  ExpectBalanced(svg);
  EXPECT_EQ(Count(svg, "<rect x="), 3 + 2);  // bars and legend swatches
  EXPECT_NE(svg.find("<title>b, 5-10 m: 0.4</title>"), std::string::npos);
  EXPECT_NE(svg.find(">0-5 m</text>"), std::string::npos);
  // Bar b of 5-10 m (0.4) is four times as tall as bar a of 0-5 m (0.1): y starts at 0.
  const size_t group_a = svg.find("class=\"series\"");
  const size_t group_b = svg.find("class=\"series\"", group_a + 1);
  const double ha = Attribute(svg.substr(group_a, group_b - group_a), "height")[0];
  const double hb = Attribute(svg.substr(group_b), "height")[0];
  EXPECT_NEAR(hb, 4 * ha, 0.2);
}

TEST(SvgPlot, EmptyDataSaysSo) {
  PlotOptions options;
  for (const std::string& svg :
       {LinePlotSvg(options, {}), ScatterPlotSvg(options, {{"a", {kNaN}, {1}}}, true),
        HistogramSvg(options, {{"a", {}, {}}}, 10), GroupedBarSvg(options, {"x"}, {})}) {
    ExpectBalanced(svg);
    EXPECT_NE(svg.find("no data"), std::string::npos) << svg;
  }
}

}  // namespace
}  // namespace dnd
