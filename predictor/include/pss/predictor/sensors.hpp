// The B21's proximity sensors (paper 3.4): laser range finders with Gaussian range noise and a
// ring of sonars whose beams may be reflected specularly (then no echo), both ray-traced in the
// same 3D model that is drawn.
#pragma once

#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "pss/predictor/ray_scene.hpp"
#include "pss/predictor/rng.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

class World;

struct LaserScan {
  std::string name;
  std::vector<float> angles;  // beam angles in the sensor frame, radians
  std::vector<float> ranges;  // metres from the sensor origin; +infinity: no return in range
};

struct SonarReading {
  float range = 0.0f;  // metres from the sensor origin; +infinity: no echo
};

// Something the world model does not know about, such as a person: a vertical cylinder from the
// floor up, seen by every sensor; it echoes sonar at every angle (clothing is not a mirror).
struct DynamicObstacle {
  Eigen::Vector2d center = Eigen::Vector2d::Zero();
  double radius = 0.25;
};

struct SensorReadings {
  std::vector<LaserScan> lasers;     // in the order of the robot description
  std::vector<SonarReading> sonars;  // likewise
};

class SensorSimulator {
 public:
  // Precomputes the ray fans of the world's robot. The world must outlive the simulator.
  explicit SensorSimulator(const World& world);

  // One full scan from the robot at `pose`. With an Rng the sensors are realistic (laser range
  // noise, sonar range noise and specular reflection); without one they are ideal. `out` is
  // reused between calls to avoid allocation. Not thread-safe (scratch buffers): one simulator
  // per rollout or thread, all sharing one const World.
  // `obstacles` are cast against as well (the reference robot's people).
  void scan(const Pose2& pose, Rng* rng, SensorReadings& out,
            std::span<const DynamicObstacle> obstacles = {});
  SensorReadings scan(const Pose2& pose, Rng* rng);

  const World& world() const { return world_; }
  // Sensors that see no farther than `metres` from their mounts: echoes beyond are none (a
  // rollout whose collision avoidance looks only so far needs no more, and long rays through
  // open halls are most of a scan's cost). +infinity (the default): each sensor's own range.
  void set_range_limit(double metres) { range_limit_ = metres; }

 private:
  struct Fan {
    std::vector<float> cos_a, sin_a;  // beam directions in the robot frame
  };
  const World& world_;
  std::vector<Fan> laser_fans_;
  std::vector<Fan> sonar_fans_;
  double range_limit_ = std::numeric_limits<double>::infinity();
  std::vector<Ray> rays_;     // scratch
  std::vector<RayHit> hits_;  // scratch
};

}  // namespace pss
