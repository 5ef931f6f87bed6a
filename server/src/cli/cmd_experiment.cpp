// pss experiment: the paper's section 4 experiment, end to end (Figures 5, 6, 7, 9 and 10).
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/evaluation_output.hpp"
#include "cli/reference_options.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/experiment.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/ros_map.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

namespace {

namespace fs = std::filesystem;

}  // namespace

int run_experiment(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"mission", "M", "mission file for the reference robot"},
      {"runs", "N",
       "runs, each with its own people, furniture, noise and packet phase (default 20)"},
      {"period", "S", "seconds between transmitted packets (default 6)"},
      {"loss", "P", "probability that a packet is lost (default 0.2)"},
      {"seed", "S", "seed of the whole experiment (default 1)"},
      {"threads", "N", "runs in parallel (default: every core)"},
      {"no-plots", "", "skip the PNG plots"},
      {"out", "DIR", "output folder (created)"},
  };
  prepend_world_options(specs);
  append_evaluation_options(specs);
  append_reference_options(specs);
  append_intent_options(specs, "the mission's goals, as the reference robot plans them");
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "experiment",
        "--world W --mission M [--runs 20] [--period 6] [--loss 0.2] [--seed S] --out DIR",
        "Reproduces the paper's section 4: per run the reference robot drives the mission, its\n"
        "sync packets are sent every period with random loss, and the predictors predict its\n"
        "position at 10 Hz, scored as pss evaluate scores any runs. Writes DIR/results.json,\n"
        "DIR/results.md, the plots (DIR/*.png) and each run's files under DIR/runs/K/.",
        specs);
    return 0;
  }
  ExperimentParams params;
  params.reference = reference_params(args);
  params.evaluation = evaluation_params(args);
  const PacketOptions packets =
      packet_options(args, {params.runs, params.period, params.loss, params.seed});
  params.runs = packets.runs;
  params.period = packets.period;
  params.loss = packets.loss;
  params.seed = packets.seed;
  params.threads = static_cast<int>(args.integer_or("threads", 0, 0, 256));
  if (args.has("goals") || args.has("plan")) {
    GoalParams intent;
    intent_options(args, intent);
    params.intent = intent;
  }
  const fs::path out = args.string("out");
  const auto world = load_world(args);
  const Mission mission = load_mission(args.string("mission"), *world);
  const ValueIterationPlanner planner(*world);
  std::error_code ec;
  fs::create_directories(out / "runs", ec);
  if (ec) throw Error(out.string() + ": cannot create folder (" + ec.message() + ")");

  // the runs, with a progress bar
  auto progress = [](int done, int total) {
    constexpr int width = 30;
    const int filled = done * width / total;
    std::cerr << "\rpss experiment: [" << std::string(filled, '#')
              << std::string(width - filled, ' ') << "] " << done << "/" << total << " runs"
              << (done == total ? "\n" : "") << std::flush;
  };
  const ExperimentResult result = run_experiment(*world, planner, mission, params, progress);
  for (int g : result.unreachable_goals)
    std::cerr << "pss experiment: warning: goal " << g + 1
              << " is unreachable in the model; skipped\n";

  // per-run files: the truth and the packets that arrived, as pss predict reads them
  for (int k = 0; k < result.runs; ++k) {
    const ExperimentRun& run = result.run_data[k];
    write_truth_and_syncs(out / "runs" / std::to_string(k), run.reference.truth, run.arrived);
  }
  write_ros_map(out / "map.yaml", world->grid());  // the plots' background

  // results.json, results.md and the plots
  nlohmann::ordered_json header;
  header["runs"] = result.runs;
  header["mission"] = {{"length_m", result.length_m},
                       {"duration_s", result.duration_s},
                       {"mean_speed", result.mean_speed}};
  header["period"] = params.period;
  header["loss"] = params.loss;
  header["seed"] = params.seed;
  header["mismatch"] = params.reference.mismatch;
  header["rate"] = params.evaluation.rate;
  nlohmann::ordered_json trailer;
  trailer["skipped_goals"] = result.unreachable_goals;
  // each run's reference robot: what it did and how its world departed from the model
  trailer["run_summaries"] = nlohmann::ordered_json::array();
  for (const auto& run : result.run_data) {
    nlohmann::ordered_json summary = run_summary(run.reference);
    summary["packets_arrived"] = run.arrived.size();
    trailer["run_summaries"].push_back(std::move(summary));
  }
  std::ostringstream summary;
  summary << std::fixed << std::setprecision(2) << result.runs << " runs of the reference robot in "
          << world->name() << ", a packet every " << params.period << " s, " << params.loss * 100.0
          << "% lost, navigation mismatch " << params.reference.mismatch << "; mission "
          << result.length_m << " m in " << result.duration_s << " s (" << result.mean_speed * 100.0
          << " cm/s on average).";
  if (!result.unreachable_goals.empty()) {
    summary << " Skipped goals (unreachable in the model):";
    for (int g : result.unreachable_goals) summary << " " << g + 1;
    summary << ".";
  }
  std::cout << write_evaluation(out, result.evaluation, params.evaluation.predictors, header,
                                trailer, "PSS on the reference robot", summary.str(),
                                !args.flag("no-plots"));
  return 0;
}

}  // namespace pss::cli
