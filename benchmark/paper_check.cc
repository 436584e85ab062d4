#include "benchmark/paper_check.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <sstream>

#include "util/error.h"

namespace dnd {

namespace {

const double kLn125 = std::log(1.25);
const double kLn10 = std::log(10.0);

// The share of pixels in each band between the delta thresholds (index 1..3; 0 is inside
// delta1), from the printed deltas at the top of their rounding (the weakest bounds), made
// monotone where the paper's values are not.
struct Bands {
  double f[4] = {0, 0, 0, 0};
};

Bands BandsOf(const PaperValue& d1, const PaperValue& d2, const PaperValue& d3) {
  const double p1 = std::min(1.0, d1.Upper());
  const double p2 = std::min(1.0, std::max(p1, d2.Upper()));
  const double p3 = std::min(1.0, std::max(p2, d3.Upper()));
  Bands b;
  b.f[0] = p1;
  b.f[1] = p2 - p1;
  b.f[2] = p3 - p2;
  b.f[3] = 1.0 - p3;
  return b;
}

// sum_k F_k w_k for per-band weights w_1..w_3.
double Weighted(const Bands& b, double w1, double w2, double w3) {
  return b.f[1] * w1 + b.f[2] * w2 + b.f[3] * w3;
}

// The smallest relative error |d - g| / g of a pixel in band k: 1 - 1.25^-k.
double MinRelativeError(int k) { return 1.0 - std::pow(1.25, -k); }

bool Printed(const PaperValue* v) { return v != nullptr && v->printed(); }

DefinitionTest Test(const char* metric, const std::string& definition, double bound,
                    const PaperValue& printed) {
  DefinitionTest t;
  t.metric = metric;
  t.definition = definition;
  t.bound = bound;
  t.printed_upper = printed.Upper();
  t.fits = bound <= t.printed_upper;
  return t;
}

std::string Fixed(double value, int decimals) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, value);
  return buffer;
}

}  // namespace

void PaperCheckOptions::Check() const {
  dnd::Check(gt_min_m > 0 && std::isfinite(gt_min_m), "--gt-range-m: the minimum must be > 0, got ",
             gt_min_m);
  dnd::Check(gt_max_m > gt_min_m && std::isfinite(gt_max_m),
             "--gt-range-m: the maximum must be finite and above the minimum, got ", gt_max_m);
}

std::string RowCheck::Label() const { return table + ", " + dataset + ", " + row + ", " + region; }

const std::vector<std::string>& PaperCheckDefinitions(const std::string& metric) {
  static const std::map<std::string, std::vector<std::string>> definitions = {
      {"rmse_log",
       {"ln, per-image mean", "ln, pooled", "log10, per-image mean", "log10, pooled",
        "abs_log10, per-image mean", "abs_log10, pooled"}},
      {"sq_rel", {"over_gt", "over_gt_squared"}},
      {"abs_rel", {"over_gt (delta bound)"}},
  };
  auto it = definitions.find(metric);
  if (it == definitions.end()) Fail("check-paper: unknown metric '", metric, "'");
  return it->second;
}

