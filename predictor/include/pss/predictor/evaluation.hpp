// Scoring predictors against a robot's true path, as the paper's section 4 does (Figures 9 and
// 10): each predictor is asked where the robot is at a fixed rate, from the packets that have
// arrived by then, and its displacement from the truth is averaged by the time since the last
// packet (1 s bins to 20 s) and by the distance driven since it (0.5 m bins to 8 m).
//
// Honest intervals: the samples within one gap between packets are strongly correlated (an error
// grows smoothly through the gap), so a bin's 95% half-width is computed over gaps, not samples
// — the cluster-robust standard error of the bin's sample mean with the gap as the cluster, n
// being the gaps that contribute. The comparison of PSS with each other predictor pairs them on
// the same samples (the difference per sample, its interval again over gaps), and the pooled
// ratio from 6 s has a bootstrap interval over gaps (seeded: deterministic). The spread's
// calibration (the share of samples within 2 spreads of the truth) has its interval over gaps too:
// a bin with few gaps says little about it.
//
// `pss evaluate` (any runs: a real robot's log imported, or the reference robot's) and
// `pss experiment` (the reference robot's runs, then this) share it.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pss/predictor/predictor.hpp"
#include "pss/predictor/reference_robot.hpp"

namespace pss {

class World;
class ValueIterationPlanner;

struct EvaluationRun {
  std::vector<TruthSample> truth;  // in time order
  std::vector<SyncMessage> syncs;  // the packets that arrived, in arrival order
};

struct EvaluationParams {
  std::vector<std::string> predictors = {"pss", "extrapolation"};
  double rate = 10.0;      // Hz of the queries
  int threads = 0;         // runs in parallel; 0: every core
  bool spread = false;     // ask the predictors for their uncertainty (those that have one)
  std::uint64_t seed = 1;  // of the bootstrap
};

struct Bin {
  double from = 0.0;
  double to = 0.0;
  double mean = 0.0;                      // over the samples of the bin
  double ci95 = 0.0;                      // half-width, 1.96 cluster-robust standard errors (gaps)
  std::size_t n = 0;                      // gaps that contribute
  std::size_t samples = 0;                // query samples
  std::optional<double> within_2_spread;  // calibration: share of samples within 2 spreads,
  double within_2_spread_ci95 = 0.0;      // and its half-width over gaps as for the mean,
  // and its 95% interval: Wilson's score interval for the share with the sample size the
  // half-width implies (the samples of a gap being alike shrink it towards the gaps), at most
  // the gaps; where the half-width is 0 (every sample within or none, a single gap, gaps all
  // alike) the gaps are the sample size
  double within_2_spread_low = 0.0;
  double within_2_spread_high = 0.0;
};

struct PredictorResult {
  std::string name;
  double mean = 0.0;  // over every sample
  std::size_t samples = 0;
  std::size_t gaps = 0;
  std::vector<Bin> by_gap;       // [k, k+1) s, k = 0..19
  std::vector<Bin> by_distance;  // [0.5k, 0.5(k+1)) m, k = 0..15
  double from_6s = 0.0;          // mean over the samples 6 to 20 s after their packet
};

// PSS against another predictor on the same samples: the mean difference (PSS minus other;
// negative: PSS better) per gap bin, and the ratio of their means from 6 s.
struct Comparison {
  std::string other;
  std::vector<Bin> by_gap;
  double ratio_6s = 0.0;
  double ratio_6s_lo = 0.0, ratio_6s_hi = 0.0;  // 95% bootstrap interval over gaps
};

// One run's predictions and errors, per query sample.
struct RunScore {
  std::vector<double> t, gap, travelled;
  std::vector<std::size_t> gap_id;  // which packet the sample is predicted from (run-wide)
  std::vector<std::vector<PredictedState>> predictions;  // per predictor
  std::vector<std::vector<double>> error;                // per predictor, metres
};

struct EvaluationResult {
  std::vector<PredictorResult> predictors;
  std::vector<Comparison> comparisons;  // PSS against each other predictor, when PSS is scored
  std::vector<RunScore> runs;
};

// Predicts every run at `rate` Hz from its first packet to the end of its truth and scores it.
// Runs in parallel, deterministic whatever the thread count; `progress(done, total)` is called
// after each run (serialised). Throws pss::Error for an unknown predictor or a bad rate.
EvaluationResult evaluate_runs(const World& world, const ValueIterationPlanner& planner,
                               const std::vector<EvaluationRun>& runs,
                               const EvaluationParams& params,
                               const std::function<void(int, int)>& progress = {});

// The scoring alone (for re-scoring and tests): bins, comparisons and intervals from the runs'
// samples. `names` gives the predictors' order in RunScore.
EvaluationResult score_runs(std::vector<RunScore> runs, const std::vector<std::string>& names,
                            std::uint64_t seed = 1);

// The truth at t, interpolated between its samples (clamped to its ends).
TruthSample truth_at(const std::vector<TruthSample>& truth, double t);

// A truth log: lines {"t","x","y","theta"[,"v","omega"],..} in strictly increasing t, blank
// lines skipped. Throws pss::Error "FILE:LINE: what" on a bad line, and for an empty log.
std::vector<TruthSample> read_truth_log(const std::filesystem::path& path);

}  // namespace pss
