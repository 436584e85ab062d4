#include "reports/qualitative_grid.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "core_io/image_io.h"
#include "reports/colormap.h"
#include "reports/frame_pages.h"
#include "reports/svg_plot.h"
#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

std::vector<FrameSpread> LargestSpreadFrames(const std::vector<EvaluationResult>& results,
                                             size_t count) {
  if (results.empty()) return {};
  std::map<std::string, std::vector<double>> values;
  for (const EvaluationResult& result : results) {
    for (const ImageResult& image : result.images) {
      const double v = image.metrics[kRegionFB].abs_rel;
      if (image.in_average[kRegionFB] && std::isfinite(v)) values[image.frame_id].push_back(v);
    }
  }
  std::vector<FrameSpread> spreads;
  for (const ImageResult& image : results[0].images) {
    const auto it = values.find(image.frame_id);
    if (it == values.end()) continue;
    const auto [lo, hi] = std::minmax_element(it->second.begin(), it->second.end());
    if (results.size() == 1) {
      spreads.push_back({image.frame_id, *hi});
    } else if (it->second.size() >= 2) {
      spreads.push_back({image.frame_id, *hi - *lo});
    }
  }
  std::stable_sort(spreads.begin(), spreads.end(),
                   [](const FrameSpread& a, const FrameSpread& b) { return a.spread > b.spread; });
  if (spreads.size() > count) spreads.resize(count);
  return spreads;
}

void AddQualitativeGrid(const Split& split, const std::vector<FrameSpread>& rows,
                        const std::vector<FigureMethod>& methods,
                        const std::map<std::string, FrameViews3d>& views_3d,
                        const fs::path& out_dir, HtmlReport* report) {
  constexpr double kMaxError = 0.3;
  std::string list = "# frame_id\tspread of per-image F+B Abs Rel between methods\n";
  std::map<std::string, size_t> index;
  for (size_t i = 0; i < split.frames.size(); ++i) index[split.frames[i].id] = i;
  std::vector<std::string> ids;
  for (const FrameSpread& row : rows) ids.push_back(row.frame_id);
  const std::vector<std::string> names = SafeFileNames(ids);
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto it = index.find(rows[r].frame_id);
    if (it == index.end()) {
      report->AddParagraph("qualitative grid: frame " + rows[r].frame_id + " is not in the split");
      continue;
    }
    char line[64];
    std::snprintf(line, sizeof(line), "\t%.6f\n", rows[r].spread);
    list += rows[r].frame_id + line;
    const FrameRecord& frame = split.frames[it->second];
    const FrameFigures figures = LoadFrameFigures(split, frame, methods);
    const double lo = figures.range_m[0], hi = figures.range_m[1];
    std::vector<std::pair<std::string, std::string>> images;
    auto save = [&](const std::string& what, const RgbImage& image, const std::string& caption) {
      const std::string relative = "examples/" + names[r] + "_" + what + ".png";
      WriteRgb(out_dir / relative, image);
      images.emplace_back(relative, caption);
    };
    char caption[160];
    std::snprintf(caption, sizeof(caption), "%.1f %% person pixels, spread %.3f",
                  100.0 * std::max(0.0, frame.stats.crowd_density), rows[r].spread);
    save("rgb", figures.rgb, frame.id + " (" + caption + ")");
    if (!figures.sparse.empty()) {
      save("sparse", ColorizeDepth(DilateForDisplay(figures.sparse), lo, hi),
           "sparse input (" + std::to_string(CountValidDepth(figures.sparse)) + " px, dilated)");
    }
    if (!figures.gt.empty()) {
      save("gt", ColorizeDepth(DilateForDisplay(figures.gt), lo, hi),
           "ground truth (dilated for display)");
    }
    for (size_t m = 0; m < methods.size(); ++m) {
      const DepthMap& pred = figures.predictions[m];
      if (pred.empty()) continue;
      const std::string method = std::to_string(m);
      save("m" + method, ColorizeDepth(pred, lo, hi), methods[m].result->method);
      save("m" + method + "_err", ColorizeError(pred, figures.gt, kMaxError),
           methods[m].result->method + " |d-d*|/d*");
    }
    report->AddImageRow(images);
    report->AddHtml("<div class=\"row\">" + DepthColorBarSvg(lo, hi) + ErrorColorBarSvg(kMaxError) +
                    "</div>");
    const auto views = views_3d.find(frame.id);
    if (views != views_3d.end()) report->AddHtml(Views3dHtml(views->second, ""));
  }
  WriteFileAtomic(out_dir / "qualitative_frames.txt", list);
}

}  // namespace dnd
