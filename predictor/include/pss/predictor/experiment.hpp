// The paper's section 4 experiment: the reference robot drives a mission; its sync messages are
// sent at a constant period (6 s in the paper) and some are lost, so the gaps are n x period;
// the predictors (PSS, the extrapolation of 3.1, ...) predict its position from the packets that
// arrived, and evaluation.hpp scores them as `pss evaluate` does any robot's runs: displacement
// by time since the last packet (Figure 9) and by distance travelled since it (Figure 10).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "pss/predictor/evaluation.hpp"
#include "pss/predictor/log_import.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/reference_robot.hpp"

namespace pss {

struct ExperimentParams {
  int runs = 20;
  double period = 6.0;  // s between transmitted packets
  double loss = 0.2;    // probability that a packet is lost
  std::uint64_t seed = 1;
  int threads = 0;  // 0: every core
  ReferenceParams reference;
  EvaluationParams evaluation;  // predictors, query rate (the truth's), spread
  // what the syncs tell of the robot's intent, from its true path as `pss import` makes it
  // (the goal by its rule, the route to its next stop); none: the mission's goals as it plans them
  std::optional<GoalParams> intent;
};

// One run of the reference robot and the packets of it that arrived.
struct ExperimentRun {
  ReferenceRun reference;
  std::vector<SyncMessage> arrived;
};

struct ExperimentResult {
  int runs = 0;
  double length_m = 0.0;  // the mission, mean over runs
  double duration_s = 0.0;
  double mean_speed = 0.0;
  std::vector<int> unreachable_goals;  // goals skipped (no path in the model), 0-based
  std::vector<ExperimentRun> run_data;
  EvaluationResult evaluation;  // the runs scored, as `pss evaluate` scores them
};

// Runs the reference robot, runs in parallel, then evaluates the predictors on its runs;
// `progress(done, total)` is called after each run of the robot (serialised). Deterministic for
// the seed whatever the thread count.
ExperimentResult run_experiment(const World& world, const ValueIterationPlanner& planner,
                                const Mission& mission, const ExperimentParams& params,
                                const std::function<void(int, int)>& progress = {});

// One `pss predict` JSONL line.
std::string prediction_line(const PredictedState& s, const std::string& predictor);

}  // namespace pss