std::vector<DefinitionTest> CheckPaperRow(const PaperRow& row, const std::string& region,
                                          const PaperCheckOptions& options) {
  options.Check();
  std::vector<DefinitionTest> tests;
  const PaperValue* d1 = row.Find(region, "delta1");
  const PaperValue* d2 = row.Find(region, "delta2");
  const PaperValue* d3 = row.Find(region, "delta3");
  const bool have_deltas = Printed(d1) && Printed(d2) && Printed(d3);
  Bands bands;
  if (have_deltas) bands = BandsOf(*d1, *d2, *d3);
  const double e_sum = kLn125 * Weighted(bands, 1, 2, 3);             // mean |e| bound
  const double e_rms = kLn125 * std::sqrt(Weighted(bands, 1, 4, 9));  // pooled RMS
  const double r_sq = Weighted(bands, std::pow(MinRelativeError(1), 2),
                               std::pow(MinRelativeError(2), 2), std::pow(MinRelativeError(3), 2));
  const PaperValue* rmse_log = row.Find(region, "rmse_log");
  if (have_deltas && Printed(rmse_log)) {
    const std::vector<std::string>& names = PaperCheckDefinitions("rmse_log");
    const double bounds[6] = {e_sum,         e_rms,         e_sum / kLn10,
                              e_rms / kLn10, e_sum / kLn10, e_sum / kLn10};
    for (int i = 0; i < 6; ++i) tests.push_back(Test("rmse_log", names[i], bounds[i], *rmse_log));
  }
  const PaperValue* sq_rel = row.Find(region, "sq_rel");
  const PaperValue* abs_rel = row.Find(region, "abs_rel");
  const PaperValue* rmse = row.Find(region, "rmse_m");
  if (Printed(sq_rel) && (Printed(abs_rel) || have_deltas)) {
    const double a = Printed(abs_rel) ? abs_rel->Lower() : 0.0;
    const double e = Printed(rmse) ? rmse->Lower() : 0.0;
    const double lo = options.gt_min_m, hi = options.gt_max_m;
    const double over_gt =
        std::max({a * a * lo, e * e / hi, (a * a * lo * hi + e * e) / (lo + hi), lo * r_sq});
    const double over_gt_squared = std::max({a * a, e * e / (hi * hi), r_sq});
    tests.push_back(Test("sq_rel", "over_gt", over_gt, *sq_rel));
    tests.push_back(Test("sq_rel", "over_gt_squared", over_gt_squared, *sq_rel));
  }
  if (have_deltas && Printed(abs_rel)) {
    const double bound =
        Weighted(bands, MinRelativeError(1), MinRelativeError(2), MinRelativeError(3));
    tests.push_back(Test("abs_rel", PaperCheckDefinitions("abs_rel")[0], bound, *abs_rel));
  }
  return tests;
}

PaperCheckResult CheckPaperDefinitions(const std::vector<PaperTable>& tables,
                                       const PaperCheckOptions& options) {
  options.Check();
  PaperCheckResult result;
  result.options = options;
  result.tables = static_cast<int>(tables.size());
  for (const char* metric : {"rmse_log", "sq_rel", "abs_rel"}) {
    for (const std::string& definition : PaperCheckDefinitions(metric)) {
      DefinitionVerdict v;
      v.metric = metric;
      v.definition = definition;
      result.verdicts.push_back(v);
    }
  }
  for (const PaperTable& table : tables) {
    for (const PaperRow& row : table.rows) {
      for (const std::string& region : table.regions) {
        RowCheck check;
        check.table = table.table;
        check.dataset = table.dataset;
        check.row = row.Label();
        check.region = region;
        check.tests = CheckPaperRow(row, region, options);
        const PaperValue* d[3] = {row.Find(region, "delta1"), row.Find(region, "delta2"),
                                  row.Find(region, "delta3")};
        for (int k = 0; k + 1 < 3; ++k) {
          if (Printed(d[k]) && Printed(d[k + 1]) && d[k]->value > d[k + 1]->value) {
            check.inconsistency = "delta" + std::to_string(k + 1) + " " + d[k]->text + " > delta" +
                                  std::to_string(k + 2) + " " + d[k + 1]->text;
          }
        }
        for (const DefinitionTest& t : check.tests) {
          for (DefinitionVerdict& v : result.verdicts) {
            if (v.metric != t.metric || v.definition != t.definition) continue;
            ++v.tested;
            v.fit += t.fits ? 1 : 0;
            const double ratio = t.bound / t.printed_upper;
            if (v.tightest_row.empty() || ratio > v.tightest_bound / v.tightest_printed_upper) {
              v.tightest_row = check.Label();
              v.tightest_bound = t.bound;
              v.tightest_printed_upper = t.printed_upper;
            }
          }
        }
        if (!check.tests.empty() || !check.inconsistency.empty()) result.rows.push_back(check);
      }
    }
  }
  // Bisection on the ground-truth minimum: the over_gt bound grows with it.
  const auto over_gt_fits = [&](double gt_min_m) {
    PaperCheckOptions o = options;
    o.gt_min_m = gt_min_m;
    for (const PaperTable& table : tables) {
      for (const PaperRow& row : table.rows) {
        for (const std::string& region : table.regions) {
          for (const DefinitionTest& t : CheckPaperRow(row, region, o)) {
            if (t.definition == "over_gt" && !t.fits) return false;
          }
        }
      }
    }
    return true;
  };
  double fits = 0, fails = options.gt_max_m;
  if (over_gt_fits(fails * (1 - 1e-9))) {  // the minimum must stay below the maximum
    fits = fails;
  } else {
    while (fails - fits > 1e-3) {
      const double mid = 0.5 * (fits + fails);
      (over_gt_fits(mid) ? fits : fails) = mid;
    }
  }
  result.over_gt_max_gt_min_m = fits;
  return result;
}

