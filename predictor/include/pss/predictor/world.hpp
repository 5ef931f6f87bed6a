// The constant world model: the boundary-representation mesh with its materials, the robot that
// drives in it, named cameras, the Embree scene for the sensors and the projected grid for the
// planner. Loaded once and shared read-only by every robot session and rollout.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "pss/predictor/material.hpp"
#include "pss/predictor/mesh.hpp"
#include "pss/predictor/occupancy_grid.hpp"
#include "pss/predictor/ray_scene.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

struct NamedCamera {
  std::string name;
  Eigen::Vector3d position;
  Eigen::Vector3d look_at;
  double fov_y = deg_to_rad(60.0);  // vertical field of view, radians
};

class World {
 public:
  // Loads a manifest (.json), a ROS map (.yaml) or any mesh assimp reads. Throws pss::Error
  // naming the file and the problem. The robot is `robot_model` (a description file) when
  // given, else the manifest's, else the bundled B21.
  static std::unique_ptr<World> load(const std::filesystem::path& path,
                                     const std::filesystem::path& robot_model = {});

  // Builds a world from parts (tests build small worlds inline this way). The grid is projected
  // from the mesh unless one is given (a ROS map brings its own, cell for cell).
  World(std::string name, TriangleMesh mesh, std::vector<Material> materials,
        RobotDescription robot, GridSpec grid = {}, std::optional<OccupancyGrid> given_grid = {});
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  const std::string& name() const { return name_; }
  const std::filesystem::path& source() const { return source_; }
  const TriangleMesh& mesh() const { return mesh_; }
  const std::vector<Material>& materials() const { return materials_; }
  const Material& material_of(std::uint32_t triangle) const {
    return materials_[mesh_.triangle_material[triangle]];
  }
  const RobotDescription& robot() const { return robot_; }
  const std::vector<NamedCamera>& cameras() const { return cameras_; }
  const NamedCamera* camera(const std::string& name) const;
  const std::optional<Pose2>& start() const { return start_; }

  const Eigen::AlignedBox3f& bounds() const { return bounds_; }
  // the planar area of the world: the mesh's footprint
  Eigen::AlignedBox2d area() const;
  bool contains(double x, double y) const;

  const RayScene& ray_scene() const { return *ray_scene_; }
  const GridSpec& grid_spec() const { return grid_spec_; }
  const OccupancyGrid& grid() const { return grid_; }
  const DistanceMap& distance_map() const { return distance_map_; }

  // Why a robot cannot stand at `pose`, or nothing when it can: a non-finite pose, one outside
  // the world or one whose centre lies in an obstacle cell.
  std::optional<std::string> pose_problem(const Pose2& pose) const;

  void set_cameras(std::vector<NamedCamera> cameras) { cameras_ = std::move(cameras); }
  void set_start(std::optional<Pose2> start) { start_ = start; }
  void set_source(std::filesystem::path source) { source_ = std::move(source); }

 private:
  std::string name_;
  std::filesystem::path source_;
  TriangleMesh mesh_;
  std::vector<Material> materials_;
  RobotDescription robot_;
  std::vector<NamedCamera> cameras_;
  std::optional<Pose2> start_;
  Eigen::AlignedBox3f bounds_;
  GridSpec grid_spec_;
  std::unique_ptr<RayScene> ray_scene_;
  OccupancyGrid grid_;
  DistanceMap distance_map_;
};

}  // namespace pss
