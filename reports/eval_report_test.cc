#include "reports/eval_report.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <regex>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "metrics/testing/synthetic_eval_data.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/progress.h"

namespace dnd {
namespace {

namespace fs = std::filesystem;

int Count(const std::string& text, const std::string& what) {
  int n = 0;
  for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A split of `num_frames` synthetic test frames and three methods of increasing noise, the
// second named like an injection attempt; returns the report's methods.
std::vector<ReportMethod> MakeEvaluatedSplit(const fs::path& dir, int num_frames) {
  Progress::SetQuiet(true);
  fs::remove_all(dir);
  std::vector<SyntheticSplitFrame> frames;
  std::vector<DepthMap> gts;
  for (int i = 0; i < num_frames; ++i) {
    SyntheticEvalImage image = MakeSyntheticEvalImage(64, 48, 1 + i % 3, 0.1, 300 + i);
    SyntheticSplitFrame frame;
    frame.id = i == 1 ? "f&<1>" : "f" + std::to_string(i);
    frame.gt = image.gt;
    frame.mask = image.mask;
    frame.rgb = image.rgb;
    frame.sparse = SampleSparse(image.gt, 40, 9 + i);
    frames.push_back(frame);
  }
  WriteSyntheticSplit(dir / "split", frames, {0.1, 100.0});
  const std::vector<std::pair<std::string, double>> methods = {
      {"good", 0.02}, {"<script>alert(1)</script>", 0.15}, {"bad", 0.4}};
  std::vector<ReportMethod> report_methods;
  for (size_t m = 0; m < methods.size(); ++m) {
    const fs::path pred = dir / ("pred" + std::to_string(m));
    CreateDirectories(pred);
    for (size_t i = 0; i < frames.size(); ++i) {
      WriteDepth(pred / (frames[i].id + ".tiff"),
                 MakeNoisyPrediction(frames[i].gt, methods[m].second, 50 + i + 100 * m),
                 DefaultDepthEncoding());
    }
    WritePredictionInfo(pred, PredictionInfo());
    EvaluateOptions options;
    options.method_name = methods[m].first;
    options.threads = 2;
    options.bootstrap.samples = 200;
    const fs::path result = dir / ("result" + std::to_string(m) + ".json");
    WriteResult(result, Evaluate(dir / "split", pred, options));
    report_methods.push_back({result, pred});
  }
  return report_methods;
}

TEST(EvalReport, IndexHasTablesPlotsAndPairedDifferencesAndEscapesEverything) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "reports_index";
  const std::vector<ReportMethod> methods = MakeEvaluatedSplit(dir, 8);
  EvaluationReportOptions options;
  options.title = "t <i>";
  WriteEvaluationReport(ReadSplit(dir / "split"), methods, options, dir / "report");
  const std::string html = ReadFileToString(dir / "report" / "index.html");
  // The injected name is text; the only script is the table sorter.
  EXPECT_EQ(html.find("<script>alert"), std::string::npos);
  EXPECT_GE(Count(html, "&lt;script&gt;alert(1)&lt;/script&gt;"), 3);
  EXPECT_EQ(Count(html, "<script>"), 1);
  EXPECT_EQ(html.find("<i>"), std::string::npos);
  EXPECT_EQ(html.find("f&<1>"), std::string::npos);
  EXPECT_NE(html.find("f&amp;&lt;1&gt;"), std::string::npos);
  // Results table and paired differences: both sortable; "good" is best in every column of
  // F+B, and against it the noisier methods are significantly worse.
  EXPECT_EQ(Count(html, "<table class=\"sortable\">"), 2);
  EXPECT_GE(Count(html, "class=\"best\""), 14);
  EXPECT_GE(Count(html, "class=\"ci\""), 21);
  EXPECT_NE(html.find("Paired differences against good"), std::string::npos);
  EXPECT_GE(Count(html, "<span class=\"worse\">"), 7);
  EXPECT_EQ(Count(html, "<span class=\"better\">"), 0);
  // Plots: 4 depth-bin panels, 1 scatter, 3 histograms.
  EXPECT_EQ(Count(html, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"plot\""), 8);
  EXPECT_GE(Count(html, "class=\"trend\""), 3);
  EXPECT_NE(html.find("20+ m"), std::string::npos);
  EXPECT_NE(html.find("Provenance"), std::string::npos);
  EXPECT_NE(html.find("evaluated by"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "report" / "audit.html"));
  EXPECT_TRUE(fs::exists(dir / "report" / "provenance.json"));

  // Qualitative grid: 3 rows of the largest spread, listed in a file, one pair of colour bars
  // per row; every image it names exists.
  const std::vector<std::string> listed = ReadLines(dir / "report" / "qualitative_frames.txt");
  ASSERT_EQ(listed.size(), 4u);
  EXPECT_EQ(Count(html, "class=\"colorbar\""), 6);
  const std::regex src("src=\"([^\"]+)\"");
  int images = 0;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), src); it != std::sregex_iterator();
       ++it, ++images) {
    EXPECT_TRUE(fs::exists(dir / "report" / (*it)[1].str())) << (*it)[1];
  }
  // Each grid row is followed by its 3D views (one per method) and links to 4 point clouds;
  // where no display could be had, one line says why and only the clouds are there.
  const int views_3d = Count(html, "_3d.png\" alt=");
  if (html.find("3D views not rendered: ") == std::string::npos) {
    EXPECT_EQ(views_3d, 3 * 3);
  } else {
    EXPECT_EQ(views_3d, 0);
  }
  EXPECT_EQ(images, 3 * (3 + 2 * 3) + views_3d);
  EXPECT_EQ(Count(html, ".vtp\">"), 3 * 4);
  const std::string first_row = SafeFileNames({listed[1].substr(0, listed[1].find('\t'))})[0];
  EXPECT_TRUE(fs::exists(dir / "report" / "examples" / (first_row + "_gt.vtp")));
  // Drill-down: a page and a composite per frame, the worst 20 (here all 8) per method linked
  // from the index, prev/next links between pages, the frame id escaped.
  EXPECT_EQ(Count(html, "<a href=\"frames/"), 3 * 8);
  const std::string page = ReadFileToString(dir / "report" / "frames" / "f__1_.html");
  EXPECT_NE(page.find("frame f&amp;&lt;1&gt;"), std::string::npos);
  EXPECT_NE(page.find("href=\"f0.html\" rel=\"prev\""), std::string::npos);
  EXPECT_NE(page.find("href=\"f2.html\" rel=\"next\""), std::string::npos);
  EXPECT_EQ(Count(page, "<table class=\"sortable\">"), 3);
  EXPECT_EQ(page.find("<script>alert"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "report" / "frames" / "f__1_.jpg"));
  // The grid's frames link their 3D views and clouds from their pages.
  const std::string row_page = ReadFileToString(dir / "report" / "frames" / (first_row + ".html"));
  EXPECT_NE(row_page.find("href=\"../examples/" + first_row + "_gt.vtp\""), std::string::npos);
  EXPECT_EQ(Count(row_page, "_3d.png\" alt="), views_3d / 3);
  const auto [w, h] = ReadImageSize(dir / "report" / "frames" / "f__1_.jpg");
  EXPECT_EQ(w, 4 * 128);  // 4 tiles of 128x96 per row (64x48 frames grow to the tile)
  EXPECT_EQ(h, 3 * 96);   // rgb/sparse/gt, then two methods per row
}

