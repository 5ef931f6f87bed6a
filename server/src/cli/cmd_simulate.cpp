// pss simulate: the reference robot (the true robot of the paper's section 4 experiment) driving
// a mission in a truer world than the model; writes truth.jsonl and syncs.jsonl.
#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/evaluation_output.hpp"
#include "cli/reference_options.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/reference_robot.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

int run_simulate(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"mission", "M", "mission file: {\"start\":{..},\"goals\":[{\"x\",\"y\",\"dwell\"},..]}"},
      {"seed", "S", "seed of everything random in the run (default 1)"},
      {"out", "DIR", "output folder (created)"},
  };
  prepend_world_options(specs);
  append_reference_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "simulate", "--world W --mission M [--seed S] --out DIR",
        "Runs the reference robot through the mission: the planner and dynamic window on its\n"
        "own sensors, in a truer world than the model (people walking, furniture moved,\n"
        "actuation lag and slip, sensor and localisation noise, jittered decisions). Writes\n"
        "DIR/truth.jsonl (its real state at 10 Hz) and DIR/syncs.jsonl (the sync messages it\n"
        "would send) and prints a JSON summary.",
        specs);
    return 0;
  }
  const ReferenceParams params = reference_params(args);
  const auto seed =
      static_cast<std::uint64_t>(args.integer_or("seed", 1, 0, std::numeric_limits<long>::max()));
  const std::filesystem::path out = args.string("out");
  const auto world = load_world(args);
  const Mission mission = load_mission(args.string("mission"), *world);
  const ValueIterationPlanner planner(*world);

  std::error_code ec;
  std::filesystem::create_directories(out, ec);
  if (ec) throw Error(out.string() + ": cannot create folder (" + ec.message() + ")");
  const ReferenceRun run = simulate_reference_robot(*world, planner, mission, params, seed);
  for (int g : run.unreachable_goals)
    std::cerr << "pss simulate: warning: goal " << g + 1
              << " is unreachable in the model; skipped\n";
  write_truth_and_syncs(out, run.truth, run.syncs);
  std::cout << run_summary(run).dump() << "\n";
  return 0;
}

}  // namespace pss::cli
