#include "pss/predictor/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <tuple>

#include "pss/predictor/rng.hpp"
#include "run_pool.hpp"

namespace pss {

namespace {

constexpr int kGapBins = 20;
constexpr double kGapBin = 1.0;
constexpr int kDistanceBins = 16;
constexpr double kDistanceBin = 0.5;
constexpr double kPooledFrom = 6.0;  // s: the pooled comparison covers gaps from here to 20 s
constexpr int kBootstrap = 2000;     // resamples of the pooled ratio's interval
constexpr double kSnap = 1e-3;       // s: a query this close to a truth sample is at it
constexpr double kZ95 = 1.96;        // the normal quantile of two-sided 95% intervals

// The samples of one bin grouped by gap: the sum and count per gap, in the order gaps come
// (the samples of one gap are contiguous within a bin: time and distance only grow in a gap).
struct ClusterSums {
  std::vector<double> sum;
  std::vector<std::size_t> count;
  std::vector<std::size_t> within;  // samples within 2 spreads
  std::size_t last = static_cast<std::size_t>(-1);

  void add(std::size_t cluster, double x) {
    if (cluster != last || sum.empty()) {
      sum.push_back(0.0);
      count.push_back(0);
      within.push_back(0);
      last = cluster;
    }
    sum.back() += x;
    ++count.back();
  }

  // the sample mean with its cluster-robust 95% half-width
  Bin bin(double from, double to) const {
    Bin b;
    b.from = from;
    b.to = to;
    b.n = sum.size();
    for (std::size_t c : count) b.samples += c;
    if (b.samples == 0) return b;
    double total = 0.0;
    for (double s : sum) total += s;
    b.mean = total / static_cast<double>(b.samples);
    b.ci95 = kZ95 * std::sqrt(variance(sum, b.mean, b.samples));
    return b;
  }

  // the calibration: the share of the samples within 2 spreads, with its half-width over gaps
  // as for the mean, and its Wilson interval
  void fill_within_share(Bin& b) const {
    std::size_t total = 0;
    for (std::size_t w : within) total += w;
    const double share = static_cast<double>(total) / static_cast<double>(b.samples);
    const double var = variance(within, share, b.samples);
    b.within_2_spread = share;
    b.within_2_spread_ci95 = kZ95 * std::sqrt(var);
    std::tie(b.within_2_spread_low, b.within_2_spread_high) = share_interval(share, var);
  }

  // The cluster-robust variance of the mean `mean` of `samples` samples whose sums per gap are
  // `sums`: G/(G-1) sum_g (S_g - mean n_g)^2 / N^2; none from a single gap.
  template <typename Sum>
  double variance(const std::vector<Sum>& sums, double mean, std::size_t samples) const {
    if (sums.size() < 2) return 0.0;
    double r2 = 0.0;
    for (std::size_t g = 0; g < sums.size(); ++g) {
      const double r = static_cast<double>(sums[g]) - mean * static_cast<double>(count[g]);
      r2 += r * r;
    }
    const double n = static_cast<double>(sums.size());
    return n / (n - 1.0) * r2 / (static_cast<double>(samples) * samples);
  }

