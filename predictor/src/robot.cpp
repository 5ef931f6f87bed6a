#include "pss/predictor/robot.hpp"

#include <cmath>
#include <cstdlib>

#include "json_util.hpp"

#ifndef PSS_MODELS_DIR
#define PSS_MODELS_DIR "models"
#endif

namespace pss {

int LaserSpec::beam_count() const {
  return static_cast<int>(std::floor(fov / resolution + 1e-6)) + 1;
}

double LaserSpec::beam_angle(int i) const {
  return -0.5 * fov + i * resolution;
}

std::filesystem::path models_dir() {
  if (const char* env = std::getenv("PSS_MODELS_DIR"); env != nullptr && *env != '\0') return env;
  // an installed pss: PREFIX/bin/pss next to PREFIX/share/pss/models
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const auto installed = exe.parent_path().parent_path() / "share" / "pss" / "models";
    if (std::filesystem::is_directory(installed, ec)) return installed;
  }
  // a build tree: the source folder's models
  return PSS_MODELS_DIR;
}

std::filesystem::path default_robot_path() {
  return models_dir() / "b21" / "b21.json";
}

namespace {

SensorMount mount_from_json(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) throw Error(where + " must be an object");
  return {json_number(j, "x", where), json_number(j, "y", where), json_number(j, "z", where),
          deg_to_rad(json_number(j, "theta_deg", where))};
}

double positive(double value, const char* key, const std::string& where) {
  if (!(value > 0.0)) throw Error(where + ": '" + key + "' must be positive");
  return value;
}

double non_negative(double value, const char* key, const std::string& where) {
  if (value < 0.0) throw Error(where + ": '" + key + "' must not be negative");
  return value;
}

}  // namespace

RobotDescription load_robot(const std::filesystem::path& path) {
  const nlohmann::json j = read_json_file(path);
  const std::string where = path.string();
  if (!j.is_object()) throw Error(where + ": a robot description must be a JSON object");

  RobotDescription r;
  r.name = j.contains("name") ? json_string(j, "name", where) : path.stem().string();
  r.radius = positive(json_number(j, "radius", where), "radius", where);
  r.height = positive(json_number(j, "height", where), "height", where);
  if (j.contains("mesh"))
    r.mesh = std::filesystem::absolute(path.parent_path() / json_string(j, "mesh", where));

  // drive limits
  if (!j.contains("limits") || !j.at("limits").is_object())
    throw Error(where + ": missing 'limits' object");
  const auto& l = j.at("limits");
  const std::string lw = where + ": limits";
  r.limits.v_max = positive(json_number(l, "v_max", lw), "v_max", lw);
  r.limits.v_min = json_number(l, "v_min", lw);
  if (r.limits.v_min > 0.0) throw Error(lw + ": 'v_min' must not be positive");
  r.limits.omega_max =
      deg_to_rad(positive(json_number(l, "omega_max_deg", lw), "omega_max_deg", lw));
  r.limits.acc_v = positive(json_number(l, "acc_v", lw), "acc_v", lw);
  r.limits.acc_omega =
      deg_to_rad(positive(json_number(l, "acc_omega_deg", lw), "acc_omega_deg", lw));

  // laser range finders
  if (j.contains("lasers")) {
    if (!j.at("lasers").is_array()) throw Error(where + ": 'lasers' must be an array");
    for (const auto& lj : j.at("lasers")) {
      const std::string w = where + ": laser";
      if (!lj.is_object()) throw Error(w + " must be an object");
      LaserSpec s;
      s.name = json_string(lj, "name", w);
      const std::string nw = where + ": laser '" + s.name + "'";
      if (!lj.contains("pose")) throw Error(nw + ": missing 'pose'");
      s.mount = mount_from_json(lj.at("pose"), nw + " pose");
      s.fov = deg_to_rad(positive(json_number(lj, "fov_deg", nw), "fov_deg", nw));
      s.resolution =
          deg_to_rad(positive(json_number(lj, "resolution_deg", nw), "resolution_deg", nw));
      s.max_range = positive(json_number(lj, "max_range", nw), "max_range", nw);
      s.range_sigma = non_negative(json_number(lj, "range_sigma", nw), "range_sigma", nw);
      if (s.fov > 2.0 * std::numbers::pi + 1e-9) throw Error(nw + ": 'fov_deg' exceeds 360");
      r.lasers.push_back(std::move(s));
    }
  }

  // sonar ring: `count` transducers evenly spaced on a circle, facing outwards
  if (j.contains("sonar_ring")) {
    const auto& sj = j.at("sonar_ring");
    const std::string w = where + ": sonar_ring";
    if (!sj.is_object()) throw Error(w + " must be an object");
    const double count = json_number(sj, "count", w);
    if (count < 1 || count > 256 || count != std::floor(count))
      throw Error(w + ": 'count' must be an integer in 1..256");
    const double ring_radius = non_negative(json_number(sj, "radius", w), "radius", w);
    const double z = json_number(sj, "z", w);
    const double first = deg_to_rad(json_number(sj, "first_deg", w));
    SonarSpec s;
    s.cone = deg_to_rad(positive(json_number(sj, "cone_deg", w), "cone_deg", w));
    const double rays = json_number(sj, "cone_rays", w);
    if (rays < 1 || rays > 64 || rays != std::floor(rays))
      throw Error(w + ": 'cone_rays' must be an integer in 1..64");
    s.cone_rays = static_cast<int>(rays);
    s.max_range = positive(json_number(sj, "max_range", w), "max_range", w);
    s.range_sigma = non_negative(json_number(sj, "range_sigma", w), "range_sigma", w);
    for (int i = 0; i < static_cast<int>(count); ++i) {
      const double a = wrap_angle(first + 2.0 * std::numbers::pi * i / count);
      s.mount = {ring_radius * std::cos(a), ring_radius * std::sin(a), z, a};
      r.sonars.push_back(s);
    }
  }
  return r;
}

}  // namespace pss
