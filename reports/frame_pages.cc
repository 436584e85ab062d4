#include "reports/frame_pages.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <set>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core_io/image_io.h"
#include "reports/colormap.h"
#include "reports/html_report.h"
#include "reports/report_tables.h"
#include "reports/svg_plot.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

constexpr double kMaxError = 0.3;
constexpr int kColumns = 4;

// Copies `tile` into `canvas` at tile position (column, row) and writes `label` on it.
void PlaceTile(const RgbImage& tile, int column, int row, const std::string& label,
               cv::Mat* canvas) {
  const int x0 = column * tile.width, y0 = row * tile.height;
  for (int y = 0; y < tile.height; ++y) {
    uint8_t* out = canvas->ptr<uint8_t>(y0 + y) + 3 * x0;
    const uint8_t* in = tile.data.data() + static_cast<size_t>(3) * tile.width * y;
    for (int x = 0; x < tile.width; ++x) {  // RGB -> BGR
      out[3 * x] = in[3 * x + 2];
      out[3 * x + 1] = in[3 * x + 1];
      out[3 * x + 2] = in[3 * x];
    }
  }
  // Hershey fonts are ASCII: other bytes become '?'; long labels are cut to fit.
  std::string text;
  for (char c : label) text += (c >= 32 && c < 127) ? c : '?';
  const size_t max_chars = static_cast<size_t>(std::max(4, tile.width / 6));
  if (text.size() > max_chars) text = text.substr(0, max_chars - 2) + "..";
  const cv::Point at(x0 + 2, y0 + 10);
  cv::putText(*canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.3, cv::Scalar(0, 0, 0), 2,
              cv::LINE_AA);
  cv::putText(*canvas, text, at, cv::FONT_HERSHEY_SIMPLEX, 0.3, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
}

// Builds the composite of one frame and returns the HTML caption of its layout.
std::string WriteComposite(const FrameFigures& figures, const std::vector<FigureMethod>& methods,
                           const FramePageOptions& options, const fs::path& path) {
  const auto [tw, th] =
      FitSize(figures.rgb.width, figures.rgb.height, options.tile_width, options.tile_height);
  const int rows = 1 + static_cast<int>((methods.size() + 1) / 2);
  cv::Mat canvas(rows * th, kColumns * tw, CV_8UC3, cv::Scalar(255, 255, 255));
  const double lo = figures.range_m[0], hi = figures.range_m[1];
  PlaceTile(ShrinkRgb(figures.rgb, tw, th), 0, 0, "rgb", &canvas);
  if (!figures.sparse.empty()) {
    PlaceTile(ColorizeDepth(ShrinkDepth(figures.sparse, tw, th), lo, hi), 1, 0, "sparse", &canvas);
  }
  const DepthMap gt = ShrinkDepth(figures.gt, tw, th);
  PlaceTile(ColorizeDepth(gt, lo, hi), 2, 0, "gt", &canvas);
  std::string caption = "row 1: rgb, sparse input, ground truth";
  for (size_t m = 0; m < methods.size(); ++m) {
    const int row = 1 + static_cast<int>(m / 2), column = 2 * static_cast<int>(m % 2);
    if (m % 2 == 0) caption += "; row " + std::to_string(row + 1) + ":";
    const std::string& name = methods[m].result->method;
    caption += (m % 2 == 0 ? " " : ", ") + HtmlReport::Escape(name) + " prediction and error";
    if (figures.predictions[m].empty()) continue;
    const DepthMap pred = ShrinkDepth(figures.predictions[m], tw, th);
    PlaceTile(ColorizeDepth(pred, lo, hi), column, row, name, &canvas);
    PlaceTile(ColorizeError(pred, gt, kMaxError), column + 1, row, name + " err", &canvas);
  }
  WriteViaTemporary(path, [&](const fs::path& tmp) {
    if (!cv::imwrite(tmp.string(), canvas, {cv::IMWRITE_JPEG_QUALITY, options.jpeg_quality})) {
      Fail(path.string(), ": image write failed");
    }
  });
  return caption;
}

// The metrics of one frame for every method, one table per region.
void AddFrameTables(const std::string& frame_id, const std::vector<EvaluationResult>& results,
                    HtmlReport* page) {
  const std::vector<MetricField> fields = PaperMetricFields();
  for (int region : {kRegionFB, kRegionF, kRegionB}) {
    std::vector<std::string> header = {"method"};
    for (const MetricField& field : fields) header.push_back(field.heading);
    header.push_back("pixels");
    std::vector<std::vector<HtmlCell>> rows;
    for (const EvaluationResult& result : results) {
      const auto it = std::find_if(result.images.begin(), result.images.end(),
                                   [&](const ImageResult& i) { return i.frame_id == frame_id; });
      if (it == result.images.end()) continue;
      const DepthMetrics& m = it->metrics[region];
      std::vector<HtmlCell> row = {TextCell(result.method)};
      for (const MetricField& field : fields) {
        HtmlCell cell = TextCell(FormatMetric(m.*field.member));
        cell.sort_value = m.*field.member;
        row.push_back(cell);
      }
      HtmlCell pixels = TextCell(std::to_string(m.num_pixels) +
                                 (it->in_average[region] ? "" : " (not in average)"));
      pixels.sort_value = static_cast<double>(m.num_pixels);
      row.push_back(pixels);
      rows.push_back(row);
    }
    page->AddHeading(region == kRegionFB  ? "F+B (all pixels)"
                     : region == kRegionF ? "F (people)"
                                          : "B (background)");
    page->AddSortableTable(header, rows);
  }
}

}  // namespace