  // Wilson's 95% score interval for a share whose cluster-robust variance is `var`: the
  // effective sample size is the one a binomial share with that variance would have, at most
  // the gaps (each gap counted once at most: otherwise a share of 0.99 could get a narrower
  // interval than one of 1, which has no variance to tell it and counts each gap once, as does
  // a bin whose gaps all have the same share or a single gap)
  std::pair<double, double> share_interval(double share, double var) const {
    const double most = static_cast<double>(std::max<std::size_t>(sum.size(), 1));
    const double n = var > 0.0 ? std::clamp(share * (1.0 - share) / var, 1.0, most) : most;
    const double z2 = kZ95 * kZ95, denominator = 1.0 + z2 / n;
    const double centre = (share + z2 / (2.0 * n)) / denominator;
    const double width =
        kZ95 / denominator * std::sqrt(share * (1.0 - share) / n + z2 / (4.0 * n * n));
    return {std::max(0.0, centre - width), std::min(1.0, centre + width)};
  }
};

int gap_bin(double gap) {
  const int g = static_cast<int>(std::floor(gap / kGapBin));
  return g >= 0 && g < kGapBins ? g : -1;
}
int distance_bin(double d) {
  const int k = static_cast<int>(std::floor(d / kDistanceBin));
  return k >= 0 && k < kDistanceBins ? k : -1;
}

// the metres driven up to each truth sample
std::vector<double> odometer(const std::vector<TruthSample>& truth) {
  std::vector<double> out(truth.size(), 0.0);
  for (std::size_t i = 1; i < truth.size(); ++i)
    out[i] = out[i - 1] + std::hypot(truth[i].pose.x - truth[i - 1].pose.x,
                                     truth[i].pose.y - truth[i - 1].pose.y);
  return out;
}

// linear interpolation of a per-sample quantity at t
double interpolate(const std::vector<TruthSample>& truth, const std::vector<double>& value,
                   double t) {
  if (t <= truth.front().t) return value.front();
  if (t >= truth.back().t) return value.back();
  const auto hi = std::upper_bound(truth.begin(), truth.end(), t,
                                   [](double v, const TruthSample& s) { return v < s.t; });
  const std::size_t j = static_cast<std::size_t>(hi - truth.begin());
  const double span = truth[j].t - truth[j - 1].t;
  const double f = span > 0.0 ? (t - truth[j - 1].t) / span : 1.0;
  return value[j - 1] + f * (value[j] - value[j - 1]);
}

// The reference only an evaluation can have (DESIGN.md): the robot moved along its true route at
// the newest sync's |v| — the route known exactly, the speed as the sync tells it.
class OraclePredictor : public Predictor {
 public:
  OraclePredictor(const std::vector<TruthSample>& truth, const std::vector<double>& driven)
      : truth_(truth), driven_(driven) {}
  std::string_view name() const override { return "oracle"; }
  void sync(const SyncMessage& m) override {
    sync_ = m;
    from_ = interpolate(truth_, driven_, m.stamp);
  }
  PredictedState predict(double t) override {
    PredictedState s;
    s.t = t;
    s.since_sync = t - sync_->stamp;
    const double speed = std::abs(sync_->v);
    const double at = from_ + speed * std::max(0.0, s.since_sync);
    // the truth sample at that odometer reading, interpolated (the odometer only grows)
    const auto hi = std::lower_bound(driven_.begin(), driven_.end(), at);
    const std::size_t j =
        std::min<std::size_t>(static_cast<std::size_t>(hi - driven_.begin()), truth_.size() - 1);
    const TruthSample& b = truth_[j];
    const TruthSample& a = truth_[j > 0 ? j - 1 : 0];
    const double span = driven_[j] - driven_[j > 0 ? j - 1 : 0];
    const double f = span > 0.0 ? std::clamp((at - driven_[j - 1]) / span, 0.0, 1.0) : 1.0;
    s.pose = {a.pose.x + f * (b.pose.x - a.pose.x), a.pose.y + f * (b.pose.y - a.pose.y),
              b.pose.theta};
    if (s.since_sync <= 0.0) s.pose = sync_->pose;
    s.v = sync_->v;
    return s;
  }