TEST(EvalReport, GridFramesFromAFile) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "reports_grid_file";
  const std::vector<ReportMethod> methods = MakeEvaluatedSplit(dir, 4);
  WriteFileAtomic(dir / "rows.txt", "# chosen\nf3\nnot_a_frame\n");
  EvaluationReportOptions options;
  options.grid_frames_file = (dir / "rows.txt").string();
  options.frame_pages = false;
  options.views_3d = false;
  WriteEvaluationReport(ReadSplit(dir / "split"), methods, options, dir / "report");
  const std::string html = ReadFileToString(dir / "report" / "index.html");
  EXPECT_TRUE(fs::exists(dir / "report" / "examples" / "f3_rgb.png"));
  EXPECT_NE(html.find("3D views: not written (--no-3d)."), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "report" / "examples" / "f3_gt.vtp"));
  EXPECT_NE(html.find("frame not_a_frame is not in the split"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "report" / "frames"));
  options.grid_frames_file = (dir / "missing.txt").string();
  EXPECT_THROW(options.Check(), Error);
}

TEST(EvalReport, ReferenceMethodAndBadReference) {
  const fs::path dir = fs::path(DND_BINARY_DIR) / "test_tmp" / "reports_reference";
  const std::vector<ReportMethod> methods = MakeEvaluatedSplit(dir, 6);
  EvaluationReportOptions options;
  options.reference = "bad";
  options.num_examples = 0;
  WriteEvaluationReport(ReadSplit(dir / "split"), methods, options, dir / "report");
  const std::string html = ReadFileToString(dir / "report" / "index.html");
  EXPECT_NE(html.find("Paired differences against bad"), std::string::npos);
  EXPECT_GE(Count(html, "<span class=\"better\">"), 7);
  options.reference = "nobody";
  EXPECT_THROW(WriteEvaluationReport(ReadSplit(dir / "split"), methods, options, dir / "r2"),
               Error);
}

}  // namespace
}  // namespace dnd
