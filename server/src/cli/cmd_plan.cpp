// pss plan: the path planner's shortest path between two points of a world (paper 3.3).
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

int run_plan(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"from", "X,Y", "start of the path in the world (m); must not be in an obstacle"},
      {"to", "X,Y", "goal (m); a goal in an obstacle snaps to the nearest free cell"},
  };
  prepend_world_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "plan", "--world W --from X,Y --to X,Y",
        "Prints the planner's path as JSON: {\"reachable\":..,\"length\":..,\"path\":[[x,y],..]}.\n"
        "The path runs from the start to the goal (snapped to the nearest free cell when it lies\n"
        "in an obstacle or too close to one), keeps the robot's radius from the walls and is\n"
        "straightened by line of sight; length is its Euclidean length in metres. A start too\n"
        "close to a wall first moves to the nearest free cell. Unreachable: reachable false,\n"
        "length null, path []. Exits 0 either way.",
        specs);
    return 0;
  }
  // parse and check the points before loading the world
  const std::vector<double> from = parse_numbers(args.string("from"), 2, "--from");
  const std::vector<double> to = parse_numbers(args.string("to"), 2, "--to");
  const auto world = load_world(args);
  if (auto problem = world->pose_problem({from[0], from[1], 0.0}))
    throw Error("--from: " + *problem);
  const ValueIterationPlanner planner(*world);
  const Eigen::Vector2d goal(to[0], to[1]);
  if (!planner.inflated_grid().in_bounds(planner.inflated_grid().cell_of(goal)) ||
      !world->contains(goal.x(), goal.y()))
    throw Error("--to: (" + std::to_string(goal.x()) + ", " + std::to_string(goal.y()) +
                ") is outside the world");

  // plan and print
  const auto plan = planner.plan({from[0], from[1]}, goal);
  nlohmann::ordered_json out;
  out["reachable"] = plan.reachable;
  out["length"] =
      plan.reachable ? nlohmann::ordered_json(plan.length) : nlohmann::ordered_json(nullptr);
  out["path"] = nlohmann::ordered_json::array();
  for (const auto& p : plan.path) out["path"].push_back({p.x(), p.y()});
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace pss::cli
