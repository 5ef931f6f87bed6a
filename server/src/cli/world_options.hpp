// The options every command that loads a world shares: `--world` (a manifest, a mesh, a ROS
// map, or the name of a bundled world: `--world office` is models_dir()/office/world.json, so an
// installed pss finds its own) and `--robot-model` (a robot description file, for a robot that
// is not the B21).
#pragma once

#include <memory>
#include <vector>

#include "cli/args.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

// Inserts --world and --robot-model at the front of `specs`.
void prepend_world_options(std::vector<OptionSpec>& specs);
// The world of --world, with the robot of --robot-model when given.
std::unique_ptr<World> load_world(const Args& args);

}  // namespace pss::cli
