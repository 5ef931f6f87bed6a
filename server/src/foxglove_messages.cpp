// The Foxglove channels' messages (see foxglove_messages.hpp).
#include "pss/server/foxglove_messages.hpp"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "pss/server/foxglove_protocol.hpp"

namespace pss::foxglove {

namespace {

using Json = nlohmann::ordered_json;

Json time_json(double t) {
  const auto [sec, nsec] = time_parts(t);
  return {{"sec", sec}, {"nsec", nsec}};
}

Json vec3(double x, double y, double z) {
  return {{"x", x}, {"y", y}, {"z", z}};
}

// a rotation by `yaw` about z
Json yaw_quaternion(double yaw) {
  return {{"x", 0.0}, {"y", 0.0}, {"z", std::sin(yaw / 2.0)}, {"w", std::cos(yaw / 2.0)}};
}

Json pose_json(double x, double y, double z, double yaw) {
  return {{"position", vec3(x, y, z)}, {"orientation", yaw_quaternion(yaw)}};
}

Json color(double r, double g, double b, double a) {
  return {{"r", r}, {"g", g}, {"b", b}, {"a", a}};
}

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static constexpr char kAlphabet[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  std::size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8) | bytes[i + 2];
    for (int k = 3; k >= 0; --k) out += kAlphabet[(v >> (6 * k)) & 63];
  }
  if (i + 1 == bytes.size()) {
    const std::uint32_t v = bytes[i] << 16;
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += "==";
  } else if (i + 2 == bytes.size()) {
    const std::uint32_t v = (bytes[i] << 16) | (bytes[i + 1] << 8);
    out += kAlphabet[(v >> 18) & 63];
    out += kAlphabet[(v >> 12) & 63];
    out += kAlphabet[(v >> 6) & 63];
    out += '=';
  }
  return out;
}

// the grid's cells merged factor x factor: 100 where any is occupied, else 0
std::vector<std::uint8_t> merged_cells(const OccupancyGrid& grid, int factor, int columns,
                                       int rows) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(columns) * rows, 0);
  for (int y = 0; y < grid.height(); ++y)
    for (int x = 0; x < grid.width(); ++x)
      if (grid.occupied({x, y}))
        out[static_cast<std::size_t>(y / factor) * columns + x / factor] = 100;
  return out;
}

// an entity of the scene, every primitive list present (empty where it has none)
Json entity(const SceneInput& in, const std::string& what) {
  Json e = {{"timestamp", time_json(in.t)},
            {"frame_id", kMapFrame},
            {"id", in.robot + "/" + what},
            {"lifetime", {{"sec", 0}, {"nsec", 0}}},
            {"frame_locked", false},
            {"metadata", Json::array({{{"key", "robot"}, {"value", in.robot}}})}};
  for (const char* list :
       {"arrows", "cubes", "spheres", "cylinders", "lines", "triangles", "texts", "models"})
    e[list] = Json::array();
  return e;
}

Json line(const std::vector<Eigen::Vector2d>& points, int type, double z, double thickness,
          Json colour) {
  Json pts = Json::array();
  for (const auto& p : points) pts.push_back(vec3(p.x(), p.y(), z));
  return {{"type", type},
          {"pose", pose_json(0, 0, 0, 0)},
          {"thickness", thickness},
          {"scale_invariant", false},
          {"points", pts},
          {"color", std::move(colour)},
          {"colors", Json::array()},
          {"indices", Json::array()}};
}

Json cylinder(double x, double y, double z, double diameter, double height, Json colour) {
  return {{"pose", pose_json(x, y, z, 0)},
          {"size", vec3(diameter, diameter, height)},
          {"bottom_scale", 1.0},
          {"top_scale", 1.0},
          {"color", std::move(colour)}};
}

constexpr int kLineStrip = 0, kLineList = 2;
constexpr int kDeleteMatchingId = 0;

}  // namespace

std::string base_link(const std::string& robot) {
  return robot + "/base_link";
}

std::string extrapolated(const std::string& robot) {
  return robot + "/extrapolated";
}

