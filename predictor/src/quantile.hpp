// Quantiles of samples, for what PSS learns from the sync stream (speed_profile.cpp) and for its
// spread's calibration (spread_calibration.cpp).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <utility>
#include <vector>

namespace pss {

// the p-quantile of `values` (nearest rank below), which must not be empty
inline double percentile(std::vector<double> values, double p) {
  const auto k = static_cast<std::size_t>(std::floor(p * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// the smallest of `values` (each with its weight, not all 0) below which, with itself, lies the
// share p of their weight
inline double weighted_quantile(std::vector<std::pair<double, double>> values, double p) {
  double total = 0.0;
  for (const auto& [value, w] : values) total += w;
  std::sort(values.begin(), values.end());
  double below = 0.0;
  for (const auto& [value, w] : values) {
    below += w;
    if (below >= p * total) return value;
  }
  return values.back().first;
}

}  // namespace pss
