// The subcommands of the `pss` executable. Each lives in its own file and takes the arguments
// after its name; it returns the process exit code and throws pss::Error on bad input.
#pragma once

#include <string>

namespace pss::cli {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

int run_scan(int argc, char** argv);
int run_plan(int argc, char** argv);
int run_predict(int argc, char** argv);
int run_render(int argc, char** argv);
int run_frames(int argc, char** argv);
int run_simulate(int argc, char** argv);
int run_experiment(int argc, char** argv);
int run_serve(int argc, char** argv);
int run_import(int argc, char** argv);
int run_evaluate(int argc, char** argv);
int run_bridge(int argc, char** argv);

// every subcommand, in the order `pss --help` lists them
inline constexpr Command kCommands[] = {
    {"scan", "simulate the robot's laser and sonar readings at a pose (JSON)", run_scan},
    {"plan", "the planner's shortest path between two points (JSON)", run_plan},
    {"predict", "replay a sync log: the predicted state at each query time (JSONL)", run_predict},
    {"render", "render the robot at a pose in the world off-screen (PNG)", run_render},
    {"frames", "the paper's Figure 8: true, extrapolated and PSS robots over time (PNGs, sheet)",
     run_frames},
    {"simulate", "run the reference robot through a mission in a truer world (JSONL files)",
     run_simulate},
    {"experiment", "reproduce the paper's section 4: PSS versus extrapolation (results, plots)",
     run_experiment},
    {"import", "a real robot's log (CARMEN) into a map, a dense truth and sync streams",
     run_import},
    {"evaluate", "score the predictors on runs of any robot: displacement by gap (results, plots)",
     run_evaluate},
    {"serve", "the HTTP service: sync intake, predicted states and frames for viewers", run_serve},
    {"bridge", "live robots in: a VDA 5050 fleet over MQTT, or a ROS 1 robot, to a server",
     run_bridge},
};

}  // namespace pss::cli
