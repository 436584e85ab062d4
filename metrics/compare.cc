#include "metrics/compare.h"

#include <cmath>
#include <cstdio>
#include <map>
#include <set>
#include <sstream>

#include "util/error.h"
#include "util/string_util.h"

namespace dnd {

namespace {

std::set<std::string> IdsInRegion(const EvaluationResult& result, int region) {
  std::set<std::string> ids;
  for (const ImageResult& image : result.images) {
    if (image.in_average[region]) ids.insert(image.frame_id);
  }
  return ids;
}

std::string FirstDifferences(const std::set<std::string>& a, const std::set<std::string>& b) {
  std::vector<std::string> only_a, only_b;
  for (const std::string& id : a) {
    if (!b.count(id)) only_a.push_back(id);
  }
  for (const std::string& id : b) {
    if (!a.count(id)) only_b.push_back(id);
  }
  auto head = [](const std::vector<std::string>& ids) {
    std::vector<std::string> shown(ids.begin(), ids.begin() + std::min<size_t>(5, ids.size()));
    return Join(shown, ", ") + (ids.size() > 5 ? ", ..." : "");
  };
  return StrCat(only_a.size(), " only in A (", head(only_a), "), ", only_b.size(), " only in B (",
                head(only_b), ")");
}

}  // namespace

Comparison CompareResults(const EvaluationResult& a, const EvaluationResult& b,
                          const BootstrapOptions& bootstrap) {
  const nlohmann::json pa = ResolvedProtocolToJson(a.protocol);
  const nlohmann::json pb = ResolvedProtocolToJson(b.protocol);
  if (pa != pb) {
    std::string fields;
    for (const auto& [key, value] : pa.items()) {
      if (!pb.contains(key) || pb.at(key) != value) {
        fields += StrCat(" ", key, " (", value.dump(), " vs ",
                         pb.contains(key) ? pb.at(key).dump() : "absent", ")");
      }
    }
    Fail("refusing to compare results made with different protocols:", fields);
  }
  if (a.split_hash != b.split_hash) {
    Fail("refusing to compare results of different splits (", a.split_path, " hash ",
         a.split_hash.substr(0, 12), " vs ", b.split_path, " hash ", b.split_hash.substr(0, 12),
         ")");
  }
  Comparison c;
  c.method_a = a.method;
  c.method_b = b.method;
  c.bootstrap = bootstrap;
  std::map<std::string, const ImageResult*> by_id_b;
  for (const ImageResult& image : b.images) by_id_b[image.frame_id] = &image;
  std::set<std::string> all_a, all_b;
  for (const ImageResult& image : a.images) all_a.insert(image.frame_id);
  for (const auto& [id, image] : by_id_b) all_b.insert(id);
  if (all_a != all_b) {
    Fail("refusing to compare results on different image sets: ", FirstDifferences(all_a, all_b));
  }
  const std::vector<MetricField>& fields = MetricFields();
  for (int r = 0; r < kNumRegions; ++r) {
    const std::set<std::string> ids_a = IdsInRegion(a, r), ids_b = IdsInRegion(b, r);
    if (ids_a != ids_b) {
      Fail("refusing to compare: region ", RegionName(r),
           " averages different images: ", FirstDifferences(ids_a, ids_b));
    }
    std::vector<std::vector<double>> diffs(fields.size());
    std::vector<std::vector<double>> va(fields.size()), vb(fields.size());
    for (const ImageResult& image : a.images) {  // pairs in A's (split) order, by id
      if (!image.in_average[r]) continue;
      const ImageResult& other = *by_id_b.at(image.frame_id);
      for (size_t f = 0; f < fields.size(); ++f) {
        const double x = image.metrics[r].*fields[f].member;
        const double y = other.metrics[r].*fields[f].member;
        va[f].push_back(x);
        vb[f].push_back(y);
        diffs[f].push_back(y - x);
      }
    }
    c.num_images[r] = static_cast<int64_t>(ids_a.size());
    const auto intervals = BootstrapMeanIntervals(diffs, bootstrap);
    for (size_t f = 0; f < fields.size(); ++f) {
      MetricDifference d;
      d.metric = fields[f].name;
      d.mean_a = MeanIgnoringNaN(va[f]);
      d.mean_b = MeanIgnoringNaN(vb[f]);
      d.difference = MeanIgnoringNaN(diffs[f]);
      d.ci_low = intervals[f].first;
      d.ci_high = intervals[f].second;
      d.significant = d.ci_low > 0 || d.ci_high < 0;
      d.b_better = fields[f].higher_is_better ? d.difference > 0 : d.difference < 0;
      c.differences[r].push_back(d);
    }
  }
  return c;
}

std::string FormatComparison(const Comparison& c) {
  std::ostringstream out;
  out << "A = " << c.method_a << ", B = " << c.method_b << "; difference B - A over paired "
      << "images with a " << c.bootstrap.confidence * 100 << " % paired bootstrap interval ("
      << c.bootstrap.samples << " resamples, seed " << c.bootstrap.seed << ")\n";
  char line[256];
  for (int r = 0; r < kNumRegions; ++r) {
    out << "\nregion " << RegionName(r) << " (" << c.num_images[r] << " images)\n";
    std::snprintf(line, sizeof(line), "  %-14s %12s %12s %12s  %-27s %s\n", "metric", "A", "B",
                  "B - A", "95 % interval", "");
    out << line;
    for (const MetricDifference& d : c.differences[r]) {
      char interval[64];
      std::snprintf(interval, sizeof(interval), "[%.5g, %.5g]", d.ci_low, d.ci_high);
      std::snprintf(line, sizeof(line), "  %-14s %12.5g %12.5g %+12.5g  %-27s %s\n",
                    d.metric.c_str(), d.mean_a, d.mean_b, d.difference, interval,
                    d.significant ? (d.b_better ? "B better" : "A better") : "n.s.");
      out << line;
    }
  }
  return out.str();
}

nlohmann::json ComparisonToJson(const Comparison& c) {
  auto number = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json j;
  j["schema"] = "dnd.compare_result";
  j["method_a"] = c.method_a;
  j["method_b"] = c.method_b;
  j["bootstrap"] = {{"samples", c.bootstrap.samples},
                    {"seed", c.bootstrap.seed},
                    {"confidence", c.bootstrap.confidence}};
  nlohmann::json regions = nlohmann::json::object();
  for (int r = 0; r < kNumRegions; ++r) {
    nlohmann::json rj;
    rj["num_images"] = c.num_images[r];
    nlohmann::json metrics = nlohmann::json::object();
    for (const MetricDifference& d : c.differences[r]) {
      metrics[d.metric] = {{"mean_a", number(d.mean_a)},
                           {"mean_b", number(d.mean_b)},
                           {"difference", number(d.difference)},
                           {"ci_low", number(d.ci_low)},
                           {"ci_high", number(d.ci_high)},
                           {"significant", d.significant},
                           {"b_better", d.b_better}};
    }
    rj["metrics"] = metrics;
    regions[RegionName(r)] = rj;
  }
  j["regions"] = regions;
  return j;
}

}  // namespace dnd