std::vector<std::string> FittingDefinitions(const PaperCheckResult& result,
                                            const std::string& metric) {
  std::vector<std::string> out;
  for (const DefinitionVerdict& v : result.verdicts) {
    if (v.metric == metric && v.tested > 0 && v.fit == v.tested) out.push_back(v.definition);
  }
  return out;
}

std::string FormatPaperCheck(const PaperCheckResult& result, bool per_row) {
  std::ostringstream out;
  int tested_rows = 0;
  for (const RowCheck& row : result.rows) tested_rows += row.tests.empty() ? 0 : 1;
  out << "check-paper: " << result.tables << " tables, " << tested_rows
      << " row-regions with values to test.\n"
      << "Each bound follows from the row's printed deltas (top of their rounding) and Abs Rel "
         "and RMSE (bottom);\na definition fits a row when no bound exceeds the printed value "
         "(top of its rounding). Sq Rel over_gt\nassumes ground truth within ["
      << result.options.gt_min_m << ", " << result.options.gt_max_m << "] m.\n\n";
  const char* headings[3][2] = {
      {"rmse_log", "RMSE log"}, {"sq_rel", "Sq Rel"}, {"abs_rel", "Abs Rel (consistency)"}};
  for (const auto& heading : headings) {
    out << heading[1] << ":\n";
    for (const DefinitionVerdict& v : result.verdicts) {
      if (v.metric != heading[0]) continue;
      char line[512];
      std::snprintf(line, sizeof(line), "  %-27s fits %3d of %3d rows%s", v.definition.c_str(),
                    v.fit, v.tested, v.fit == v.tested && v.tested > 0 ? "  FITS" : "");
      out << line;
      if (!v.tightest_row.empty()) {
        out << "   (" << (v.fit == v.tested ? "closest" : "worst") << ": " << v.tightest_row
            << ": bound " << Fixed(v.tightest_bound, 4)
            << " vs printed <= " << Fixed(v.tightest_printed_upper, 4) << ")";
      }
      out << "\n";
    }
    if (std::string(heading[0]) == "sq_rel") {
      out << "  (over_gt fits every row only if the ground truth reaches down to "
          << Fixed(result.over_gt_max_gt_min_m, 3) << " m, with a maximum of "
          << result.options.gt_max_m << " m)\n";
    }
  }
  out << "\nDefinitions that fit every row:\n";
  for (const auto& heading : headings) {
    const std::vector<std::string> fit = FittingDefinitions(result, heading[0]);
    std::string names;
    for (const std::string& name : fit) names += (names.empty() ? "" : "; ") + name;
    out << "  " << heading[1] << ": " << (names.empty() ? "none" : names) << "\n";
  }
  bool any = false;
  for (const RowCheck& row : result.rows) {
    if (row.inconsistency.empty()) continue;
    if (!any) out << "\nPrinted values that contradict each other (typos in the paper?):\n";
    any = true;
    out << "  " << row.Label() << ": " << row.inconsistency << "\n";
  }
  if (per_row) {
    out << "\nPer row (bound <= printed top: fits):\n";
    for (const RowCheck& row : result.rows) {
      if (row.tests.empty()) continue;
      out << "  " << row.Label() << "\n";
      for (const DefinitionTest& t : row.tests) {
        out << "    " << t.metric << " " << t.definition << ": " << Fixed(t.bound, 4)
            << (t.fits ? " <= " : " >  ") << Fixed(t.printed_upper, 4)
            << (t.fits ? "" : "  does not fit") << "\n";
      }
    }
  }
  return out.str();
}

}  // namespace dnd