 private:
  const std::vector<TruthSample>& truth_;
  const std::vector<double>& driven_;
  double from_ = 0.0;  // the odometer at the sync's stamp
};

std::unique_ptr<Predictor> make_scored_predictor(const std::string& name, const World& world,
                                                 const ValueIterationPlanner& planner,
                                                 const std::vector<TruthSample>& truth,
                                                 const std::vector<double>& driven) {
  if (name == "oracle") return std::make_unique<OraclePredictor>(truth, driven);
  return make_predictor(name, world, planner);
}

RunScore predict_run(const World& world, const ValueIterationPlanner& planner,
                     const EvaluationRun& run, const EvaluationParams& params) {
  RunScore score;
  score.predictions.resize(params.predictors.size());
  score.error.resize(params.predictors.size());
  if (run.truth.empty() || run.syncs.empty()) return score;
  const std::vector<double> driven = odometer(run.truth);
  std::vector<std::unique_ptr<Predictor>> predictors;
  for (const auto& name : params.predictors) {
    predictors.push_back(make_scored_predictor(name, world, planner, run.truth, driven));
    predictors.back()->enable_spread(params.spread);
  }

  // queries at the rate from the truth's start, from the first packet on
  const double t0 = run.truth.front().t, t1 = run.truth.back().t;
  const auto queries = static_cast<std::size_t>(std::floor((t1 - t0) * params.rate + 1e-6)) + 1;
  std::size_t next = 0;  // the next packet to arrive
  std::optional<double> newest;
  std::size_t gap_id = 0;
  double driven_at_sync = 0.0;
  std::size_t near = 0;  // the truth sample at or after the last query
  for (std::size_t q = 0; q < queries; ++q) {
    // the grid time, or the truth's own sample time when one is within a millisecond of it
    double t = t0 + static_cast<double>(q) / params.rate;
    while (near + 1 < run.truth.size() && run.truth[near].t < t - kSnap) ++near;
    if (std::abs(run.truth[near].t - t) <= kSnap) t = run.truth[near].t;
    // the packets that have arrived by t; only a newer one resynchronises (state-less sync)
    while (next < run.syncs.size() && run.syncs[next].stamp <= t) {
      const SyncMessage& m = run.syncs[next++];
      if (newest && m.stamp <= *newest) continue;
      for (auto& p : predictors) p->sync(m);
      newest = m.stamp;
      gap_id = next - 1;
      driven_at_sync = interpolate(run.truth, driven, m.stamp);
    }
    if (!newest) continue;
    const TruthSample truth = truth_at(run.truth, t);
    score.t.push_back(t);
    score.gap.push_back(t - *newest);
    score.travelled.push_back(interpolate(run.truth, driven, t) - driven_at_sync);
    score.gap_id.push_back(gap_id);
    for (std::size_t p = 0; p < predictors.size(); ++p) {
      const PredictedState s = predictors[p]->predict(t);
      score.predictions[p].push_back(s);
      score.error[p].push_back(std::hypot(s.pose.x - truth.pose.x, s.pose.y - truth.pose.y));
    }
  }
  return score;
}

}  // namespace

namespace {

// a finite number of a truth line: required, or 0 when optional and absent
double truth_number(const nlohmann::json& line, const char* key, const std::string& where,
                    bool required = true) {
  const auto it = line.find(key);
  if (it == line.end()) {
    if (!required) return 0.0;
    throw Error(where + ": no \"" + key + "\"");
  }
  if (!it->is_number()) throw Error(where + ": \"" + key + "\" is not a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) throw Error(where + ": \"" + key + "\" is not finite");
  return v;
}

}  // namespace

std::vector<TruthSample> read_truth_log(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot open the truth log");
  std::vector<TruthSample> truth;
  std::string text;
  for (std::size_t number = 1; std::getline(in, text); ++number) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = path.string() + ":" + std::to_string(number);
    const auto line = nlohmann::json::parse(text, nullptr, false);
    if (line.is_discarded()) throw Error(where + ": not valid JSON");
    if (!line.is_object()) throw Error(where + ": not a JSON object");
    TruthSample s{truth_number(line, "t", where),
                  {truth_number(line, "x", where), truth_number(line, "y", where),
                   truth_number(line, "theta", where)},
                  truth_number(line, "v", where, false),
                  truth_number(line, "omega", where, false)};
    if (!truth.empty() && !(s.t > truth.back().t))
      throw Error(where + ": t " + std::to_string(s.t) + " is not after the line before");
    truth.push_back(s);
  }
  if (truth.empty()) throw Error(path.string() + ": no truth samples");
  return truth;
}

TruthSample truth_at(const std::vector<TruthSample>& truth, double t) {
  if (t <= truth.front().t) return truth.front();
  if (t >= truth.back().t) return truth.back();
  const auto hi = std::upper_bound(truth.begin(), truth.end(), t,
                                   [](double v, const TruthSample& s) { return v < s.t; });
  const TruthSample& b = *hi;
  const TruthSample& a = *(hi - 1);
  const double span = b.t - a.t;
  const double f = span > 0.0 ? (t - a.t) / span : 1.0;
  return {t,
          {a.pose.x + f * (b.pose.x - a.pose.x), a.pose.y + f * (b.pose.y - a.pose.y),
           wrap_angle(a.pose.theta + f * wrap_angle(b.pose.theta - a.pose.theta))},
          a.v + f * (b.v - a.v),
          a.omega + f * (b.omega - a.omega)};
}

