// The scorer shared by pss evaluate and pss experiment: samples binned by time since the packet
// and distance since it, intervals over gaps (cluster-robust), paired comparisons, the pooled
// ratio; and the prediction of runs at the query rate.
#include "pss/predictor/evaluation.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

// two gaps: packet 0 with samples 0.5 s and 0.7 s after it, packet 1 with samples 0.2, 1.5 and
// 6.5 s after it; PSS's errors 1 3 | 5 7 4, the other predictor's 2 2 | 2 2 8
RunScore two_gaps() {
  RunScore r;
  r.gap = {0.5, 0.7, 0.2, 1.5, 6.5};
  r.travelled = {0.1, 0.2, 0.9, 9.0, 0.3};
  r.t = {0.5, 0.7, 1.2, 2.5, 7.5};
  r.gap_id = {0, 0, 1, 1, 1};
  r.error = {{1.0, 3.0, 5.0, 7.0, 4.0}, {2.0, 2.0, 2.0, 2.0, 8.0}};
  r.predictions.assign(2, std::vector<PredictedState>(5));
  return r;
}

TEST(ScoreRuns, BinsWithIntervalsOverGaps) {
  const EvaluationResult r = score_runs({two_gaps()}, {"pss", "other"});
  ASSERT_EQ(r.predictors.size(), 2u);
  const PredictorResult& pss = r.predictors[0];
  ASSERT_EQ(pss.by_gap.size(), 20u);
  ASSERT_EQ(pss.by_distance.size(), 16u);
  EXPECT_DOUBLE_EQ(pss.mean, 4.0);
  EXPECT_EQ(pss.samples, 5u);
  EXPECT_EQ(pss.gaps, 2u);
  // bin 0-1 s: 1 and 3 from gap 0, 5 from gap 1: mean 3 over 3 samples, 2 gaps; the
  // cluster-robust variance G/(G-1) sum((S_g - mean n_g)^2) / N^2 = 2 * ((4-6)^2 + (5-3)^2) / 9
  const Bin& first = pss.by_gap[0];
  EXPECT_EQ(first.samples, 3u);
  EXPECT_EQ(first.n, 2u);
  EXPECT_DOUBLE_EQ(first.mean, 3.0);
  EXPECT_NEAR(first.ci95, 1.96 * std::sqrt(16.0 / 9.0), 1e-12);
  // one gap: no interval
  EXPECT_EQ(pss.by_gap[1].n, 1u);
  EXPECT_EQ(pss.by_gap[1].ci95, 0.0);
  EXPECT_EQ(pss.by_gap[19].samples, 0u);  // empty bins are kept
  EXPECT_DOUBLE_EQ(pss.by_gap[19].from, 19.0);
  EXPECT_EQ(pss.by_distance[0].samples, 3u);  // 0.1, 0.2 and 0.3 m
  EXPECT_DOUBLE_EQ(pss.by_distance[15].to, 8.0);
  EXPECT_EQ(pss.by_distance[1].samples, 1u);  // 0.9 m; 9 m lies beyond the last bin
  EXPECT_DOUBLE_EQ(pss.from_6s, 4.0);
  EXPECT_DOUBLE_EQ(r.predictors[1].from_6s, 8.0);
}

