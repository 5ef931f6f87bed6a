// The calibration of PSS's spread (pss_predictor.hpp): what the stream shows of the predictor's
// own errors scales the raw spread of its rollouts. On each sync, where the rollout from the
// previous one put the robot at this sync's stamp against where it is, over the raw spread there,
// is one pair; the last `calibration_pairs` of them are kept. The factor on the raw spread h
// seconds after a sync puts `calibration_coverage` of those errors within 2 spreads, the pairs
// about as far apart as h weighing most (a robot's errors do not grow alike at every gap), each
// pair's factor first carried to h along the trend from the shorter pairs' typical factor to the
// longer ones' where h lies between their gaps (factor_trend: a quantile of a mix of two gaps'
// factors is wider than the one between them); it is drawn towards all pairs' scale (but not
// below 1), and that towards 1, while there are fewer than `calibration_prior` pairs, and each is
// widened by how little its pairs tell of a new error (predictive_widening of their number: a
// sample quantile of a few errors covers a new one less often than its level, the largest of n
// only about n/(n+1) of the time); longer after a sync than any pair was apart, the spread is not
// narrowed below the raw one.
#pragma once

#include <cstddef>
#include <deque>
#include <limits>
#include <vector>

#include "pss/predictor/pss_params.hpp"

namespace pss {

// How much wider than an estimate from n samples of an error a bound must be to hold a new error
// as often, p: for 2-D Gaussian errors whose scale is estimated from the mean square of n of
// them, the ratio of a new one's square to that estimate is F(2, 2n)-distributed, whose
// p-quantile is n ((1 - p)^(-1/n) - 1) where the known scale's is -ln(1 - p); the widening is the
// square root of their ratio (at p = 0.94: 1.29 for 3 samples, 1.10 for 8, 1.01 for 72, 1 for
// many). The calibration applies it to sample quantiles, which scatter more than the mean square
// does: for Gaussian errors a widened 94% quantile of 3 samples covers a new error about 87% of
// the time (75% unwidened), of 8 about 92% (89%). n below 1 counts as 1; p outside (0, 1) gives 1.
double predictive_widening(double n, double p);

// One pair of consecutive syncs: their time apart and the rollout's error at the second over the
// raw spread there (the factor that just puts the error within 2 spreads).
struct CalibrationPair {
  double gap, error;
};

class SpreadCalibration {
 public:
  explicit SpreadCalibration(const PssParams& params);

  // the pairs up to (and covering) the sync stamped `to`, after those held (oldest first)
  void add(const std::vector<CalibrationPair>& pairs, double to);
  // the pairs held, replaced (a predictor rebuilt from the same stream)
  void restore(std::deque<CalibrationPair> pairs, double to);

  const std::deque<CalibrationPair>& pairs() const { return pairs_; }
  double covered_to() const { return to_; }  // the newest stamp the pairs cover

  // the factor on the raw spread h seconds after a sync
  double scale(double h) const;
  // d ln(factor) / d ln(gap) about h: of the pairs shorter and longer than h (weighted as
  // scale() weighs them), the logarithm of the ratio of their factors' weighted medians over the
  // distance of their ln(gap)s' weighted medians; 0 unless each side has min_samples pairs, those
  // medians are at least the kernel's width apart (not within the jitter of one gap) and both
  // factors' are above 0; drawn towards 0 while the side with fewer has fewer (effective) pairs
  // than the calibration's prior, and within [-2, 2]
  double factor_trend(double h) const;

 private:
  // the pairs as seen from h seconds after a sync: each its ln(gap / h), its weight (the nearest
  // pairs' 1) and its factor
  struct WeighedPair {
    double x, w, factor;
  };
  std::vector<WeighedPair> weigh(double h) const;
  double trend_of(const std::vector<WeighedPair>& pairs) const;
  void update_pooled_scale();

  std::size_t most_;  // pairs kept
  double coverage_, prior_, width_;
  std::size_t min_samples_;
  std::deque<CalibrationPair> pairs_;
  double to_ = -std::numeric_limits<double>::infinity();
  double pooled_ = 1.0;  // all pairs alike, shrunk towards 1
};

}  // namespace pss
