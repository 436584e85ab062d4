#include "metrics/evaluate.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include <opencv2/imgproc.hpp>

#include "core_io/depth_io.h"
#include "core_io/image_io.h"
#include "util/error.h"
#include "util/file_util.h"
#include "util/parallel_for.h"
#include "util/progress.h"
#include "util/provenance.h"
#include "util/string_util.h"

namespace dnd {

namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

nlohmann::json NumberOrNull(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nlohmann::json();
}

double NumberFromJson(const nlohmann::json& value) {
  return value.is_null() ? kNaN : value.get<double>();
}

nlohmann::json MetricsToJson(const DepthMetrics& m) {
  nlohmann::json j;
  for (const MetricField& field : MetricFields()) j[field.name] = NumberOrNull(m.*field.member);
  return j;
}

DepthMetrics MetricsFromJson(const nlohmann::json& j) {
  DepthMetrics m;
  for (const MetricField& field : MetricFields())
    m.*field.member = NumberFromJson(j.at(field.name));
  return m;
}

DepthMap ResizeDepth(DepthMap& depth, int width, int height, const std::string& mode) {
  cv::Mat resized;
  cv::resize(AsCvMat(depth), resized, cv::Size(width, height), 0, 0,
             mode == "nearest" ? cv::INTER_NEAREST_EXACT : cv::INTER_LINEAR);
  return DepthFromCvMat(resized);
}

// Evaluates one frame (thread-safe).
ImageResult EvaluateFrame(const Split& split, const FrameRecord& frame,
                          const PredictionSource& pred, const ResolvedProtocol& protocol,
                          AlignmentMode mode, bool* resized) {
  ImageResult image;
  image.frame_id = frame.id;
  DepthEncoding gt_encoding;
  gt_encoding.format = "auto";
  auto it = split.info.encodings.find("gt");
  if (it != split.info.encodings.end()) gt_encoding = it->second;
  const DepthMap gt =
      ReadDepth(split.Resolve(frame.gt), gt_encoding, frame.camera.width, frame.camera.height);
  InstanceMask mask;
  if (!frame.mask.empty()) {
    mask = ReadInstanceMask(split.Resolve(frame.mask));
    if (mask.width != gt.width || mask.height != gt.height) {
      Fail("frame ", frame.id, ": mask ", frame.mask, " is ", mask.width, "x", mask.height,
           " but ground truth is ", gt.width, "x", gt.height);
    }
    image.has_mask = true;
  }
  DepthMap depth = pred.Load(frame.id, gt.width, gt.height);
  *resized = false;
  if (depth.width != gt.width || depth.height != gt.height) {
    if (protocol.protocol.resize == "none") {
      Fail("frame ", frame.id, ": prediction is ", depth.width, "x", depth.height,
           " but ground truth is ", gt.width, "x", gt.height,
           " (pass --resize nearest or --resize bilinear to resample predictions)");
    }
    depth = ResizeDepth(depth, gt.width, gt.height, protocol.protocol.resize);
    *resized = true;
  }
  const KernelOptions kernel = MakeKernelOptions(protocol, gt.width, gt.height);
  image.alignment = AlignPrediction(&depth, gt, pred.info().kind, mode, kernel);
  const ImageSums sums =
      AccumulateImage(depth.data.data(), gt.data.data(),
                      image.has_mask ? mask.data.data() : nullptr, gt.width, gt.height, kernel);
  image.pred_nan = sums.pred_nan;
  image.pred_inf = sums.pred_inf;
  image.pred_nonpositive = sums.pred_nonpositive;
  if (protocol.protocol.invalid_prediction == "error" &&
      sums.pred_nan + sums.pred_inf + sums.pred_nonpositive > 0) {
    Fail("frame ", frame.id, ": prediction has ", sums.pred_nan, " NaN, ", sums.pred_inf,
         " inf and ", sums.pred_nonpositive,
         " non-positive values at valid ground-truth pixels (protocol invalid_prediction = "
         "error; use clamp or exclude)");
  }
  image.sums[kRegionF] = sums.f;
  image.sums[kRegionB] = sums.b;
  image.sums[kRegionFB] = sums.f;
  image.sums[kRegionFB].Add(sums.b);
  const SqRelVariant variant = SqRelVariantOf(protocol.protocol);
  for (int r = 0; r < kNumRegions; ++r) image.metrics[r] = FinalizeMetrics(image.sums[r], variant);
  const EvalProtocol& p = protocol.protocol;
  image.in_average[kRegionFB] = image.sums[kRegionFB].n >= p.min_valid_pixels;
  image.in_average[kRegionF] = image.has_mask && image.sums[kRegionF].n >= p.min_person_pixels;
  image.in_average[kRegionB] = image.has_mask && image.sums[kRegionB].n >= p.min_valid_pixels;
  return image;
}

std::string ListIds(const std::vector<std::string>& ids, size_t limit) {
  std::vector<std::string> shown(ids.begin(), ids.begin() + std::min(limit, ids.size()));
  std::string text = Join(shown, ", ");
  if (ids.size() > limit) text += StrCat(", ... and ", ids.size() - limit, " more");
  return text;
}

}  // namespace

