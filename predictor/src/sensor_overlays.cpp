// Sensor readings as frame overlays (see sensor_overlays.hpp).
#include "pss/predictor/sensor_overlays.hpp"

#include <cmath>

#include "pss/predictor/sensors.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

void add_sensor_overlays(const World& world, const Pose2& pose, SceneOverlays& overlays,
                         SensorOverlayChoice choice) {
  if (!choice.laser && !choice.sonar) return;
  SensorSimulator sim(world);
  const SensorReadings readings = sim.scan(pose, nullptr);
  const RobotDescription& robot = world.robot();
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const auto to_world = [&](const SensorMount& m) {
    return Eigen::Vector2d(pose.x + c * m.x - s * m.y, pose.y + s * m.x + c * m.y);
  };
  // laser hits (beams that hit nothing within range are not drawn)
  for (std::size_t l = 0; choice.laser && l < readings.lasers.size(); ++l) {
    const SensorMount& m = robot.lasers[l].mount;
    const Eigen::Vector2d o = to_world(m);
    overlays.laser_z = m.z;
    for (std::size_t i = 0; i < readings.lasers[l].ranges.size(); ++i) {
      const double r = readings.lasers[l].ranges[i];
      if (!std::isfinite(r)) continue;
      const double a = pose.theta + m.theta + readings.lasers[l].angles[i];
      overlays.laser_points.emplace_back(o.x() + r * std::cos(a), o.y() + r * std::sin(a));
    }
  }
  // sonar cones out to their echoes
  for (std::size_t i = 0; choice.sonar && i < readings.sonars.size(); ++i) {
    const SonarSpec& spec = robot.sonars[i];
    overlays.sonars.push_back({to_world(spec.mount), pose.theta + spec.mount.theta, spec.cone,
                               readings.sonars[i].range, spec.mount.z});
  }
}

}  // namespace pss