TEST(ScoreRuns, TheSpreadsCalibrationHasAnIntervalOverGaps) {
  RunScore run = two_gaps();
  for (auto& predictions : run.predictions)
    for (PredictedState& p : predictions) p.spread = 2.0;  // within 2 spreads: errors up to 4
  const EvaluationResult r = score_runs({run}, {"pss", "other"});
  // bin 0-1 s: errors 1 3 (gap 0, both within) and 5 (gap 1, not): 2 of 3; per gap 2 of 2 and 0
  // of 1, so G/(G-1) sum((W_g - share n_g)^2) / N^2 = 2 * ((2 - 4/3)^2 + (0 - 2/3)^2) / 9
  const Bin& first = r.predictors[0].by_gap[0];
  ASSERT_TRUE(first.within_2_spread.has_value());
  EXPECT_NEAR(*first.within_2_spread, 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(first.within_2_spread_ci95, 1.96 * 4.0 / 9.0, 1e-12);
  // its Wilson interval with the sample size that half-width implies: n = share (1 - share) /
  // (half / 1.96)^2 = (2/9) / (16/81) = 9/8, centre (p + z^2/2n) / (1 + z^2/n), half-width
  // z / (1 + z^2/n) sqrt(p (1 - p) / n + z^2 / 4n^2)
  {
    const double z2 = 1.96 * 1.96, n = 9.0 / 8.0, p = 2.0 / 3.0, d = 1.0 + z2 / n;
    const double centre = (p + z2 / (2.0 * n)) / d;
    const double half = 1.96 / d * std::sqrt(p * (1.0 - p) / n + z2 / (4.0 * n * n));
    EXPECT_NEAR(first.within_2_spread_low, centre - half, 1e-12);
    EXPECT_NEAR(first.within_2_spread_high, centre + half, 1e-12);
    EXPECT_NEAR(first.within_2_spread_low, 0.1036, 1e-4);  // the same, by hand to 4 digits
    EXPECT_NEAR(first.within_2_spread_high, 0.9719, 1e-4);
  }
  // one more miss never makes the interval narrower: 20 gaps of 10 samples, all within, then
  // one sample of one gap not (the sample size is at most the gaps either way)
  {
    RunScore many;
    for (int g = 0; g < 20; ++g)
      for (int k = 0; k < 10; ++k) {
        many.gap.push_back(0.5);
        many.travelled.push_back(0.1);
        many.t.push_back(g + 0.05 * k);
        many.gap_id.push_back(static_cast<std::size_t>(g));
      }
    many.error.assign(1, std::vector<double>(many.gap.size(), 1.0));
    many.predictions.assign(1, std::vector<PredictedState>(many.gap.size()));
    for (PredictedState& p : many.predictions[0]) p.spread = 1.0;
    const Bin all = score_runs({many}, {"pss"}).predictors[0].by_gap[0];
    many.error[0][0] = 3.0;
    const Bin one_miss = score_runs({many}, {"pss"}).predictors[0].by_gap[0];
    EXPECT_DOUBLE_EQ(*all.within_2_spread, 1.0);
    EXPECT_NEAR(all.within_2_spread_low, 20.0 / (20.0 + 1.96 * 1.96), 1e-12);  // n = 20 gaps
    EXPECT_NEAR(*one_miss.within_2_spread, 0.995, 1e-12);
    EXPECT_LT(one_miss.within_2_spread_low, all.within_2_spread_low);
  }
  // bin 1-2 s: error 7 of gap 1 alone: none within, and one gap gives no interval
  const Bin& second = r.predictors[0].by_gap[1];
  EXPECT_DOUBLE_EQ(*second.within_2_spread, 0.0);
  EXPECT_EQ(second.within_2_spread_ci95, 0.0);
  // a share of 0 has no half-width: its gaps (one) are the sample size, the interval
  // [0, z^2 / (1 + z^2)] and not a point
  EXPECT_EQ(second.within_2_spread_low, 0.0);
  EXPECT_NEAR(second.within_2_spread_high, 1.96 * 1.96 / (1.0 + 1.96 * 1.96), 1e-12);
  // bin 6-7 s: error 4, just within; every sample within from one gap: [1 / (1 + z^2), 1]
  const Bin& seventh = r.predictors[0].by_gap[6];
  EXPECT_DOUBLE_EQ(*seventh.within_2_spread, 1.0);
  EXPECT_NEAR(seventh.within_2_spread_low, 1.0 / (1.0 + 1.96 * 1.96), 1e-12);
  EXPECT_NEAR(seventh.within_2_spread_high, 1.0, 1e-12);
  // no spread given: no calibration
  EXPECT_FALSE(score_runs({two_gaps()}, {"pss", "other"}).predictors[0].by_gap[0].within_2_spread);
}

TEST(ScoreRuns, ComparesPssWithEachOtherOnTheSameSamples) {
  const EvaluationResult r = score_runs({two_gaps()}, {"pss", "other"});
  ASSERT_EQ(r.comparisons.size(), 1u);
  const Comparison& c = r.comparisons[0];
  EXPECT_EQ(c.other, "other");
  // bin 0-1 s: differences -1 1 | 3, mean 1; the same cluster sums as above less 2 n_g
  EXPECT_DOUBLE_EQ(c.by_gap[0].mean, 1.0);
  EXPECT_NEAR(c.by_gap[0].ci95, 1.96 * std::sqrt(16.0 / 9.0), 1e-12);
  // from 6 s one gap: PSS 4 against 8, and a single gap gives no bootstrap interval
  EXPECT_DOUBLE_EQ(c.ratio_6s, 0.5);
  EXPECT_EQ(c.ratio_6s_lo, 0.0);
  // without PSS there is nothing to compare
  EXPECT_TRUE(score_runs({two_gaps()}, {"a", "b"}).comparisons.empty());
}

TEST(ScoreRuns, ThePooledRatioHasABootstrapIntervalThatHoldsIt) {
  // 30 gaps from 6 s on, PSS half of the other with noise
  RunScore run;
  Rng rng(3);
  for (std::size_t g = 0; g < 30; ++g) {
    for (int i = 0; i < 10; ++i) {
      run.gap.push_back(6.0 + 0.1 * i);
      run.travelled.push_back(0.0);
      run.t.push_back(10.0 * g + i);
      run.gap_id.push_back(g);
    }
  }
  run.error.resize(2);
  for (std::size_t i = 0; i < run.gap.size(); ++i) {
    const double other = 1.0 + rng.uniform();
    run.error[1].push_back(other);
    run.error[0].push_back(0.5 * other * (0.8 + 0.4 * rng.uniform()));
  }
  run.predictions.assign(2, std::vector<PredictedState>(run.gap.size()));
  const Comparison c = score_runs({run}, {"pss", "other"}, 7).comparisons[0];
  EXPECT_GT(c.ratio_6s, 0.45);
  EXPECT_LT(c.ratio_6s, 0.55);
  EXPECT_LT(c.ratio_6s_lo, c.ratio_6s);
  EXPECT_GT(c.ratio_6s_hi, c.ratio_6s);
  // seeded: the same interval again
  const Comparison again = score_runs({run}, {"pss", "other"}, 7).comparisons[0];
  EXPECT_EQ(again.ratio_6s_lo, c.ratio_6s_lo);
  EXPECT_EQ(again.ratio_6s_hi, c.ratio_6s_hi);
}

TEST(EvaluateRuns, PredictsAtTheRateFromTheFirstPacketThatArrived) {
  const auto world = test::box_room(12.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  // the robot drives along y = 2 at 0.5 m/s; packets at 1 s and 5 s, one older one after them
  EvaluationRun run;
  for (int i = 0; i <= 100; ++i)
    run.truth.push_back({0.1 * i, {1.0 + 0.05 * i, 2.0, 0.0}, 0.5, 0.0});
  for (double stamp : {1.0, 5.0, 3.0}) {
    SyncMessage m;
    m.stamp = stamp;
    m.pose = {1.0 + 0.5 * stamp, 2.0, 0.0};
    m.v = 0.5;
    run.syncs.push_back(m);
  }
  EvaluationParams p;
  p.predictors = {"extrapolation"};
  const EvaluationResult r = evaluate_runs(*world, planner, {run}, p);
  const RunScore& s = r.runs[0];
  ASSERT_EQ(s.t.size(), 91u);  // 1.0 .. 10.0 s at 10 Hz
  EXPECT_DOUBLE_EQ(s.t.front(), 1.0);
  // the stale packet (stamp 3 after 5) does not resynchronise: gaps grow from 5 s on
  EXPECT_NEAR(s.gap.back(), 5.0, 1e-9);
  EXPECT_EQ(s.gap_id.back(), 1u);
  EXPECT_NEAR(s.travelled.back(), 2.5, 1e-9);
  // the extrapolation of a straight drive is the truth (rounding of the truth's steps only)
  for (double e : s.error[0]) EXPECT_LT(e, 1e-9);
  EXPECT_THROW(evaluate_runs(*world, planner, {run}, {{"nonsense"}}), Error);
}

TEST(EvaluateRuns, TheOracleMovesAlongTheTrueRouteAtTheSyncsSpeed) {
  const auto world = test::box_room(12.0f, 6.0f);
  const ValueIterationPlanner planner(*world);
  // the robot drives east along y = 2 at 0.5 m/s for 5 s, then north along x = 3.5
  EvaluationRun run;
  for (int i = 0; i <= 100; ++i) {
    const double t = 0.1 * i, d = 0.5 * t;
    const Pose2 p = d <= 2.5 ? Pose2{1.0 + d, 2.0, 0.0} : Pose2{3.5, 2.0 + (d - 2.5), 1.5708};
    run.truth.push_back({t, p, 0.5, 0.0});
  }
  SyncMessage m;
  m.stamp = 0.0;
  m.pose = {1.0, 2.0, 0.0};
  m.v = 0.5;
  run.syncs.push_back(m);
  EvaluationParams p;
  p.predictors = {"oracle", "extrapolation"};
  const EvaluationResult r = evaluate_runs(*world, planner, {run}, p);
  const RunScore& s = r.runs[0];
  // round the corner with the truth (1e-9: the truth's steps interpolated), where the
  // extrapolation drives on east
  for (std::size_t i = 0; i < s.t.size(); ++i) EXPECT_LT(s.error[0][i], 1e-9) << s.t[i];
  EXPECT_GT(s.error[1].back(), 2.0);
  // at half the speed the sync says, half as far along the route
  run.syncs[0].v = 0.25;
  const RunScore slow = evaluate_runs(*world, planner, {run}, p).runs[0];
  EXPECT_NEAR(slow.predictions[0].back().pose.x, 3.5, 1e-9);  // 2.5 m on: the corner
  EXPECT_NEAR(slow.predictions[0].back().pose.y, 2.0, 1e-9);
}

TEST(TruthLog, InterpolatesBetweenSamples) {
  const std::vector<TruthSample> truth = {{0.0, {0.0, 0.0, 3.0}, 0.0, 0.0},
                                          {1.0, {1.0, 2.0, -3.0}, 1.0, 0.0}};
  const TruthSample mid = truth_at(truth, 0.5);
  EXPECT_DOUBLE_EQ(mid.pose.x, 0.5);
  EXPECT_DOUBLE_EQ(mid.pose.y, 1.0);
  EXPECT_NEAR(std::abs(mid.pose.theta), 3.14159, 1e-5);  // across the +-pi seam, the short way
  EXPECT_DOUBLE_EQ(truth_at(truth, 5.0).pose.x, 1.0);    // clamped
}

}  // namespace
}  // namespace pss
