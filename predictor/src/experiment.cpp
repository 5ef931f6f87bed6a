#include "pss/predictor/experiment.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "run_pool.hpp"

namespace pss {

namespace {

// the seed of run k: independent of the order in which runs are done
std::uint64_t run_seed(std::uint64_t seed, int k) {
  Rng r(seed ^ (0x9e3779b97f4a7c15ULL * static_cast<std::uint64_t>(k + 1)));
  return r.next();
}

ExperimentRun one_run(const World& world, const ValueIterationPlanner& planner,
                      const Mission& mission, const ExperimentParams& params, int k) {
  ExperimentRun run;
  Rng rng(run_seed(params.seed, k));
  run.reference = simulate_reference_robot(world, planner, mission, params.reference, rng.next());
  const auto& syncs = run.reference.syncs;
  if (syncs.empty() || run.reference.truth.empty()) return run;

  // transmission: a packet every period, the phase varied across runs; each lost with `loss`
  const double t_first = syncs.front().stamp;
  const double phase = params.period * (static_cast<double>(k) / std::max(1, params.runs));
  std::size_t s = 0;
  for (double t = t_first + phase; t <= syncs.back().stamp + 1e-9; t += params.period) {
    while (s + 1 < syncs.size() && syncs[s + 1].stamp <= t + 1e-9) ++s;
    const bool lost = rng.uniform() < params.loss;
    if (!lost && (run.arrived.empty() || run.arrived.back().stamp < syncs[s].stamp))
      run.arrived.push_back(syncs[s]);
  }
  if (params.intent) {
    const GoalOracle intent(run.reference.truth, *params.intent);
    for (SyncMessage& m : run.arrived) {
      m.goal = intent.goal_for(m.stamp);
      m.path = intent.route_at(m.stamp);
    }
  }
  return run;
}

}  // namespace

ExperimentResult run_experiment(const World& world, const ValueIterationPlanner& planner,
                                const Mission& mission, const ExperimentParams& params,
                                const std::function<void(int, int)>& progress) {
  if (params.runs < 1) throw Error("the experiment needs at least one run");
  if (!(params.period > 0.0)) throw Error("the packet period must be positive");
  if (!(params.loss >= 0.0 && params.loss < 1.0)) throw Error("the loss rate must lie in [0, 1)");

  ExperimentResult result;
  result.runs = params.runs;
  result.run_data = detail::run_in_parallel<ExperimentRun>(
      params.runs, params.threads,
      [&](int k) { return one_run(world, planner, mission, params, k); }, progress);

  // the mission as driven, averaged over the runs
  for (const auto& run : result.run_data) {
    result.length_m += run.reference.length / params.runs;
    result.duration_s += run.reference.duration / params.runs;
  }
  result.mean_speed = result.duration_s > 0.0 ? result.length_m / result.duration_s : 0.0;
  result.unreachable_goals = result.run_data.front().reference.unreachable_goals;

  // the predictors on the packets that arrived, scored as pss evaluate scores any runs
  std::vector<EvaluationRun> runs;
  for (const auto& run : result.run_data) runs.push_back({run.reference.truth, run.arrived});
  EvaluationParams evaluation = params.evaluation;
  evaluation.threads = params.threads;
  result.evaluation = evaluate_runs(world, planner, runs, evaluation);
  return result;
}

std::string prediction_line(const PredictedState& s, const std::string& predictor) {
  return prediction_json(s, predictor).dump();
}

}  // namespace pss
