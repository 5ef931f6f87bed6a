// The messages of the Foxglove channels (foxglove_server.hpp) as JSON text, in the well-known
// schemas Foxglove's 3D panel draws by name (server/foxglove/schemas): the occupancy as
// foxglove.Grid, a robot's predicted frames as foxglove.FrameTransforms, its pose as
// foxglove.PoseInFrame and its scene as foxglove.SceneUpdate. Plain data in, text out: no
// network, no locks.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "pss/predictor/occupancy_grid.hpp"
#include "pss/predictor/types.hpp"

namespace pss::foxglove {

// the frame everything is drawn in, and a robot's frames in it
inline constexpr const char* kMapFrame = "map";
std::string base_link(const std::string& robot);     // ROBOT/base_link: PSS's prediction
std::string extrapolated(const std::string& robot);  // ROBOT/extrapolated

// at most this many bytes in a /map message
inline constexpr std::size_t kMaxMapBytes = 4'000'000;

struct GridMessage {
  std::string json;
  int factor = 1;  // grid cells merged per cell side (1: the grid as it is)
  int columns = 0, rows = 0;
  double cell_size = 0.0;  // metres
};

// The grid's occupancy (0 free, 100 occupied, one byte a cell) with its corner at the grid's
// origin, stamped `t`. Cells are merged factor x factor (a merged cell is occupied when any of
// its cells is) by the smallest factor that keeps the message within max_bytes.
GridMessage map_message(const OccupancyGrid& grid, double t, std::size_t max_bytes = kMaxMapBytes);

// map -> ROBOT/base_link at `pose` (PSS) and, when given, map -> ROBOT/extrapolated
std::string transforms_message(const std::string& robot, double t, const Pose2& pose,
                               const std::optional<Pose2>& extrapolation);

std::string pose_message(double t, const Pose2& pose);

// What a robot's scene shows.
struct SceneInput {
  std::string robot;
  double t = 0.0;
  Pose2 pose;                                   // PSS's prediction
  double radius = 0.26, height = 1.2;           // the robot's footprint and height
  std::vector<Eigen::Vector2d> predicted_path;  // where PSS drives it: its planner's path on
  std::vector<Eigen::Vector2d> plan;            // the robot's own plan, when it sends one
  std::optional<Eigen::Vector2d> goal;
  std::optional<double> spread;  // 1-sigma radius, metres
};

// Entities ROBOT/robot (a cylinder of the robot's radius and height with an arrow for its
// heading), ROBOT/predicted_path and ROBOT/plan (line strips), ROBOT/goal (a cross) and
// ROBOT/spread (a flat disc of the spread's radius); one that the input lacks is deleted.
std::string scene_message(const SceneInput& in);

}  // namespace pss::foxglove
