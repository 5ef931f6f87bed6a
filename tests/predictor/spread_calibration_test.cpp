// The spread's calibration (spread_calibration.hpp): bounds from few errors widened to cover new
// ones as often as asked, and the factor between two gaps following the trend of theirs.
#include "pss/predictor/spread_calibration.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <numbers>
#include <utility>
#include <vector>

#include "pss/predictor/rng.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

// The share of `trials` new 2-D Gaussian errors within the bound `bound` gives from the n errors
// before them (seeded).
double new_error_coverage(int n, int trials, std::uint64_t seed,
                          const std::function<double(std::vector<double>&)>& bound) {
  Rng rng(seed);
  int within = 0;
  std::vector<double> errors(static_cast<std::size_t>(n));
  for (int t = 0; t < trials; ++t) {
    for (double& e : errors) e = std::hypot(rng.normal(), rng.normal());
    within += std::hypot(rng.normal(), rng.normal()) <= bound(errors);
  }
  return static_cast<double>(within) / trials;
}

// The p-quantile of a Rayleigh distribution at the scale estimated from the errors' mean square,
// widened by `widen`.
double predictive_coverage(int n, double p, double widen, int trials) {
  return new_error_coverage(n, trials, 41, [&](std::vector<double>& errors) {
    double squares = 0.0;
    for (double e : errors) squares += e * e;
    return std::sqrt(squares / n * -std::log1p(-p)) * widen;
  });
}

TEST(PredictiveWidening, BoundsFromFewErrorsCoverNewOnesAsOftenAsAsked) {
  // 40000 trials: the share's standard error is 0.0012 at 0.94; 0.005 is four of them
  for (int n : {3, 8, 30}) {
    EXPECT_NEAR(predictive_coverage(n, 0.94, predictive_widening(n, 0.94), 40000), 0.94, 0.005)
        << n;
  }
  // unwidened, 3 errors' bound covers a new one 1 - (1 + 2 (-ln 0.06) / 6)^-3 = 86% of the time
  EXPECT_NEAR(predictive_coverage(3, 0.94, 1.0, 40000), 0.862, 0.006);
  EXPECT_NEAR(predictive_widening(3, 0.94), 1.287, 1e-3);
  EXPECT_NEAR(predictive_widening(1e6, 0.94), 1.0, 1e-5);
  EXPECT_DOUBLE_EQ(predictive_widening(0.2, 0.94), predictive_widening(1.0, 0.94));
  EXPECT_EQ(predictive_widening(3, 1.0), 1.0);  // no level to widen for
  EXPECT_EQ(predictive_widening(3, 0.0), 1.0);
}

// The same for the bound the calibration takes: the ceil(p n)-th smallest of the n errors.
double quantile_coverage(int n, double p, double widen, int trials) {
  return new_error_coverage(n, trials, 43, [&](std::vector<double>& errors) {
    std::sort(errors.begin(), errors.end());
    return errors[static_cast<std::size_t>(std::ceil(p * n)) - 1] * widen;
  });
}

TEST(PredictiveWidening, WidensASampleQuantileOfFewErrorsTowardsItsLevel) {
  // a sample quantile scatters more than the mean square: widened, it still falls short of 0.94
  // (0.006: three standard errors of 40000 seeded trials at 0.75, four at 0.92)
  EXPECT_NEAR(quantile_coverage(3, 0.94, 1.0, 40000), 0.75, 0.006);  // the largest of 3: 3/4
  EXPECT_NEAR(quantile_coverage(3, 0.94, predictive_widening(3, 0.94), 40000), 0.868, 0.006);
  EXPECT_NEAR(quantile_coverage(8, 0.94, 1.0, 40000), 0.889, 0.006);  // the largest of 8: 8/9
  EXPECT_NEAR(quantile_coverage(8, 0.94, predictive_widening(8, 0.94), 40000), 0.922, 0.006);
}

// a calibration (of the default parameters) that holds `pairs`, each its gap and factor
std::unique_ptr<SpreadCalibration> calibrated(const std::vector<std::pair<double, double>>& pairs) {
  auto c = std::make_unique<SpreadCalibration>(PssParams{});
  std::deque<CalibrationPair> held;
  for (const auto& [gap, factor] : pairs) held.push_back({gap, factor});
  c->restore(std::move(held), 0.0);
  return c;
}

