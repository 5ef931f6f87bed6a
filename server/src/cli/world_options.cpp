#include "cli/world_options.hpp"

namespace pss::cli {

void prepend_world_options(std::vector<OptionSpec>& specs) {
  specs.insert(specs.begin(),
               {{"world", "W", "world manifest (.json), mesh, or ROS map (.yaml)"},
                {"robot-model", "R.json",
                 "robot description (radius, limits, sensors) instead of the world's robot"}});
}

std::unique_ptr<World> load_world(const Args& args) {
  return World::load(args.string("world"), args.string_or("robot-model", ""));
}

}  // namespace pss::cli