const char* RegionName(int region) {
  switch (region) {
    case kRegionFB:
      return "FB";
    case kRegionF:
      return "F";
    default:
      return "B";
  }
}

void EvaluateOptions::Check() const {
  protocol.Check();
  dnd::Check(threads >= 0, "--threads must be >= 0, got ", threads);
  dnd::Check(bootstrap.samples >= 0, "--bootstrap must be >= 0, got ", bootstrap.samples);
  dnd::Check(bootstrap.confidence > 0 && bootstrap.confidence < 1,
             "bootstrap confidence must be in (0, 1), got ", bootstrap.confidence);
}

EvaluationResult Evaluate(const Split& split, const PredictionSource& pred,
                          const EvaluateOptions& options) {
  options.Check();
  EvaluationResult result;
  result.split_path = split.dir.string();
  result.split_hash = fs::exists(split.dir / "frames.jsonl") ? SplitHash(split.dir) : "";
  result.dataset = split.info.dataset;
  result.prediction_path = pred.path().string();
  result.prediction_kind = PredictionKindName(pred.info().kind);
  result.protocol = ResolveProtocol(options.protocol, split.info.gt_valid_range_m);
  result.bootstrap = options.bootstrap;
  const AlignmentMode mode = ResolveAlignmentMode(options.protocol.alignment, pred.info().kind);
  result.alignment = AlignmentModeName(mode);
  result.method = options.method_name;
  if (result.method.empty()) result.method = pred.info().method;
  if (result.method.empty()) {
    fs::path p = pred.path();
    if (p.filename().empty()) p = p.parent_path();
    result.method = fs::is_directory(p) ? p.filename().string() : p.stem().string();
  }

  if (!pred.info().split_hash.empty() && pred.info().split_hash != result.split_hash) {
    result.notes.push_back(StrCat("predictions were made for split ",
                                  pred.info().split_hash.substr(0, 12), "..., evaluated on ",
                                  result.split_hash.substr(0, 12), "...: matched by frame id"));
  }
  // Test frames, matched by id.
  std::vector<size_t> todo;
  for (size_t i = 0; i < split.frames.size(); ++i) {
    const FrameRecord& frame = split.frames[i];
    if (frame.partition != Partition::kTest) continue;
    ++result.counts.test_frames;
    if (frame.gt.empty()) {
      result.no_ground_truth_ids.push_back(frame.id);
      continue;
    }
    if (!pred.Has(frame.id)) {
      result.missing_frame_ids.push_back(frame.id);
      continue;
    }
    todo.push_back(i);
  }
  result.counts.no_ground_truth = static_cast<int64_t>(result.no_ground_truth_ids.size());
  result.counts.missing_predictions = static_cast<int64_t>(result.missing_frame_ids.size());
  if (!result.missing_frame_ids.empty() && !options.allow_missing) {
    Fail(pred.path().string(), ": no prediction for ", result.missing_frame_ids.size(), " of ",
         result.counts.test_frames, " test frames of ", split.dir.string(), ": ",
         ListIds(result.missing_frame_ids, 20), " (pass --allow-missing to evaluate the rest)");
  }
  Check(!todo.empty(), split.dir.string(), ": no test frame with ground truth and a prediction (",
        result.counts.test_frames, " test frames, ", result.counts.no_ground_truth,
        " without ground truth, ", result.counts.missing_predictions, " without prediction)");

  // Threads over images.
  result.images.resize(todo.size());
  std::vector<char> resized(todo.size(), 0);
  Progress progress("eval " + result.method, static_cast<int64_t>(todo.size()));
  ParallelFor(todo.size(), options.threads, [&](size_t k) {
    bool was_resized = false;
    result.images[k] =
        EvaluateFrame(split, split.frames[todo[k]], pred, result.protocol, mode, &was_resized);
    resized[k] = was_resized ? 1 : 0;
    progress.Advance();
  });
  progress.Finish();

  for (size_t k = 0; k < result.images.size(); ++k) {
    const ImageResult& image = result.images[k];
    ++result.counts.evaluated;
    if (!image.has_mask) ++result.counts.no_mask;
    if (image.alignment.fell_back_to_median) ++result.counts.alignment_fallbacks;
    result.counts.pred_nan += image.pred_nan;
    result.counts.pred_inf += image.pred_inf;
    result.counts.pred_nonpositive += image.pred_nonpositive;
    result.counts.resized += resized[k];
  }
  SummarizeRegions(&result);

  Provenance provenance = Provenance::ForCurrentProcess();
  provenance.AddInputHash("split", split.dir.string(), result.split_hash);
  provenance.options["protocol"] = result.protocol.protocol.name;
  provenance.options["alignment"] = result.alignment;
  result.provenance = nlohmann::json::parse(provenance.ToJson());
  return result;
}