TEST(SpreadCalibration, BetweenTwoGapsTheCalibrationFollowsTheTrendOfTheirFactors) {
  // 48 pairs 6 s apart whose factors run evenly from 0.5 to 1.5, and 48 pairs 12 s apart whose
  // factors are twice those
  std::vector<std::pair<double, double>> pairs;
  for (int i = 0; i < 48; ++i) {
    const double f = 0.5 + static_cast<double>(i) / 47.0;
    pairs.emplace_back(6.0, f);
    pairs.emplace_back(12.0, 2.0 * f);
  }
  const auto p = calibrated(pairs);
  const double middle = std::sqrt(6.0 * 12.0);
  // the factor doubles from 6 s to 12 s: d ln(factor) / d ln(gap) = ln 2 / ln 2 (both sides'
  // pairs weigh alike, so their weighted medians are the same rank of each; 1e-12: rounding)
  EXPECT_NEAR(p->factor_trend(middle), 1.0, 1e-12);
  // halfway in ln(gap) the factor is halfway between the two gaps' in ln (1%: the widening for
  // the effective number of pairs, 96 there against 50 at either gap, differs by 0.7%), where the
  // 94% quantile of their mix would be near the longer gap's (all the 6 s pairs and 43 of the
  // 48 12 s ones below it: 2.79 before halving and widening, against 2.06)
  const double between = std::sqrt(p->scale(6.0) * p->scale(12.0));
  EXPECT_NEAR(p->scale(middle), between, 0.01 * between);
  // no trend at or beyond the shortest and longest gaps
  for (const double h : {4.0, 6.0, 12.0, 20.0}) EXPECT_EQ(p->factor_trend(h), 0.0) << h;
  // nor between the jittered pairs of one gap, nor where the shorter pairs' typical factor is 0
  std::vector<std::pair<double, double>> jittered, exact;
  for (int i = 0; i < 48; ++i) {
    jittered.emplace_back(i % 2 ? 5.9 : 6.1, i % 2 ? 1.0 : 2.0);
    exact.emplace_back(i % 2 ? 6.0 : 12.0, i % 2 ? 0.0 : 1.0);
  }
  EXPECT_EQ(calibrated(jittered)->factor_trend(6.0), 0.0);
  EXPECT_EQ(calibrated(exact)->factor_trend(middle), 0.0);
  // four 12 s pairs: half the prior's 8, so half the trend
  std::vector<std::pair<double, double>> few(48, {6.0, 1.0});
  few.insert(few.end(), 4, {12.0, 2.0});
  EXPECT_NEAR(calibrated(few)->factor_trend(middle), 0.5, 1e-12);
  // a factor eight times as large at twice the gap (a trend of 3) is held to 2
  std::vector<std::pair<double, double>> steep(48, {6.0, 1.0});
  steep.insert(steep.end(), 48, {12.0, 8.0});
  EXPECT_EQ(calibrated(steep)->factor_trend(middle), 2.0);
}

TEST(SpreadCalibration, WhereFewPairsWereAsFarApartTheFactorIsDrawnTowardsTheRawSpreads) {
  // no error at 20 pairs 6 s apart nor at two 12 s apart
  SpreadCalibration c{PssParams{}};
  std::vector<CalibrationPair> pairs(20, {6.0, 0.0});
  pairs.insert(pairs.end(), 2, {12.0, 0.0});
  c.add(pairs, 250.0);
  EXPECT_EQ(c.covered_to(), 250.0);
  // 6 s after a sync, 20 pairs (more than the prior's 8) say so: the least factor (the widening
  // of 0 is 0)
  EXPECT_LT(c.scale(6.0), 0.011);
  // 12 s after, two pairs (and the 6 s pairs, weighing exp(-0.5 (ln 2 / 0.25)^2) = 0.02 each)
  // count for about a third of the prior: the rest is the raw spread's 1, not the 6 s pairs' 0.01
  EXPECT_GT(c.scale(12.0), 0.1);
  // longer after a sync than any pair was apart, no narrower than the raw spread far beyond them
  EXPECT_GT(c.scale(60.0),
            0.99);  // (the weight of the pairs' scale there: exp(-0.5 (ln 5/0.25)^2))
}

TEST(SpreadCalibration, KeepsTheMostRecentPairsAndWithoutPairsIsTheRawSpread) {
  PssParams params;
  params.calibration_pairs = 4;
  SpreadCalibration c{params};
  EXPECT_EQ(c.scale(6.0), 1.0);  // nothing learned: the raw spread
  c.add({{6.0, 1.0}, {6.0, 2.0}, {6.0, 3.0}}, 18.0);
  c.add({{6.0, 4.0}, {6.0, 5.0}}, 30.0);
  ASSERT_EQ(c.pairs().size(), 4u);
  EXPECT_EQ(c.pairs().front().error, 2.0);  // the oldest went
  EXPECT_EQ(c.pairs().back().error, 5.0);
}

}  // namespace
}  // namespace pss
