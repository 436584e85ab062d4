#include "reports/colormap.h"

#include <gtest/gtest.h>

#include "reports/html_report.h"

namespace dnd {
namespace {

TEST(Colormap, JetEndsAndMiddle) {
  EXPECT_EQ(JetColor(0.0), (std::array<uint8_t, 3>{0, 0, 128}));
  EXPECT_EQ(JetColor(1.0), (std::array<uint8_t, 3>{128, 0, 0}));
  EXPECT_EQ(JetColor(0.5), (std::array<uint8_t, 3>{128, 255, 128}));
  EXPECT_EQ(JetColor(-3), JetColor(0));
}

TEST(Colormap, NearIsRedFarIsBlueMissingIsGrey) {
  DepthMap depth(3, 1, 1, 0.0f);
  depth.at(0, 0) = 1.0f;
  depth.at(1, 0) = 10.0f;
  const RgbImage image = ColorizeDepth(depth, 1.0, 10.0);
  EXPECT_GT(image.at(0, 0, 0), 100);  // red channel at the near end
  EXPECT_EQ(image.at(0, 0, 2), 0);
  EXPECT_GT(image.at(1, 0, 2), 100);  // blue at the far end
  EXPECT_EQ(image.at(1, 0, 0), 0);
  EXPECT_EQ(image.at(2, 0, 0), 128);
  EXPECT_EQ(image.at(2, 0, 1), 128);
}

TEST(Colormap, PercentilesAndErrorMap) {
  DepthMap depth(101, 1, 1, 0.0f);
  for (int i = 1; i <= 100; ++i) depth.at(i, 0) = static_cast<float>(i);
  const auto range = DepthPercentiles(depth, 0, 100);
  EXPECT_DOUBLE_EQ(range[0], 1);
  EXPECT_DOUBLE_EQ(range[1], 100);
  DepthMap gt(2, 1, 1, 2.0f);
  DepthMap pred(2, 1, 1, 2.0f);
  pred.at(1, 0) = 3.0f;  // abs rel 0.5
  const RgbImage error = ColorizeError(pred, gt, 0.5);
  EXPECT_EQ(error.at(0, 0, 0), 0);
  EXPECT_EQ(error.at(1, 0, 2), 255);
}

TEST(HtmlReport, EscapesAndHighlightsBest) {
  HtmlReport report("a <b> & c");
  report.AddTable({"method", "RMSE"}, {{"x", "0.5 / 1.0"}, {"y", "0.3 / 2.0"}}, {0, 1});
  const std::string html = report.Html();
  EXPECT_NE(html.find("a &lt;b&gt; &amp; c"), std::string::npos);
  EXPECT_NE(html.find("<td><b>0.3 / 2.0</b></td>"), std::string::npos);
  EXPECT_NE(html.find("<td>0.5 / 1.0</td>"), std::string::npos);
}

}  // namespace
}  // namespace dnd
