#include "reports/frame_views.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include <opencv2/imgproc.hpp>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "reports/colormap.h"

namespace dnd {

namespace {

DepthMap LoadDepthOrEmpty(const Split& split, const FrameRecord& frame, const std::string& kind,
                          const std::string& relative) {
  if (relative.empty()) return DepthMap();
  const auto it = split.info.encodings.find(kind);
  const DepthEncoding encoding =
      it != split.info.encodings.end() ? it->second : DepthEncoding{"auto", 0};
  return ReadDepth(split.Resolve(relative), encoding, frame.camera.width, frame.camera.height);
}

}  // namespace

FrameFigures LoadFrameFigures(const Split& split, const FrameRecord& frame,
                              const std::vector<FigureMethod>& methods) {
  FrameFigures figures;
  figures.gt = LoadDepthOrEmpty(split, frame, "gt", frame.gt);
  figures.range_m = DepthPercentiles(figures.gt, 2, 98);
  figures.rgb = ReadRgb(split.Resolve(frame.rgb));
  if (!frame.mask.empty()) {
    const InstanceMask mask = ReadInstanceMask(split.Resolve(frame.mask));
    if (mask.width == figures.rgb.width && mask.height == figures.rgb.height) {
      OverlayMaskOutline(mask, &figures.rgb);
    }
  }
  figures.sparse = LoadDepthOrEmpty(split, frame, "sparse", frame.sparse);
  for (const FigureMethod& method : methods) {
    DepthMap pred;
    if (method.source != nullptr && method.source->Has(frame.id) && !figures.gt.empty()) {
      pred = method.source->Load(frame.id, figures.gt.width, figures.gt.height);
      if (pred.width != figures.gt.width || pred.height != figures.gt.height) {
        cv::Mat resized;
        cv::resize(AsCvMat(pred), resized, cv::Size(figures.gt.width, figures.gt.height), 0, 0,
                   cv::INTER_NEAREST);
        pred = DepthFromCvMat(resized);
      }
      const EvaluationResult& result = *method.result;
      const PredictionKind kind = method.source->info().kind;
      AlignPrediction(&pred, figures.gt, kind, ResolveAlignmentMode(result.alignment, kind),
                      MakeKernelOptions(result.protocol, pred.width, pred.height));
    }
    figures.predictions.push_back(std::move(pred));
  }
  return figures;
}

DepthMap DilateForDisplay(const DepthMap& depth) {
  DepthMap shown = depth;
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const float d = depth.at(x, y);
      if (d <= 0) continue;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int nx = x + dx, ny = y + dy;
          if (nx >= 0 && ny >= 0 && nx < depth.width && ny < depth.height &&
              depth.at(nx, ny) <= 0) {
            shown.at(nx, ny) = d;
          }
        }
      }
    }
  }
  return shown;
}

DepthMap ShrinkDepth(const DepthMap& depth, int width, int height) {
  DepthMap out(width, height, 1, 0.0f);
  if (depth.empty()) return out;
  // Output pixel (ox, oy) averages the source block [x0, x1) x [y0, y1), at least one pixel.
  auto block = [](int o, int out_size, int in_size) {
    const int lo = std::min(in_size - 1, static_cast<int>(int64_t{o} * in_size / out_size));
    const int hi = static_cast<int>(int64_t{o + 1} * in_size / out_size);
    return std::array<int, 2>{lo, std::max(lo + 1, std::min(hi, in_size))};
  };
  for (int oy = 0; oy < height; ++oy) {
    const auto [y0, y1] = block(oy, height, depth.height);
    for (int ox = 0; ox < width; ++ox) {
      const auto [x0, x1] = block(ox, width, depth.width);
      double sum = 0;
      int count = 0;
      for (int y = y0; y < y1; ++y) {
        for (int x = x0; x < x1; ++x) {
          const float d = depth.at(x, y);
          if (d > 0 && std::isfinite(d)) {
            sum += d;
            ++count;
          }
        }
      }
      if (count > 0) out.at(ox, oy) = static_cast<float>(sum / count);
    }
  }
  return out;
}

RgbImage ShrinkRgb(const RgbImage& image, int width, int height) {
  RgbImage copy = image;
  cv::Mat small;
  cv::resize(AsCvMat(copy), small, cv::Size(width, height), 0, 0, cv::INTER_AREA);
  RgbImage out(width, height, 3, 0);
  for (int y = 0; y < height; ++y) {
    std::copy(small.ptr<uint8_t>(y), small.ptr<uint8_t>(y) + 3 * width,
              out.data.begin() + static_cast<std::ptrdiff_t>(3 * width) * y);
  }
  return out;
}

std::array<int, 2> FitSize(int width, int height, int max_width, int max_height) {
  if (width <= 0 || height <= 0) return {max_width, max_height};
  const double scale =
      std::min(static_cast<double>(max_width) / width, static_cast<double>(max_height) / height);
  return {std::max(1, static_cast<int>(width * scale)),
          std::max(1, static_cast<int>(height * scale))};
}

std::vector<std::string> SafeFileNames(const std::vector<std::string>& ids) {
  std::vector<std::string> names;
  std::set<std::string> used;
  for (size_t i = 0; i < ids.size(); ++i) {
    std::string name = ids[i];
    for (char& c : name) {
      if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
    }
    if (name.empty() || name[0] == '.') name = "_" + name;
    if (used.count(name)) name += "_" + std::to_string(i);
    used.insert(name);
    names.push_back(name);
  }
  return names;
}

}  // namespace dnd