EvaluationResult Evaluate(const fs::path& split_dir, const fs::path& pred_path,
                          const EvaluateOptions& options) {
  options.Check();
  const Split split = ReadSplit(split_dir);
  const PredictionSource pred = PredictionSource::Open(pred_path);
  return Evaluate(split, pred, options);
}

void SummarizeRegions(EvaluationResult* result) {
  const SqRelVariant variant = SqRelVariantOf(result->protocol.protocol);
  const std::vector<MetricField>& fields = MetricFields();
  for (int r = 0; r < kNumRegions; ++r) {
    RegionSummary summary;
    MetricSums pooled;
    std::vector<std::vector<double>> values(fields.size());
    for (const ImageResult& image : result->images) {
      if (!image.in_average[r]) continue;
      ++summary.num_images;
      summary.num_pixels += image.metrics[r].num_pixels;
      pooled.Add(image.sums[r]);
      for (size_t f = 0; f < fields.size(); ++f) {
        values[f].push_back(image.metrics[r].*fields[f].member);
      }
    }
    summary.pooled = FinalizeMetrics(pooled, variant);
    summary.mean.num_pixels = summary.num_pixels;
    summary.ci_low.num_pixels = summary.ci_high.num_pixels = summary.num_pixels;
    const auto intervals = BootstrapMeanIntervals(values, result->bootstrap);
    for (size_t f = 0; f < fields.size(); ++f) {
      summary.mean.*fields[f].member = MeanIgnoringNaN(values[f]);
      summary.ci_low.*fields[f].member = intervals[f].first;
      summary.ci_high.*fields[f].member = intervals[f].second;
    }
    result->regions[r] = summary;
  }
}