std::map<std::string, std::string> WriteFramePages(const Split& split,
                                                   const std::vector<EvaluationResult>& results,
                                                   const std::vector<FigureMethod>& methods,
                                                   const FramePageOptions& options,
                                                   const fs::path& out_dir) {
  Check(options.tile_width >= 8 && options.tile_height >= 8 && options.jpeg_quality >= 1 &&
            options.jpeg_quality <= 100,
        "report: frame pages need tiles of at least 8x8 and a JPEG quality in [1, 100]");
  std::set<std::string> evaluated;
  for (const EvaluationResult& result : results) {
    for (const ImageResult& image : result.images) evaluated.insert(image.frame_id);
  }
  std::vector<size_t> frames;
  std::vector<std::string> ids;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    if (!evaluated.count(split.frames[i].id) || split.frames[i].gt.empty()) continue;
    frames.push_back(i);
    ids.push_back(split.frames[i].id);
  }
  const std::vector<std::string> names = SafeFileNames(ids);
  std::map<std::string, std::string> pages;
  for (size_t k = 0; k < ids.size(); ++k) pages[ids[k]] = "frames/" + names[k] + ".html";
  CreateDirectories(out_dir / "frames");
  Progress progress("report frames", static_cast<int64_t>(frames.size()));
  ParallelFor(frames.size(), options.threads, [&](size_t k) {
    const FrameRecord& frame = split.frames[frames[k]];
    const FrameFigures figures = LoadFrameFigures(split, frame, methods);
    const std::string caption =
        WriteComposite(figures, methods, options, out_dir / "frames" / (names[k] + ".jpg"));
    HtmlReport page(options.title + ": frame " + frame.id);
    std::string nav = "<nav><a href=\"../index.html\">index</a>";
    if (k > 0) nav += "<a href=\"" + names[k - 1] + ".html\" rel=\"prev\">previous</a>";
    if (k + 1 < frames.size()) nav += "<a href=\"" + names[k + 1] + ".html\" rel=\"next\">next</a>";
    page.AddHtml(nav + "</nav>");
    char line[200];
    std::snprintf(line, sizeof(line), "frame %zu of %zu; %.1f %% person pixels; ", k + 1,
                  frames.size(), 100.0 * std::max(0.0, frame.stats.crowd_density));
    page.AddParagraph(line + std::string("sequence ") + frame.sequence + ", sensor " +
                      frame.sensor_id);
    page.AddHtml("<figure><img class=\"composite\" src=\"" + names[k] + ".jpg\" alt=\"" +
                 HtmlReport::Escape("frame " + frame.id) + "\"><figcaption>" + caption +
                 "</figcaption></figure>");
    page.AddHtml("<div class=\"row\">" + DepthColorBarSvg(figures.range_m[0], figures.range_m[1]) +
                 ErrorColorBarSvg(kMaxError) + "</div>");
    if (options.views_3d != nullptr) {
      const auto views = options.views_3d->find(frame.id);
      if (views != options.views_3d->end()) {
        page.AddHeading("3D views (prediction left, ground truth right; .vtp for ParaView)");
        page.AddHtml(Views3dHtml(views->second, "../"));
      }
    }
    AddFrameTables(frame.id, results, &page);
    page.Write(out_dir / "frames" / (names[k] + ".html"));
    progress.Advance();
  });
  progress.Finish();
  return pages;
}

std::string Views3dHtml(const FrameViews3d& views, const std::string& prefix) {
  std::string html = "<div class=\"row\">";
  for (const auto& [path, caption] : views.images) {
    html += "<figure><a href=\"" + HtmlReport::Escape(prefix + path) + "\"><img class=\"view3d\" src=\"" +
            HtmlReport::Escape(prefix + path) + "\" alt=\"" + HtmlReport::Escape(caption) +
            "\"></a><figcaption>" + HtmlReport::Escape(caption) + "</figcaption></figure>";
  }
  html += "</div>";
  if (!views.clouds.empty()) {
    html += "<p class=\"clouds\">point clouds (.vtp):";
    for (const std::string& cloud : views.clouds) {
      html += " <a href=\"" + HtmlReport::Escape(prefix + cloud) + "\">" +
              HtmlReport::Escape(fs::path(cloud).filename().string()) + "</a>";
    }
    html += "</p>";
  }
  return html;
}

std::string WorstFramesHtml(const std::vector<EvaluationResult>& results,
                            const std::map<std::string, std::string>& pages, size_t count) {
  std::string html;
  for (const EvaluationResult& result : results) {
    std::vector<const ImageResult*> images;
    for (const ImageResult& image : result.images) {
      if (image.in_average[kRegionFB] && std::isfinite(image.metrics[kRegionFB].abs_rel)) {
        images.push_back(&image);
      }
    }
    std::stable_sort(images.begin(), images.end(), [](const ImageResult* a, const ImageResult* b) {
      return a->metrics[kRegionFB].abs_rel > b->metrics[kRegionFB].abs_rel;
    });
    if (images.size() > count) images.resize(count);
    html += "<p class=\"worst\"><b>" + HtmlReport::Escape(result.method) + ":</b> ";
    for (const ImageResult* image : images) {
      const auto it = pages.find(image->frame_id);
      const std::string text = HtmlReport::Escape(image->frame_id) + " (" +
                               FormatMetric(image->metrics[kRegionFB].abs_rel) + ")";
      html += it == pages.end()
                  ? text + " "
                  : "<a href=\"" + HtmlReport::Escape(it->second) + "\">" + text + "</a> ";
    }
    html += "</p>";
  }
  return html;
}

}  // namespace dnd
