#include "metrics/eval_table.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "util/file_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string Cell(double fb, double f) {
  char buffer[64];
  if (std::isnan(f)) {
    std::snprintf(buffer, sizeof(buffer), "%.3f / -", fb);
  } else {
    std::snprintf(buffer, sizeof(buffer), "%.3f / %.3f", fb, f);
  }
  return buffer;
}

std::string Pad(const std::string& text, size_t width) {
  return text.size() >= width ? text + " " : text + std::string(width - text.size(), ' ');
}

// Writes one row per result: the method, then "F+B / F" of the first 7 metrics of `which`
// (RegionSummary::mean or ::pooled); F is "-" for a result without F images.
void WriteTableRows(const std::vector<EvaluationResult>& results,
                    DepthMetrics RegionSummary::*which, size_t name_width, size_t cell_width,
                    std::ostringstream& out) {
  const std::vector<MetricField>& fields = MetricFields();
  for (const EvaluationResult& r : results) {
    out << Pad(r.method, name_width);
    for (size_t f = 0; f < 7; ++f) {
      const double fb = (r.regions[kRegionFB].*which).*fields[f].member;
      const double fv = r.regions[kRegionF].num_images > 0
                            ? (r.regions[kRegionF].*which).*fields[f].member
                            : kNaN;
      out << Pad(Cell(fb, fv), cell_width);
    }
    out << "\n";
  }
}

}  // namespace

std::string FormatTable(const std::vector<EvaluationResult>& results) {
  std::ostringstream out;
  if (results.empty()) return "";
  size_t name_width = 8;
  for (const EvaluationResult& r : results) name_width = std::max(name_width, r.method.size() + 2);
  const size_t cell_width = 16;
  const char* headings[] = {"Abs Rel", "Sq Rel",   "RMSE (m)", "RMSE log",
                            "d<1.25",  "d<1.25^2", "d<1.25^3"};
  out << "each cell: F+B / F (mean over images; F over images with >= "
      << results[0].protocol.protocol.min_person_pixels << " valid person pixels)\n";
  out << Pad("Method", name_width);
  for (const char* h : headings) out << Pad(h, cell_width);
  out << "\n";
  WriteTableRows(results, &RegionSummary::mean, name_width, cell_width, out);
  out << "pooled over all pixels of the averaged images (F+B / F):\n";
  WriteTableRows(results, &RegionSummary::pooled, name_width, cell_width, out);
  out << "95 % bootstrap interval of the F+B / F mean Abs Rel:";
  for (const EvaluationResult& r : results) {
    char text[160];
    std::snprintf(text, sizeof(text), " %s [%.3f, %.3f] / [%.3f, %.3f];", r.method.c_str(),
                  r.regions[kRegionFB].ci_low.abs_rel, r.regions[kRegionFB].ci_high.abs_rel,
                  r.regions[kRegionF].ci_low.abs_rel, r.regions[kRegionF].ci_high.abs_rel);
    out << text;
  }
  out << " (" << results[0].bootstrap.samples << " resamples, seed " << results[0].bootstrap.seed
      << ")\n";
  out << "\n" << DescribeProtocol(results[0].protocol);
  const nlohmann::json first_protocol = ResolvedProtocolToJson(results[0].protocol);
  for (const EvaluationResult& r : results) {
    if (ResolvedProtocolToJson(r.protocol) != first_protocol) {
      out << "WARNING: " << r.method << " was evaluated with a different protocol:\n"
          << DescribeProtocol(r.protocol);
    }
  }
  for (const EvaluationResult& r : results) out << FormatCounts(r);
  return out.str();
}

std::string FormatCounts(const EvaluationResult& r) {
  const EvaluationCounts& c = r.counts;
  std::ostringstream out;
  out << r.method << ": " << c.evaluated << " of " << c.test_frames
      << " test frames evaluated (prediction " << r.prediction_kind << ", alignment " << r.alignment
      << "); images averaged: F+B " << r.regions[kRegionFB].num_images << ", F "
      << r.regions[kRegionF].num_images << ", B " << r.regions[kRegionB].num_images << "\n";
  out << "  missing predictions " << c.missing_predictions << ", no ground truth "
      << c.no_ground_truth << ", no mask " << c.no_mask << ", resized " << c.resized
      << ", alignment fallbacks " << c.alignment_fallbacks << "\n";
  out << "  invalid predictions at evaluated pixels: NaN " << c.pred_nan << ", inf " << c.pred_inf
      << ", <= 0 " << c.pred_nonpositive << " (" << r.protocol.protocol.invalid_prediction << ")\n";
  for (const std::string& note : r.notes) out << "  note: " << note << "\n";
  return out.str();
}

void WritePerImageCsv(const fs::path& path, const EvaluationResult& result) {
  if (!path.parent_path().empty()) CreateDirectories(path.parent_path());
  std::ostringstream out;
  out << "frame_id,region,in_average,num_pixels";
  for (const MetricField& field : MetricFields()) out << "," << field.name;
  out << "\n";
  char buffer[64];
  for (const ImageResult& image : result.images) {
    for (int r = 0; r < kNumRegions; ++r) {
      out << image.frame_id << "," << RegionName(r) << "," << (image.in_average[r] ? 1 : 0) << ","
          << image.metrics[r].num_pixels;
      for (const MetricField& field : MetricFields()) {
        const double v = image.metrics[r].*field.member;
        if (std::isfinite(v)) {
          std::snprintf(buffer, sizeof(buffer), "%.9g", v);
          out << "," << buffer;
        } else {
          out << ",";
        }
      }
      out << "\n";
    }
  }
  WriteFileAtomic(path, out.str());
}

}  // namespace dnd
