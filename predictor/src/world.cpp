#include "pss/predictor/world.hpp"

#include <algorithm>
#include <map>
#include <set>

#include "json_util.hpp"
#include "pss/predictor/ros_map.hpp"

namespace pss {

namespace {

// Whether (x, y) at height z lies inside a closed, outward-wound solid: along one axis, the
// first surfaces met both ways face away from the point. (One axis suffices: where a solid
// abuts another, the faces met along the other axis may be coplanar faces of either.)
bool inside_solid(const TriangleMesh& mesh, const RayScene& scene, double x, double y, double z) {
  auto backface = [&](const Eigen::Vector3f& d) {
    const RayHit hit = scene.cast({Eigen::Vector3f(float(x), float(y), float(z)), d, 1e6f});
    return hit.hit() && mesh.normal(hit.triangle).dot(d) > 0.0f;
  };
  return (backface({1, 0, 0}) && backface({-1, 0, 0})) ||
         (backface({0, 1, 0}) && backface({0, -1, 0}));
}

// The projection marks the surfaces of solids; a solid thicker than a cell whose top lies
// above the height band (a wall) leaves its inside free. Each free region enclosed by occupied
// cells is tested once and filled when it lies inside a solid.
void fill_solid_interiors(OccupancyGrid& grid, const TriangleMesh& mesh, const RayScene& scene,
                          const GridSpec& spec) {
  const int w = grid.width(), h = grid.height();
  std::vector<int> region(grid.size(), -1);
  std::vector<Cell> stack, cells;
  const double heights[] = {spec.z_min + 0.25 * (spec.z_max - spec.z_min),
                            0.5 * (spec.z_min + spec.z_max),
                            spec.z_max - 0.25 * (spec.z_max - spec.z_min)};
  int next = 0;
  for (int y0 = 0; y0 < h; ++y0) {
    for (int x0 = 0; x0 < w; ++x0) {
      if (grid.occupied({x0, y0}) || region[grid.index({x0, y0})] >= 0) continue;
      // the 4-connected free region of (x0, y0)
      cells.clear();
      stack.assign(1, {x0, y0});
      region[grid.index({x0, y0})] = next;
      bool touches_border = false;
      while (!stack.empty()) {
        const Cell c = stack.back();
        stack.pop_back();
        cells.push_back(c);
        touches_border |= c.x == 0 || c.y == 0 || c.x == w - 1 || c.y == h - 1;
        for (const Cell n :
             {Cell{c.x + 1, c.y}, Cell{c.x - 1, c.y}, Cell{c.x, c.y + 1}, Cell{c.x, c.y - 1}}) {
          if (!grid.in_bounds(n) || grid.occupied(n) || region[grid.index(n)] >= 0) continue;
          region[grid.index(n)] = next;
          stack.push_back(n);
        }
      }
      ++next;
      if (touches_border) continue;
      const Eigen::Vector2d p = grid.center_of(cells.front());
      bool inside = false;
      for (double z : heights) inside |= inside_solid(mesh, scene, p.x(), p.y(), z);
      if (inside)
        for (const Cell c : cells) grid.set_occupied(c);
    }
  }
}

}  // namespace

World::World(std::string name, TriangleMesh mesh, std::vector<Material> materials,
             RobotDescription robot, GridSpec grid, std::optional<OccupancyGrid> given_grid)
    : name_(std::move(name)),
      mesh_(std::move(mesh)),
      materials_(std::move(materials)),
      robot_(std::move(robot)),
      grid_spec_(grid) {
  if (mesh_.triangles.empty()) throw Error("world '" + name_ + "' has no triangles");
  if (materials_.empty()) materials_.push_back(plaster_material());
  for (auto& m : mesh_.triangle_material) {
    if (m >= materials_.size())
      throw Error("world '" + name_ + "': triangle material out of range");
  }
  bounds_ = mesh_.bounds();
  ray_scene_ = std::make_unique<RayScene>(mesh_);
  if (given_grid) {
    grid_ = std::move(*given_grid);
    grid_spec_.cell_size = grid_.cell_size();
  } else {
    grid_ = project_to_grid(mesh_, grid_spec_, area());
    fill_solid_interiors(grid_, mesh_, *ray_scene_, grid_spec_);
  }
  distance_map_ = DistanceMap(grid_);
}

Eigen::AlignedBox2d World::area() const {
  return Eigen::AlignedBox2d(bounds_.min().head<2>().cast<double>(),
                             bounds_.max().head<2>().cast<double>());
}

bool World::contains(double x, double y) const {
  return area().contains(Eigen::Vector2d(x, y));
}

const NamedCamera* World::camera(const std::string& name) const {
  for (const auto& c : cameras_) {
    if (c.name == name) return &c;
  }
  return nullptr;
}

std::optional<std::string> World::pose_problem(const Pose2& pose) const {
  if (!is_finite(pose)) return "pose is not finite";
  if (!contains(pose.x, pose.y)) return "pose lies outside the world";
  const Cell c = grid_.cell_of({pose.x, pose.y});
  if (grid_.blocked(c)) return "pose lies inside an obstacle";
  return std::nullopt;
}

namespace {

// the robot a world gets: the one asked for, else the manifest's, else the bundled B21
RobotDescription robot_for(const std::filesystem::path& asked, const std::filesystem::path& own) {
  return load_robot(!asked.empty() ? asked : !own.empty() ? own : default_robot_path());
}

std::unique_ptr<World> load_ros_world(const std::filesystem::path& path,
                                      const std::filesystem::path& robot_model);

// the manifest's named cameras and start pose, into `world`
void add_cameras_and_start(World& world, const nlohmann::json& j, const std::string& where);

std::unique_ptr<World> load_manifest(const std::filesystem::path& path,
                                     const std::filesystem::path& robot_model) {
  const std::string where = path.string();
  const nlohmann::json j = read_json_file(path);
  if (!j.is_object()) throw Error(where + ": a world manifest must be a JSON object");
  const auto dir = path.parent_path();
  const std::filesystem::path own_robot =
      j.contains("robot") ? dir / json_string(j, "robot", where) : "";

  // a ROS map instead of a mesh: its walls, with the manifest's robot, cameras and start
  if (j.contains("map")) {
    if (j.contains("mesh")) throw Error(where + ": give 'mesh' or 'map', not both");
    auto world = load_ros_world(dir / json_string(j, "map", where),
                                !robot_model.empty() ? robot_model : own_robot);
    add_cameras_and_start(*world, j, where);
    return world;
  }

  // mesh, with its up axis and scale
  const std::string up = j.contains("up") ? json_string(j, "up", where) : "z";
  if (up != "z" && up != "y") throw Error(where + ": 'up' must be \"z\" or \"y\"");
  const double scale = json_number_or(j, "scale", 1.0, where);
  if (!(scale > 0.0)) throw Error(where + ": 'scale' must be positive");
  LoadedMesh loaded = load_mesh(dir / json_string(j, "mesh", where),
                                up == "y" ? UpAxis::y : UpAxis::z, static_cast<float>(scale));

  // materials by name; every material the mesh uses must be defined here
  std::map<std::string, Material> defined;
  if (j.contains("materials")) {
    if (!j.at("materials").is_object()) throw Error(where + ": 'materials' must be an object");
    for (const auto& [name, mj] : j.at("materials").items())
      defined.emplace(name, material_from_json(name, mj, where));
  }
  std::string fallback;
  if (j.contains("default_material")) {
    fallback = json_string(j, "default_material", where);
    if (!defined.contains(fallback))
      throw Error(where + ": unknown default_material '" + fallback + "'");
  }
  std::vector<Material> materials;
  for (std::size_t i = 0; i < loaded.material_names.size(); ++i) {
    const std::string& name = loaded.material_names[i];
    if (auto it = defined.find(name); it != defined.end()) {
      materials.push_back(it->second);
    } else if (name == "default" && !fallback.empty()) {
      materials.push_back(defined.at(fallback));
    } else {
      throw Error(where + ": the mesh uses material '" + name +
                  "', which the manifest does not define");
    }
  }

  // robot
  RobotDescription robot = robot_for(robot_model, own_robot);

  // grid projection
  GridSpec grid;
  if (j.contains("grid")) {
    const auto& g = j.at("grid");
    const std::string gw = where + ": grid";
    if (!g.is_object()) throw Error(gw + " must be an object");
    grid.cell_size = json_number_or(g, "cell_size", grid.cell_size, gw);
    grid.z_min = json_number_or(g, "z_min", grid.z_min, gw);
    grid.z_max = json_number_or(g, "z_max", grid.z_max, gw);
    if (!(grid.cell_size > 0.0)) throw Error(gw + ": 'cell_size' must be positive");
    if (!(grid.z_max > grid.z_min)) throw Error(gw + ": 'z_max' must exceed 'z_min'");
  }

  const std::string name =
      j.contains("name") ? json_string(j, "name", where) : path.parent_path().filename().string();
  auto world = std::make_unique<World>(name, std::move(loaded.mesh), std::move(materials),
                                       std::move(robot), grid);

  add_cameras_and_start(*world, j, where);
  return world;
}

void add_cameras_and_start(World& world, const nlohmann::json& j, const std::string& where) {
  // named cameras
  if (j.contains("cameras")) {
    if (!j.at("cameras").is_object()) throw Error(where + ": 'cameras' must be an object");
    std::vector<NamedCamera> cameras;
    for (const auto& [cname, cj] : j.at("cameras").items()) {
      const std::string cw = where + ": camera '" + cname + "'";
      if (!cj.is_object()) throw Error(cw + " must be an object");
      NamedCamera cam;
      cam.name = cname;
      if (!cj.contains("position") || !cj.contains("look_at"))
        throw Error(cw + ": needs 'position' and 'look_at'");
      cam.position = json_vec3(cj.at("position"), cw + " position");
      cam.look_at = json_vec3(cj.at("look_at"), cw + " look_at");
      const double fov = json_number_or(cj, "fov_deg", 60.0, cw);
      if (!(fov > 0.0 && fov < 180.0)) throw Error(cw + ": 'fov_deg' must lie in (0, 180)");
      cam.fov_y = deg_to_rad(fov);
      if ((cam.look_at - cam.position).norm() < 1e-6)
        throw Error(cw + ": 'look_at' equals 'position'");
      cameras.push_back(cam);
    }
    world.set_cameras(std::move(cameras));
  }

  // start pose
  if (j.contains("start")) {
    const auto& sj = j.at("start");
    const std::string sw = where + ": start";
    if (!sj.is_object()) throw Error(sw + " must be an object");
    const Pose2 start{json_number(sj, "x", sw), json_number(sj, "y", sw),
                      json_number(sj, "theta", sw)};
    if (auto problem = world.pose_problem(start)) throw Error(sw + ": " + *problem);
    world.set_start(start);
  }
}

std::unique_ptr<World> load_ros_world(const std::filesystem::path& path,
                                      const std::filesystem::path& robot_model) {
  RosMap map = load_ros_map(path);
  TriangleMesh mesh = extrude_ros_map(map);
  if (mesh.triangles.empty()) throw Error(path.string() + ": the map has no occupied cells");
  RobotDescription robot = robot_for(robot_model, "");
  GridSpec spec;
  spec.cell_size = map.resolution;
  // the map's own cells are the projection of its extrusion (exact when unrotated)
  std::optional<OccupancyGrid> grid;
  if (map.origin.z() == 0.0) grid = std::move(map.grid);
  return std::make_unique<World>(path.stem().string(), std::move(mesh),
                                 std::vector<Material>{plaster_material()}, std::move(robot), spec,
                                 std::move(grid));
}

std::unique_ptr<World> load_bare_mesh(const std::filesystem::path& path,
                                      const std::filesystem::path& robot_model) {
  LoadedMesh loaded = load_mesh(path);
  std::vector<Material> materials;
  for (std::size_t i = 0; i < loaded.material_names.size(); ++i) {
    Material m = plaster_material();
    m.name = loaded.material_names[i];
    m.color = loaded.material_colors[i];
    materials.push_back(m);
  }
  RobotDescription robot = robot_for(robot_model, "");
  return std::make_unique<World>(path.stem().string(), std::move(loaded.mesh), std::move(materials),
                                 std::move(robot));
}

}  // namespace

std::unique_ptr<World> World::load(const std::filesystem::path& path,
                                   const std::filesystem::path& robot_model) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error(path.string() + ": no such file");
  if (std::filesystem::is_directory(path, ec)) {
    if (std::filesystem::exists(path / "world.json", ec))
      return load(path / "world.json", robot_model);
    throw Error(path.string() + ": a directory without world.json");
  }
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  std::unique_ptr<World> world;
  if (ext == ".json") {
    world = load_manifest(path, robot_model);
  } else if (ext == ".yaml" || ext == ".yml") {
    world = load_ros_world(path, robot_model);
  } else {
    world = load_bare_mesh(path, robot_model);
  }
  world->set_source(path);
  return world;
}

}  // namespace pss