nlohmann::json ResultToJson(const EvaluationResult& result) {
  nlohmann::json j;
  j["schema"] = "dnd.eval_result";
  j["schema_version"] = 1;
  j["method"] = result.method;
  j["split"] = {
      {"path", result.split_path}, {"hash", result.split_hash}, {"dataset", result.dataset}};
  j["prediction"] = {{"path", result.prediction_path},
                     {"kind", result.prediction_kind},
                     {"alignment", result.alignment}};
  j["protocol"] = ResolvedProtocolToJson(result.protocol);
  j["conventions_text"] = DescribeProtocol(result.protocol);
  j["bootstrap"] = {{"samples", result.bootstrap.samples},
                    {"seed", result.bootstrap.seed},
                    {"confidence", result.bootstrap.confidence}};
  const EvaluationCounts& c = result.counts;
  j["counts"] = {{"test_frames", c.test_frames},
                 {"evaluated", c.evaluated},
                 {"missing_predictions", c.missing_predictions},
                 {"no_ground_truth", c.no_ground_truth},
                 {"no_mask", c.no_mask},
                 {"alignment_fallbacks", c.alignment_fallbacks},
                 {"pred_nan", c.pred_nan},
                 {"pred_inf", c.pred_inf},
                 {"pred_nonpositive", c.pred_nonpositive},
                 {"resized", c.resized}};
  j["missing_frame_ids"] = result.missing_frame_ids;
  j["no_ground_truth_ids"] = result.no_ground_truth_ids;
  j["notes"] = result.notes;
  nlohmann::json regions = nlohmann::json::object();
  for (int r = 0; r < kNumRegions; ++r) {
    const RegionSummary& s = result.regions[r];
    regions[RegionName(r)] = {
        {"num_images", s.num_images},          {"num_pixels", s.num_pixels},
        {"mean", MetricsToJson(s.mean)},       {"ci_low", MetricsToJson(s.ci_low)},
        {"ci_high", MetricsToJson(s.ci_high)}, {"pooled", MetricsToJson(s.pooled)}};
  }
  j["regions"] = regions;
  nlohmann::json images = nlohmann::json::object();
  for (const ImageResult& image : result.images) {
    nlohmann::json ij;
    ij["has_mask"] = image.has_mask;
    ij["alignment"] = {{"scale", NumberOrNull(image.alignment.scale)},
                       {"shift", NumberOrNull(image.alignment.shift)},
                       {"num_pixels", image.alignment.num_pixels},
                       {"fell_back_to_median", image.alignment.fell_back_to_median}};
    ij["pred_nan"] = image.pred_nan;
    ij["pred_inf"] = image.pred_inf;
    ij["pred_nonpositive"] = image.pred_nonpositive;
    for (int r = 0; r < kNumRegions; ++r) {
      nlohmann::json m = MetricsToJson(image.metrics[r]);
      m["num_pixels"] = image.metrics[r].num_pixels;
      m["in_average"] = image.in_average[r];
      ij[RegionName(r)] = m;
    }
    images[image.frame_id] = ij;
  }
  j["images"] = images;
  nlohmann::json order = nlohmann::json::array();
  for (const ImageResult& image : result.images) order.push_back(image.frame_id);
  j["frame_ids"] = order;
  j["provenance"] = result.provenance;
  return j;
}