GridMessage map_message(const OccupancyGrid& grid, double t, std::size_t max_bytes) {
  // the JSON around the data: a few hundred bytes
  constexpr std::size_t kEnvelope = 1024;
  const int largest = std::max({grid.width(), grid.height(), 1});
  GridMessage m;
  for (int factor = 1;; ++factor) {
    const int columns = (grid.width() + factor - 1) / factor;
    const int rows = (grid.height() + factor - 1) / factor;
    const std::size_t cells = static_cast<std::size_t>(columns) * rows;
    if ((cells + 2) / 3 * 4 + kEnvelope > max_bytes && factor < largest) continue;
    const double cell = grid.cell_size() * factor;
    Json j = {{"timestamp", time_json(t)},
              {"frame_id", kMapFrame},
              {"pose", pose_json(grid.origin().x(), grid.origin().y(), 0.0, 0.0)},
              {"column_count", columns},
              {"cell_size", {{"x", cell}, {"y", cell}}},
              {"row_stride", columns},
              {"cell_stride", 1},
              {"fields", Json::array({{{"name", "occupancy"}, {"offset", 0}, {"type", 1}}})},
              {"data", base64(merged_cells(grid, factor, columns, rows))}};
    m.json = j.dump();
    m.factor = factor;
    m.columns = columns;
    m.rows = rows;
    m.cell_size = cell;
    if (m.json.size() <= max_bytes || factor >= largest) return m;
  }
}

std::string transforms_message(const std::string& robot, double t, const Pose2& pose,
                               const std::optional<Pose2>& extrapolation) {
  const auto transform = [&](const std::string& child, const Pose2& p) {
    return Json{{"timestamp", time_json(t)},
                {"parent_frame_id", kMapFrame},
                {"child_frame_id", child},
                {"translation", vec3(p.x, p.y, 0.0)},
                {"rotation", yaw_quaternion(p.theta)}};
  };
  Json list = Json::array({transform(base_link(robot), pose)});
  if (extrapolation) list.push_back(transform(extrapolated(robot), *extrapolation));
  return Json{{"transforms", list}}.dump();
}

std::string pose_message(double t, const Pose2& pose) {
  return Json{{"timestamp", time_json(t)},
              {"frame_id", kMapFrame},
              {"pose", pose_json(pose.x, pose.y, 0.0, pose.theta)}}
      .dump();
}

std::string scene_message(const SceneInput& in) {
  Json entities = Json::array(), deletions = Json::array();
  const auto absent = [&](const char* what) {
    deletions.push_back({{"timestamp", time_json(in.t)},
                         {"type", kDeleteMatchingId},
                         {"id", in.robot + "/" + what}});
  };

  // the robot: a cylinder of its footprint and height, an arrow along its heading on top
  Json robot = entity(in, "robot");
  robot["cylinders"].push_back(cylinder(in.pose.x, in.pose.y, in.height / 2.0, 2.0 * in.radius,
                                        in.height, color(0.85, 0.2, 0.15, 0.9)));
  robot["arrows"].push_back(
      {{"pose", pose_json(in.pose.x, in.pose.y, in.height + 0.02, in.pose.theta)},
       {"shaft_length", in.radius},
       {"shaft_diameter", 0.04},
       {"head_length", 0.12},
       {"head_diameter", 0.1},
       {"color", color(1.0, 1.0, 1.0, 1.0)}});
  entities.push_back(std::move(robot));

  // PSS's path ahead (green) and the robot's own plan (blue), just above the floor
  if (in.predicted_path.size() >= 2) {
    Json e = entity(in, "predicted_path");
    e["lines"].push_back(line(in.predicted_path, kLineStrip, 0.03, 0.05, color(0.2, 0.75, 0.3, 1)));
    entities.push_back(std::move(e));
  } else {
    absent("predicted_path");
  }
  if (in.plan.size() >= 2) {
    Json e = entity(in, "plan");
    e["lines"].push_back(line(in.plan, kLineStrip, 0.02, 0.04, color(0.2, 0.45, 0.95, 1)));
    entities.push_back(std::move(e));
  } else {
    absent("plan");
  }

  // the goal as a cross, 0.4 m wide
  if (in.goal) {
    const double x = in.goal->x(), y = in.goal->y(), h = 0.2;
    Json e = entity(in, "goal");
    e["lines"].push_back(line({{x - h, y - h}, {x + h, y + h}, {x - h, y + h}, {x + h, y - h}},
                              kLineList, 0.04, 0.06, color(0.9, 0.1, 0.1, 1)));
    entities.push_back(std::move(e));
  } else {
    absent("goal");
  }

  // where the robot may be: a translucent disc of the spread's radius
  if (in.spread && std::isfinite(*in.spread) && *in.spread > 0.0) {
    Json e = entity(in, "spread");
    e["cylinders"].push_back(
        cylinder(in.pose.x, in.pose.y, 0.01, 2.0 * *in.spread, 0.02, color(0.2, 0.45, 0.95, 0.25)));
    entities.push_back(std::move(e));
  } else {
    absent("spread");
  }
  return Json{{"deletions", deletions}, {"entities", entities}}.dump();
}

}  // namespace pss::foxglove
