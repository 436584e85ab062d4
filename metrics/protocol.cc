#include "metrics/protocol.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

#include "util/error.h"

namespace dnd {

namespace {

bool OneOf(const std::string& value, const std::vector<std::string>& allowed) {
  for (const std::string& a : allowed) {
    if (value == a) return true;
  }
  return false;
}

std::string Number(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  std::ostringstream out;
  out << value;
  return out.str();
}

double JsonNumber(const nlohmann::json& json, const char* key, const std::string& source) {
  if (!json.contains(key)) Fail(source, ": protocol field '", key, "' is missing");
  const nlohmann::json& v = json.at(key);
  if (v.is_null()) return std::numeric_limits<double>::infinity();  // inf is written as null
  if (!v.is_number()) Fail(source, ": protocol field '", key, "' must be a number");
  return v.get<double>();
}

}  // namespace

void EvalProtocol::Check() const {
  dnd::Check(OneOf(name, {"dnd", "dnd_paper", "monodepth2", "bts_nyu", "kitti_devkit", "void"}),
             "protocol: unknown name '", name, "' (known: ", ProtocolNames(), ")");
  dnd::Check(std::isnan(gt_min_m) || gt_min_m >= 0, "protocol: gt_min_m must be >= 0, got ",
             gt_min_m);
  dnd::Check(std::isnan(gt_max_m) || gt_max_m > 0, "protocol: gt_max_m must be > 0, got ",
             gt_max_m);
  dnd::Check(OneOf(clip, {"none", "gt_range"}), "protocol: clip must be none or gt_range, got '",
             clip, "'");
  dnd::Check(OneOf(invalid_prediction, {"clamp", "exclude", "error"}),
             "protocol: invalid_prediction must be clamp, exclude or error, got '",
             invalid_prediction, "'");
  dnd::Check(OneOf(crop, {"none", "eigen_matlab", "eigen_py", "garg"}),
             "protocol: crop must be none, eigen_matlab, eigen_py or garg, got '", crop, "'");
  dnd::Check(OneOf(sq_rel, {"over_gt", "over_gt_squared"}),
             "protocol: sq_rel must be over_gt or over_gt_squared, got '", sq_rel, "'");
  dnd::Check(OneOf(rmse_log, {"ln", "log10", "abs_log10"}),
             "protocol: rmse_log must be ln, log10 or abs_log10, got '", rmse_log, "'");
  dnd::Check(OneOf(resize, {"none", "nearest", "bilinear"}),
             "protocol: resize must be none, nearest or bilinear, got '", resize, "'");
  dnd::Check(OneOf(alignment, {"auto", "none", "median", "lsq", "lsq_inverse"}),
             "protocol: alignment must be auto, none, median, lsq or lsq_inverse, got '", alignment,
             "'");
  dnd::Check(min_person_pixels >= 1, "protocol: min_person_pixels must be >= 1, got ",
             min_person_pixels);
  dnd::Check(min_valid_pixels >= 1, "protocol: min_valid_pixels must be >= 1, got ",
             min_valid_pixels);
}

std::string ProtocolNames() { return "dnd, dnd_paper, monodepth2, bts_nyu, kitti_devkit, void"; }

EvalProtocol ProtocolByName(const std::string& name) {
  EvalProtocol p;
  p.name = name;
  if (name == "dnd") {
    // The defaults.
  } else if (name == "dnd_paper") {
    // What the paper's published values fit (benchmark/paper_check.h decides; see README).
    p.rmse_log = "abs_log10";
    p.sq_rel = "over_gt_squared";
  } else if (name == "monodepth2") {
    p.gt_min_m = 1e-3;
    p.gt_max_m = 80.0;
    p.crop = "garg";
    p.resize = "bilinear";
  } else if (name == "bts_nyu") {
    p.gt_min_m = 1e-3;
    p.gt_max_m = 10.0;
    p.crop = "eigen_py";
  } else if (name == "kitti_devkit") {
    p.gt_min_m = 0.0;
    p.gt_max_m = std::numeric_limits<double>::infinity();
    p.clip = "none";
    p.sq_rel = "over_gt_squared";
  } else if (name == "void") {
    p.gt_min_m = 0.2;
    p.gt_max_m = 5.0;
    p.clip = "none";
  } else {
    Fail("unknown protocol '", name, "' (known: ", ProtocolNames(), ")");
  }
  return p;
}

ResolvedProtocol ResolveProtocol(const EvalProtocol& protocol,
                                 const std::array<double, 2>& split_gt_range_m) {
  protocol.Check();
  ResolvedProtocol r;
  r.protocol = protocol;
  const int from_split =
      (std::isnan(protocol.gt_min_m) ? 1 : 0) + (std::isnan(protocol.gt_max_m) ? 1 : 0);
  r.gt_min_m = std::isnan(protocol.gt_min_m) ? split_gt_range_m[0] : protocol.gt_min_m;
  r.gt_max_m = std::isnan(protocol.gt_max_m) ? split_gt_range_m[1] : protocol.gt_max_m;
  r.gt_range_source = from_split == 2   ? "split.json"
                      : from_split == 1 ? "protocol and split.json"
                                        : "protocol";
  Check(r.gt_min_m < r.gt_max_m, "ground-truth range [", r.gt_min_m, ", ", r.gt_max_m,
        "] m is empty");
  r.clamp_min_m = std::max(r.gt_min_m, 1e-3);
  r.clamp_max_m = std::isfinite(r.gt_max_m) ? r.gt_max_m : 1000.0;
  return r;
}

PixelRect CropRectangle(const std::string& crop, int width, int height) {
  if (crop == "none") return PixelRect{0, 0, width, height};
  if (crop == "eigen_matlab" || crop == "eigen_py") {
    Check(width == 640 && height == 480, "crop ", crop, " is defined for 640x480 images, got ",
          width, "x", height);
    // MATLAB 45:471, 41:601 (1-based, inclusive) = 0-based [44, 471) x [40, 601).
    if (crop == "eigen_matlab") return PixelRect{40, 44, 601, 471};
    return PixelRect{41, 45, 601, 471};
  }
  if (crop == "garg") {
    const int y0 = static_cast<int>(0.40810811 * height);
    const int y1 = static_cast<int>(0.99189189 * height);
    const int x0 = static_cast<int>(0.03594771 * width);
    const int x1 = static_cast<int>(0.96405229 * width);
    return PixelRect{x0, y0, x1, y1};
  }
  Fail("unknown crop '", crop, "'");
}

KernelOptions MakeKernelOptions(const ResolvedProtocol& r, int width, int height) {
  KernelOptions k;
  k.gt_min_m = r.gt_min_m;
  k.gt_max_m = r.gt_max_m;
  k.gt_bounds_inclusive = r.protocol.gt_bounds_inclusive;
  k.clip = r.protocol.clip == "gt_range";
  k.clip_min_m = r.gt_min_m;
  k.clip_max_m = r.gt_max_m;
  k.invalid = r.protocol.invalid_prediction == "exclude" ? InvalidPredictionPolicy::kExclude
                                                         : InvalidPredictionPolicy::kClamp;
  k.clamp_min_m = r.clamp_min_m;
  k.clamp_max_m = r.clamp_max_m;
  k.crop = CropRectangle(r.protocol.crop, width, height);
  return k;
}

SqRelVariant SqRelVariantOf(const EvalProtocol& protocol) {
  return protocol.sq_rel == "over_gt" ? SqRelVariant::kOverGt : SqRelVariant::kOverGtSquared;
}

RmseLogVariant RmseLogVariantOf(const EvalProtocol& protocol) {
  if (protocol.rmse_log == "log10") return RmseLogVariant::kLog10;
  if (protocol.rmse_log == "abs_log10") return RmseLogVariant::kAbsLog10;
  return RmseLogVariant::kLn;
}

nlohmann::json ResolvedProtocolToJson(const ResolvedProtocol& r) {
  const EvalProtocol& p = r.protocol;
  nlohmann::json j;
  j["name"] = p.name;
  j["gt_min_m"] = r.gt_min_m;
  j["gt_max_m"] = std::isfinite(r.gt_max_m) ? nlohmann::json(r.gt_max_m) : nlohmann::json();
  j["gt_range_source"] = r.gt_range_source;
  j["gt_bounds_inclusive"] = p.gt_bounds_inclusive;
  j["clip"] = p.clip;
  j["invalid_prediction"] = p.invalid_prediction;
  j["clamp_min_m"] = r.clamp_min_m;
  j["clamp_max_m"] = r.clamp_max_m;
  j["crop"] = p.crop;
  j["sq_rel"] = p.sq_rel;
  j["rmse_log"] = p.rmse_log;
  j["resize"] = p.resize;
  j["alignment"] = p.alignment;
  j["min_person_pixels"] = p.min_person_pixels;
  j["min_valid_pixels"] = p.min_valid_pixels;
  j["silog"] = "100 * sqrt(mean(e^2) - mean(e)^2), e = ln d - ln g";
  return j;
}

ResolvedProtocol ResolvedProtocolFromJson(const nlohmann::json& j, const std::string& source) {
  try {
    ResolvedProtocol r;
    EvalProtocol& p = r.protocol;
    p.name = j.at("name").get<std::string>();
    r.gt_min_m = JsonNumber(j, "gt_min_m", source);
    r.gt_max_m = JsonNumber(j, "gt_max_m", source);
    r.gt_range_source = j.at("gt_range_source").get<std::string>();
    p.gt_min_m = r.gt_min_m;
    p.gt_max_m = r.gt_max_m;
    p.gt_bounds_inclusive = j.at("gt_bounds_inclusive").get<bool>();
    p.clip = j.at("clip").get<std::string>();
    p.invalid_prediction = j.at("invalid_prediction").get<std::string>();
    r.clamp_min_m = JsonNumber(j, "clamp_min_m", source);
    r.clamp_max_m = JsonNumber(j, "clamp_max_m", source);
    p.crop = j.at("crop").get<std::string>();
    p.sq_rel = j.at("sq_rel").get<std::string>();
    // Written since issue 14; older records are ln.
    p.rmse_log = j.contains("rmse_log") ? j.at("rmse_log").get<std::string>() : "ln";
    p.resize = j.at("resize").get<std::string>();
    p.alignment = j.at("alignment").get<std::string>();
    p.min_person_pixels = j.at("min_person_pixels").get<int64_t>();
    p.min_valid_pixels = j.at("min_valid_pixels").get<int64_t>();
    p.Check();
    return r;
  } catch (const nlohmann::json::exception& e) {
    Fail(source, ": bad protocol record: ", e.what());
  }
}

std::string DescribeProtocol(const ResolvedProtocol& r) {
  const EvalProtocol& p = r.protocol;
  const char* lt = p.gt_bounds_inclusive ? " <= " : " < ";
  std::ostringstream out;
  out << "protocol " << p.name << ":\n";
  out << "  ground truth valid: " << Number(r.gt_min_m) << " m" << lt << "gt" << lt
      << Number(r.gt_max_m) << " m (from " << r.gt_range_source << ")\n";
  if (p.clip == "gt_range") {
    out << "  predictions clipped to [" << Number(r.gt_min_m) << ", " << Number(r.gt_max_m)
        << "] m after alignment\n";
  } else {
    out << "  predictions not clipped\n";
  }
  if (p.invalid_prediction == "clamp") {
    out << "  NaN / inf / <= 0 predictions: counted; NaN, <= 0, -inf set to "
        << Number(r.clamp_min_m) << " m, +inf to " << Number(r.clamp_max_m) << " m\n";
  } else if (p.invalid_prediction == "exclude") {
    out << "  NaN / inf / <= 0 predictions: counted and their pixels excluded\n";
  } else {
    out << "  NaN / inf / <= 0 predictions: an error\n";
  }
  out << "  crop: " << p.crop << "\n";
  out << "  Sq Rel: " << (p.sq_rel == "over_gt" ? "mean((d-g)^2 / g)" : "mean((d-g)^2 / g^2)")
      << "\n";
  out << "  RMSE log: "
      << (p.rmse_log == "ln"      ? "sqrt(mean((ln d - ln g)^2))"
          : p.rmse_log == "log10" ? "sqrt(mean((log10 d - log10 g)^2))"
                                  : "mean(|log10 d - log10 g|)")
      << "\n";
  out << "  resize: "
      << (p.resize == "none" ? "none (a prediction of another size is an error)"
                             : p.resize + " (of the raw prediction, before alignment)")
      << "\n";
  out << "  alignment: " << p.alignment
      << (p.alignment == "auto"
              ? " (metric_depth none, relative_depth median, relative_inverse_depth lsq_inverse)"
              : "")
      << ", fitted once per image over valid F+B pixels\n";
  out << "  regions: F = mask > 0 (image counted with >= " << p.min_person_pixels
      << " valid person pixels), B = mask == 0, F+B = all (>= " << p.min_valid_pixels
      << " valid pixels)\n";
  out << "  SILog = 100 * sqrt(mean(e^2) - mean(e)^2), e = ln d - ln g; RMSE and MAE in m, "
         "iMAE and iRMSE in 1/km\n";
  return out.str();
}

}  // namespace dnd