EvaluationResult score_runs(std::vector<RunScore> runs, const std::vector<std::string>& names,
                            std::uint64_t seed) {
  EvaluationResult result;
  // per predictor: bins by gap and distance, grouped by gap
  for (std::size_t p = 0; p < names.size(); ++p) {
    std::vector<ClusterSums> by_gap(kGapBins), by_distance(kDistanceBins);
    PredictorResult r;
    r.name = names[p];
    double total = 0.0, pooled = 0.0;
    std::size_t pooled_n = 0, cluster_base = 0;
    for (const auto& run : runs) {
      if (p >= run.error.size()) continue;
      std::size_t last_gap = static_cast<std::size_t>(-1);
      for (std::size_t i = 0; i < run.error[p].size(); ++i) {
        const double e = run.error[p][i];
        const std::size_t cluster = cluster_base + run.gap_id[i];
        if (run.gap_id[i] != last_gap) ++r.gaps;
        last_gap = run.gap_id[i];
        total += e;
        ++r.samples;
        if (const int g = gap_bin(run.gap[i]); g >= 0) {
          by_gap[g].add(cluster, e);
          const auto& spread = run.predictions[p][i].spread;
          if (spread && e <= 2.0 * *spread) ++by_gap[g].within.back();
          if (run.gap[i] >= kPooledFrom) {
            pooled += e;
            ++pooled_n;
          }
        }
        if (const int d = distance_bin(run.travelled[i]); d >= 0) by_distance[d].add(cluster, e);
      }
      cluster_base += run.gap_id.empty() ? 0 : run.gap_id.back() + 1;
    }
    r.mean = r.samples > 0 ? total / static_cast<double>(r.samples) : 0.0;
    r.from_6s = pooled_n > 0 ? pooled / static_cast<double>(pooled_n) : 0.0;
    const bool has_spread = std::any_of(runs.begin(), runs.end(), [&](const RunScore& run) {
      return p < run.predictions.size() && !run.predictions[p].empty() &&
             run.predictions[p].front().spread.has_value();
    });
    for (int k = 0; k < kGapBins; ++k) {
      Bin b = by_gap[k].bin(k * kGapBin, (k + 1) * kGapBin);
      if (has_spread && b.samples > 0) by_gap[k].fill_within_share(b);
      r.by_gap.push_back(b);
    }
    for (int k = 0; k < kDistanceBins; ++k)
      r.by_distance.push_back(by_distance[k].bin(k * kDistanceBin, (k + 1) * kDistanceBin));
    result.predictors.push_back(std::move(r));
  }

  // PSS against each other predictor, paired on the same samples
  const auto pss = std::find(names.begin(), names.end(), "pss");
  if (pss != names.end()) {
    const std::size_t a = static_cast<std::size_t>(pss - names.begin());
    for (std::size_t o = 0; o < names.size(); ++o) {
      if (o == a) continue;
      Comparison c;
      c.other = names[o];
      std::vector<ClusterSums> diff(kGapBins);
      std::vector<std::pair<double, double>> pooled;  // per gap: PSS and other, from 6 s
      std::size_t cluster_base = 0;
      for (const auto& run : runs) {
        if (std::max(a, o) >= run.error.size()) continue;
        std::size_t last_gap = static_cast<std::size_t>(-1);
        for (std::size_t i = 0; i < run.error[a].size(); ++i) {
          const int g = gap_bin(run.gap[i]);
          if (g < 0) continue;
          diff[g].add(cluster_base + run.gap_id[i], run.error[a][i] - run.error[o][i]);
          if (run.gap[i] < kPooledFrom) continue;
          if (run.gap_id[i] != last_gap) pooled.emplace_back(0.0, 0.0);
          last_gap = run.gap_id[i];
          pooled.back().first += run.error[a][i];
          pooled.back().second += run.error[o][i];
        }
        cluster_base += run.gap_id.empty() ? 0 : run.gap_id.back() + 1;
      }
      for (int k = 0; k < kGapBins; ++k)
        c.by_gap.push_back(diff[k].bin(k * kGapBin, (k + 1) * kGapBin));
      // the pooled ratio and its bootstrap interval over gaps
      double sa = 0.0, so = 0.0;
      for (const auto& [x, y] : pooled) {
        sa += x;
        so += y;
      }
      c.ratio_6s = so > 0.0 ? sa / so : 0.0;
      if (pooled.size() > 1) {
        Rng rng(seed);
        std::vector<double> ratios;
        for (int b = 0; b < kBootstrap; ++b) {
          double x = 0.0, y = 0.0;
          for (std::size_t i = 0; i < pooled.size(); ++i) {
            const auto& pick = pooled[static_cast<std::size_t>(rng.uniform() * pooled.size())];
            x += pick.first;
            y += pick.second;
          }
          if (y > 0.0) ratios.push_back(x / y);
        }
        std::sort(ratios.begin(), ratios.end());
        if (!ratios.empty()) {
          c.ratio_6s_lo = ratios[static_cast<std::size_t>(0.025 * (ratios.size() - 1))];
          c.ratio_6s_hi = ratios[static_cast<std::size_t>(0.975 * (ratios.size() - 1))];
        }
      }
      result.comparisons.push_back(std::move(c));
    }
  }
  result.runs = std::move(runs);
  return result;
}

EvaluationResult evaluate_runs(const World& world, const ValueIterationPlanner& planner,
                               const std::vector<EvaluationRun>& runs,
                               const EvaluationParams& params,
                               const std::function<void(int, int)>& progress) {
  if (!(params.rate > 0.0 && params.rate <= 1000.0))
    throw Error("the query rate must lie in (0, 1000] Hz");
  if (params.predictors.empty()) throw Error("no predictors to evaluate");
  for (const auto& name : params.predictors)  // known?
    if (name != "oracle") make_predictor(name, world, planner);

  std::vector<RunScore> scores = detail::run_in_parallel<RunScore>(
      static_cast<int>(runs.size()), params.threads,
      [&](int k) { return predict_run(world, planner, runs[k], params); }, progress);
  return score_runs(std::move(scores), params.predictors, params.seed);
}

}  // namespace pss
