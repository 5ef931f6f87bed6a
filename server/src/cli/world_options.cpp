#include "cli/world_options.hpp"

#include <algorithm>
#include <filesystem>

#include "pss/predictor/robot.hpp"

namespace pss::cli {

namespace {

// the bundled worlds: the folders of models_dir() with a world.json
std::vector<std::string> bundled_worlds() {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : std::filesystem::directory_iterator(models_dir(), ec))
    if (std::filesystem::exists(entry.path() / "world.json"))
      names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// --world W: a file or folder as given, else (a bare name) the bundled world named W
std::filesystem::path world_path(const std::string& world) {
  const bool name = !world.empty() && world.find('/') == std::string::npos &&
                    world.find('.') == std::string::npos;
  if (!name || std::filesystem::exists(world)) return world;  // World::load says what is wrong
  if (std::filesystem::exists(models_dir() / world / "world.json"))
    return models_dir() / world / "world.json";
  std::string known;
  for (const auto& n : bundled_worlds()) known += (known.empty() ? "" : ", ") + n;
  throw Error("--world: '" + world + "' is neither a file nor a bundled world (bundled: " +
              (known.empty() ? "none found in " + models_dir().string() : known) + ")");
}

}  // namespace

void prepend_world_options(std::vector<OptionSpec>& specs) {
  specs.insert(specs.begin(),
               {{"world", "W",
                 "world manifest (.json), mesh, ROS map (.yaml), or a bundled world by name "
                 "(office, institute)"},
                {"robot-model", "R.json",
                 "robot description (radius, limits, sensors) instead of the world's robot"}});
}

std::unique_ptr<World> load_world(const Args& args) {
  return World::load(world_path(args.string("world")), args.string_or("robot-model", ""));
}

}  // namespace pss::cli
