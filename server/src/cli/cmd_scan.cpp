// pss scan: the simulated laser and sonar readings of the world's robot at one pose (paper 3.4).
#include <iostream>

#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/json_out.hpp"
#include "cli/world_options.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/world.hpp"

namespace pss::cli {

namespace {

nlohmann::json pose_json(double x, double y, double theta) {
  return {{"x", x}, {"y", y}, {"theta", theta}};
}

}  // namespace

int run_scan(int argc, char** argv) {
  std::vector<OptionSpec> specs = {
      {"pose", "X,Y,THETA", "robot pose in the world (m, m, rad)"},
      {"seed", "N", "seed of the sensor noise (default 1)"},
      {"noise", "on|off",
       "off: ideal sensors, no range noise, no specular reflection (default on)"},
  };
  prepend_world_options(specs);
  const Args args(specs, argc, argv);
  if (args.help()) {
    std::cout << usage(
        "scan", "--world W --pose X,Y,THETA [--seed N] [--noise on|off]",
        "Prints the simulated laser and sonar readings as JSON: sensor poses in the robot\n"
        "frame, beam angles in the sensor frame, ranges in metres from the sensor origin,\n"
        "null where there is no echo.",
        specs);
    return 0;
  }
  const std::string noise = args.string_or("noise", "on");
  if (noise != "on" && noise != "off")
    throw Error("--noise: expected on or off, got '" + noise + "'");
  const long seed = args.integer_or("seed", 1, 0, std::numeric_limits<long>::max());
  const Pose2 pose = parse_pose(args.string("pose"), "--pose");
  const auto world = load_world(args);
  if (auto problem = world->pose_problem(pose)) throw Error("--pose: " + *problem);

  SensorSimulator sim(*world);
  Rng rng(static_cast<std::uint64_t>(seed));
  const SensorReadings readings = sim.scan(pose, noise == "on" ? &rng : nullptr);

  nlohmann::json out = {{"lasers", nlohmann::json::array()}, {"sonars", nlohmann::json::array()}};
  const RobotDescription& robot = world->robot();
  for (std::size_t l = 0; l < readings.lasers.size(); ++l) {
    const auto& m = robot.lasers[l].mount;
    nlohmann::json ranges = nlohmann::json::array();
    for (float r : readings.lasers[l].ranges) ranges.push_back(number_or_null(r));
    out["lasers"].push_back({{"name", readings.lasers[l].name},
                             {"pose", pose_json(m.x, m.y, m.theta)},
                             {"angles", readings.lasers[l].angles},
                             {"ranges", std::move(ranges)}});
  }
  for (std::size_t i = 0; i < readings.sonars.size(); ++i) {
    const auto& m = robot.sonars[i].mount;
    out["sonars"].push_back({{"pose", pose_json(m.x, m.y, m.theta)},
                             {"range", number_or_null(readings.sonars[i].range)}});
  }
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace pss::cli