EvaluationResult ResultFromJson(const nlohmann::json& j, const std::string& source) {
  EvaluationResult result;
  try {
    Check(j.value("schema", "") == "dnd.eval_result", source,
          ": not a dnd evaluation result (schema is not dnd.eval_result)");
    Check(j.at("schema_version").get<int>() == 1, source, ": unknown schema_version ",
          j.at("schema_version").dump());
    result.method = j.at("method").get<std::string>();
    result.split_path = j.at("split").at("path").get<std::string>();
    result.split_hash = j.at("split").at("hash").get<std::string>();
    result.dataset = j.at("split").at("dataset").get<std::string>();
    result.prediction_path = j.at("prediction").at("path").get<std::string>();
    result.prediction_kind = j.at("prediction").at("kind").get<std::string>();
    result.alignment = j.at("prediction").at("alignment").get<std::string>();
    result.protocol = ResolvedProtocolFromJson(j.at("protocol"), source);
    result.bootstrap.samples = j.at("bootstrap").at("samples").get<int>();
    result.bootstrap.seed = j.at("bootstrap").at("seed").get<uint64_t>();
    result.bootstrap.confidence = j.at("bootstrap").at("confidence").get<double>();
    const nlohmann::json& c = j.at("counts");
    EvaluationCounts& counts = result.counts;
    counts.test_frames = c.at("test_frames").get<int64_t>();
    counts.evaluated = c.at("evaluated").get<int64_t>();
    counts.missing_predictions = c.at("missing_predictions").get<int64_t>();
    counts.no_ground_truth = c.at("no_ground_truth").get<int64_t>();
    counts.no_mask = c.at("no_mask").get<int64_t>();
    counts.alignment_fallbacks = c.at("alignment_fallbacks").get<int64_t>();
    counts.pred_nan = c.at("pred_nan").get<int64_t>();
    counts.pred_inf = c.at("pred_inf").get<int64_t>();
    counts.pred_nonpositive = c.at("pred_nonpositive").get<int64_t>();
    counts.resized = c.at("resized").get<int64_t>();
    result.missing_frame_ids = j.at("missing_frame_ids").get<std::vector<std::string>>();
    result.no_ground_truth_ids = j.at("no_ground_truth_ids").get<std::vector<std::string>>();
    if (j.contains("notes")) result.notes = j.at("notes").get<std::vector<std::string>>();
    for (int r = 0; r < kNumRegions; ++r) {
      const nlohmann::json& rj = j.at("regions").at(RegionName(r));
      RegionSummary& s = result.regions[r];
      s.num_images = rj.at("num_images").get<int64_t>();
      s.num_pixels = rj.at("num_pixels").get<int64_t>();
      s.mean = MetricsFromJson(rj.at("mean"));
      s.ci_low = MetricsFromJson(rj.at("ci_low"));
      s.ci_high = MetricsFromJson(rj.at("ci_high"));
      s.pooled = MetricsFromJson(rj.at("pooled"));
      s.mean.num_pixels = s.num_pixels;
    }
    const nlohmann::json& images = j.at("images");
    const std::vector<std::string> order = j.at("frame_ids").get<std::vector<std::string>>();
    Check(order.size() == images.size(), source, ": frame_ids lists ", order.size(),
          " ids but images holds ", images.size());
    for (const std::string& id : order) {
      const nlohmann::json& ij = images.at(id);
      ImageResult image;
      image.frame_id = id;
      image.has_mask = ij.at("has_mask").get<bool>();
      image.alignment.scale = NumberFromJson(ij.at("alignment").at("scale"));
      image.alignment.shift = NumberFromJson(ij.at("alignment").at("shift"));
      image.alignment.num_pixels = ij.at("alignment").at("num_pixels").get<int64_t>();
      image.alignment.fell_back_to_median =
          ij.at("alignment").at("fell_back_to_median").get<bool>();
      image.pred_nan = ij.at("pred_nan").get<int64_t>();
      image.pred_inf = ij.at("pred_inf").get<int64_t>();
      image.pred_nonpositive = ij.at("pred_nonpositive").get<int64_t>();
      for (int r = 0; r < kNumRegions; ++r) {
        const nlohmann::json& m = ij.at(RegionName(r));
        image.metrics[r] = MetricsFromJson(m);
        image.metrics[r].num_pixels = m.at("num_pixels").get<int64_t>();
        image.in_average[r] = m.at("in_average").get<bool>();
      }
      result.images.push_back(image);
    }
    if (j.contains("provenance")) result.provenance = j.at("provenance");
  } catch (const nlohmann::json::exception& e) {
    Fail(source, ": malformed evaluation result: ", e.what());
  }
  return result;
}

void WriteResult(const fs::path& path, const EvaluationResult& result) {
  if (!path.parent_path().empty()) CreateDirectories(path.parent_path());
  WriteFileAtomic(path, ResultToJson(result).dump(1) + "\n");
}

EvaluationResult ReadResult(const fs::path& path) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(ReadFileToString(path));
  } catch (const nlohmann::json::exception& e) {
    Fail(path.string(), ": not valid JSON: ", e.what());
  }
  return ResultFromJson(j, path.string());
}

namespace {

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
  const std::vector<MetricField>& fields = MetricFields();
  for (const EvaluationResult& r : results) {
    out << Pad(r.method, name_width);
    for (size_t f = 0; f < 7; ++f) {
      const double fb = r.regions[kRegionFB].mean.*fields[f].member;
      const double fv =
          r.regions[kRegionF].num_images > 0 ? r.regions[kRegionF].mean.*fields[f].member : kNaN;
      out << Pad(Cell(fb, fv), cell_width);
    }
    out << "\n";
  }
  out << "pooled over all pixels of the averaged images (F+B / F):\n";
  for (const EvaluationResult& r : results) {
    out << Pad(r.method, name_width);
    for (size_t f = 0; f < 7; ++f) {
      const double fb = r.regions[kRegionFB].pooled.*fields[f].member;
      const double fv =
          r.regions[kRegionF].num_images > 0 ? r.regions[kRegionF].pooled.*fields[f].member : kNaN;
      out << Pad(Cell(fb, fv), cell_width);
    }
    out << "\n";
  }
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
