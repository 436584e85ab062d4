#include "metrics/eval_result.h"

#include <cmath>
#include <limits>

#include "metrics/depth_bins.h"
#include "util/error.h"
#include "util/file_util.h"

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

}  // namespace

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
    if (!result.depth_bin_edges_m.empty()) ij["depth_bins"] = ImageDepthBinsToJson(image);
    images[image.frame_id] = ij;
  }
  j["images"] = images;
  if (!result.depth_bin_edges_m.empty()) j["depth_bins"] = DepthBinsToJson(result);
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
    DepthBinsFromJson(j, source, &result);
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

}  // namespace dnd
