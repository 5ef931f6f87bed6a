// The robot description: footprint, kinematic and acceleration limits of the synchro-drive, and
// the sensors with their mounting poses (paper section 3: an RWI B21 with two laser range finders
// and a ring of 24 sonars).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "pss/predictor/types.hpp"

namespace pss {

// Mounting pose of a sensor in the robot frame.
struct SensorMount {
  double x = 0.0;
  double y = 0.0;
  double z = 0.0;
  double theta = 0.0;
};

struct LaserSpec {
  std::string name;
  SensorMount mount;
  double fov = std::numbers::pi;        // full field of view, radians
  double resolution = deg_to_rad(0.5);  // angle between beams, radians
  double max_range = 30.0;              // metres
  double range_sigma = 0.01;            // Gaussian range noise, metres

  int beam_count() const;          // fov / resolution + 1 (both ends included)
  double beam_angle(int i) const;  // in the sensor frame, -fov/2 .. +fov/2
};

struct SonarSpec {
  SensorMount mount;
  double cone = deg_to_rad(15.0);  // full opening angle of the beam, radians
  int cone_rays = 7;               // rays cast across the cone, both edges included
  double max_range = 8.0;          // metres
  double range_sigma = 0.02;       // Gaussian range noise, metres
};

// Kinematic limits of the synchro-drive (paper 3.1): the drive is commanded by accelerations.
struct DriveLimits {
  double v_max = 0.95;                      // m/s forward
  double v_min = -0.3;                      // m/s (reverse)
  double omega_max = std::numbers::pi / 2;  // rad/s, either way
  double acc_v = 0.5;                       // m/s^2, translational acceleration and braking
  double acc_omega = std::numbers::pi / 3;  // rad/s^2
};

struct RobotDescription {
  std::string name = "b21";
  double radius = 0.26;        // metres, footprint is a disc
  double height = 1.2;         // metres
  std::filesystem::path mesh;  // absolute, empty when there is none
  DriveLimits limits;
  std::vector<LaserSpec> lasers;
  std::vector<SonarSpec> sonars;
};

// Loads a robot description file (see models/b21/README.md). Throws pss::Error naming the file.
RobotDescription load_robot(const std::filesystem::path& path);

// The bundled B21 (models/b21/b21.json), used by bare meshes and ROS maps.
std::filesystem::path default_robot_path();
// The bundled models: $PSS_MODELS_DIR, else PREFIX/share/pss/models of an installed pss
// (PREFIX/bin/pss), else the source tree's models/.
std::filesystem::path models_dir();

}  // namespace pss
