#include "metrics/bootstrap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

namespace dnd {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// Linear-interpolated quantile of sorted values.
double Quantile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return kNaN;
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(sorted.size() - 1, lo + 1);
  const double frac = pos - static_cast<double>(lo);
  return sorted[lo] * (1.0 - frac) + sorted[hi] * frac;
}

}  // namespace

double MeanIgnoringNaN(const std::vector<double>& values) {
  double sum = 0;
  int64_t n = 0;
  for (double v : values) {
    if (std::isnan(v)) continue;
    sum += v;
    ++n;
  }
  return n > 0 ? sum / static_cast<double>(n) : kNaN;
}

std::vector<std::pair<double, double>> BootstrapMeanIntervals(
    const std::vector<std::vector<double>>& values, const BootstrapOptions& options) {
  std::vector<std::pair<double, double>> out(values.size(), {kNaN, kNaN});
  if (values.empty() || options.samples <= 0) return out;
  const size_t n = values[0].size();
  if (n == 0) return out;
  std::mt19937_64 rng(options.seed);
  std::vector<std::vector<double>> means(values.size());
  for (auto& m : means) m.reserve(options.samples);
  std::vector<size_t> index(n);
  std::vector<double> sum(values.size());
  std::vector<int64_t> count(values.size());
  for (int s = 0; s < options.samples; ++s) {
    for (size_t i = 0; i < n; ++i) {
      index[i] = static_cast<size_t>((static_cast<unsigned __int128>(rng()) * n) >> 64);
    }
    for (size_t r = 0; r < values.size(); ++r) {
      double total = 0;
      int64_t k = 0;
      for (size_t i : index) {
        const double v = values[r][i];
        if (std::isnan(v)) continue;
        total += v;
        ++k;
      }
      if (k > 0) means[r].push_back(total / static_cast<double>(k));
    }
  }
  const double alpha = (1.0 - options.confidence) / 2.0;
  for (size_t r = 0; r < values.size(); ++r) {
    std::sort(means[r].begin(), means[r].end());
    out[r] = {Quantile(means[r], alpha), Quantile(means[r], 1.0 - alpha)};
  }
  return out;
}

}  // namespace dnd
