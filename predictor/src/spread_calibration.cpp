#include "pss/predictor/spread_calibration.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "quantile.hpp"

namespace pss {

namespace {

// the factor on the raw spread stays within these (a raw spread near 0, a robot whose syncs never
// differ, would otherwise give any factor)
constexpr double kLeastScale = 1e-2, kMostScale = 1e3;

}  // namespace

SpreadCalibration::SpreadCalibration(const PssParams& params)
    : most_(params.calibration_pairs),
      coverage_(params.calibration_coverage),
      prior_(params.calibration_prior),
      width_(params.calibration_width),
      min_samples_(params.min_samples) {}

void SpreadCalibration::add(const std::vector<CalibrationPair>& pairs, double to) {
  pairs_.insert(pairs_.end(), pairs.begin(), pairs.end());
  while (pairs_.size() > most_) pairs_.pop_front();
  to_ = to;
  update_pooled_scale();
}

void SpreadCalibration::restore(std::deque<CalibrationPair> pairs, double to) {
  pairs_ = std::move(pairs);
  while (pairs_.size() > most_) pairs_.pop_front();
  to_ = to;
  update_pooled_scale();
}

double predictive_widening(double n, double p) {
  if (!(p > 0.0 && p < 1.0)) return 1.0;
  n = std::max(n, 1.0);
  const double known = -std::log1p(-p);  // -ln(1 - p)
  return std::sqrt(n * std::expm1(known / n) / known);
}

void SpreadCalibration::update_pooled_scale() {
  // all pairs alike: the factor that puts the coverage's share of the errors within 2 raw
  // spreads, widened for how few they are and drawn towards 1 (geometrically) while there are
  // fewer than the prior's
  pooled_ = 1.0;
  if (pairs_.empty()) return;
  std::vector<double> errors;
  for (const CalibrationPair& c : pairs_) errors.push_back(c.error);
  const double n = static_cast<double>(errors.size());
  const double k =
      std::clamp(0.5 * percentile(std::move(errors), coverage_) * predictive_widening(n, coverage_),
                 kLeastScale, kMostScale);
  pooled_ = std::exp(std::min(1.0, n / prior_) * std::log(k));
}

std::vector<SpreadCalibration::WeighedPair> SpreadCalibration::weigh(double h) const {
  // by how alike their gaps are to h (in ln(gap)); where all are far from h, the nearest count
  const double width = width_;
  const double ln_h = std::log(std::max(h, 1e-3));
  std::vector<WeighedPair> pairs;
  double least = std::numeric_limits<double>::infinity();
  for (const CalibrationPair& c : pairs_) {
    if (!(c.gap > 0.0)) continue;  // (a restored calibration is not checked)
    const double x = std::log(c.gap) - ln_h;
    pairs.push_back({x, std::pow(x / width, 2), c.error});  // the squared distance until all known
    least = std::min(least, pairs.back().w);
  }
  for (WeighedPair& q : pairs) q.w = std::exp(-0.5 * (q.w - least));
  return pairs;
}

double SpreadCalibration::factor_trend(double h) const {
  return trend_of(weigh(h));
}

double SpreadCalibration::trend_of(const std::vector<WeighedPair>& pairs) const {
  // the pairs shorter than h and those longer: of each, the weighted medians of the factor and
  // of ln(gap / h), and its effective number of pairs
  struct Side {
    std::vector<std::pair<double, double>> factors, xs;  // each with its weight
    double weight = 0.0, weight2 = 0.0;
  } shorter, longer;
  for (const WeighedPair& q : pairs) {
    if (q.x == 0.0) continue;
    Side& side = q.x < 0.0 ? shorter : longer;
    side.factors.emplace_back(q.factor, q.w);
    side.xs.emplace_back(q.x, q.w);
    side.weight += q.w;
    side.weight2 += q.w * q.w;
  }
  if (shorter.factors.size() < min_samples_ || longer.factors.size() < min_samples_) return 0.0;
  const double distance =
      weighted_quantile(std::move(longer.xs), 0.5) - weighted_quantile(std::move(shorter.xs), 0.5);
  const double a = weighted_quantile(std::move(shorter.factors), 0.5);
  const double b = weighted_quantile(std::move(longer.factors), 0.5);
  // only between two gaps a kernel's width apart or more (not within the jitter of one gap's
  // pairs), and where both sides' typical factor tells one
  if (!(distance >= width_) || !(a > 0.0) || !(b > 0.0)) return 0.0;
  // in full once the side with fewer (effective) pairs has the prior's; and within [-2, 2]: a
  // steeper one, between gaps a kernel's width apart or more, is the scatter of a handful of long
  // pairs (docs/decisions/ has what narrower and unbounded trends did on the real logs)
  const double n = std::min(shorter.weight * shorter.weight / shorter.weight2,
                            longer.weight * longer.weight / longer.weight2);
  return std::clamp(std::min(1.0, n / prior_) * std::log(b / a) / distance, -2.0, 2.0);
}

double SpreadCalibration::scale(double h) const {
  const std::vector<WeighedPair> pairs = weigh(h);
  if (pairs.empty()) return pooled_;
  // between the gaps of its pairs, each pair's factor carried to h along the trend between the
  // shorter and the longer pairs' typical factors: the quantile of a mix of two gaps' factors is
  // wider than the quantile at a gap between them where the two differ
  const double slope = trend_of(pairs);
  std::vector<std::pair<double, double>> weighted;  // factor, then its weight
  double sum = 0.0, sum2 = 0.0, longest = -std::numeric_limits<double>::infinity();  // ln(gap/h)
  for (const WeighedPair& q : pairs) {
    weighted.emplace_back(q.factor * std::exp(-slope * q.x), q.w);
    sum += q.w;
    sum2 += q.w * q.w;
    longest = std::max(longest, q.x);
  }
  const double q = weighted_quantile(std::move(weighted), coverage_);
  // those pairs' factor, widened for their effective number and, while that is small, drawn
  // towards the pooled one, or the raw spread's 1 where the pooled is narrower (the pooled
  // factor is mostly that of other gaps: a robot's errors grow faster than the raw spread from
  // one gap to the next as often as slower)
  const double n = sum * sum / sum2;
  const double k = std::clamp(0.5 * q * predictive_widening(n, coverage_), kLeastScale, kMostScale);
  const double a = std::min(1.0, n / prior_);
  const double scale = std::exp(a * std::log(k) + (1.0 - a) * std::log(std::max(pooled_, 1.0)));
  // longer after a sync than any pair was apart, errors may grow faster than the pairs showed:
  // no narrower than the raw spread there
  if (longest >= 0.0) return scale;
  const double b = std::exp(-0.5 * std::pow(longest / width_, 2));
  return std::exp(b * std::log(scale) + (1.0 - b) * std::log(std::max(scale, 1.0)));
}

}  // namespace pss
