// Import of a ROS map_server map (a .yaml beside a PGM or PNG image) as a world mesh: occupied
// cells extruded into walls, merged into as few boxes as greedy rectangle merging gives.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "pss/predictor/mesh.hpp"
#include "pss/predictor/occupancy_grid.hpp"

namespace pss {

struct RosMap {
  std::filesystem::path image;
  double resolution = 0.05;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();  // x, y, yaw of the lower-left pixel
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  OccupancyGrid grid;  // occupied cells as read (row 0 is the image's bottom row)
};

// Reads the yaml and its image. Throws pss::Error naming the file and the problem.
RosMap load_ros_map(const std::filesystem::path& yaml_path);

// Writes `grid` as a ROS map: the yaml at `yaml_path` and a PGM of the same stem beside it,
// occupied cells 0, free 254 and, where `known` (one flag a cell, when given) is 0, unknown 205
// (map_saver's values). Throws pss::Error when the files cannot be written.
void write_ros_map(const std::filesystem::path& yaml_path, const OccupancyGrid& grid,
                   const std::vector<std::uint8_t>* known = nullptr);

// Occupied cells merged into boxes from z = 0 to `wall_height`, all with material 0.
TriangleMesh extrude_ros_map(const RosMap& map, double wall_height = 2.0);

}  // namespace pss
