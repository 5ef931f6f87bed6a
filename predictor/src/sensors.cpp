#include "pss/predictor/sensors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "pss/predictor/world.hpp"

namespace pss {

namespace {
constexpr float kNoEcho = std::numeric_limits<float>::infinity();
}

SensorSimulator::SensorSimulator(const World& world) : world_(world) {
  const RobotDescription& robot = world.robot();
  std::size_t total = 0;
  for (const auto& laser : robot.lasers) {
    Fan fan;
    for (int i = 0; i < laser.beam_count(); ++i) {
      const double a = laser.mount.theta + laser.beam_angle(i);
      fan.cos_a.push_back(static_cast<float>(std::cos(a)));
      fan.sin_a.push_back(static_cast<float>(std::sin(a)));
    }
    total += fan.cos_a.size();
    laser_fans_.push_back(std::move(fan));
  }
  // a sonar cone is cast as a horizontal fan of rays across its opening, both edges included
  for (const auto& sonar : robot.sonars) {
    Fan fan;
    for (int i = 0; i < sonar.cone_rays; ++i) {
      const double f = sonar.cone_rays == 1 ? 0.0 : double(i) / (sonar.cone_rays - 1) - 0.5;
      const double a = sonar.mount.theta + f * sonar.cone;
      fan.cos_a.push_back(static_cast<float>(std::cos(a)));
      fan.sin_a.push_back(static_cast<float>(std::sin(a)));
    }
    total += fan.cos_a.size();
    sonar_fans_.push_back(std::move(fan));
  }
  rays_.resize(total);
  hits_.resize(total);
}

SensorReadings SensorSimulator::scan(const Pose2& pose, Rng* rng) {
  SensorReadings out;
  scan(pose, rng, out);
  return out;
}

namespace {

// the triangle index that marks a hit on a dynamic obstacle
constexpr std::uint32_t kObstacleHit = RayHit::kNone - 1;

// nearest hit of a horizontal ray with vertical cylinders (the ray is in the plane)
void cast_obstacles(const Ray& ray, std::span<const DynamicObstacle> obstacles, RayHit& hit) {
  const Eigen::Vector2d o = ray.origin.head<2>().cast<double>();
  const Eigen::Vector2d d = ray.direction.head<2>().cast<double>();
  for (const auto& ob : obstacles) {
    const Eigen::Vector2d m = o - ob.center;
    const double b = m.dot(d);
    const double c = m.squaredNorm() - ob.radius * ob.radius;
    const double disc = b * b - c;
    if (disc < 0.0) continue;
    const double t = -b - std::sqrt(disc);
    if (t < 0.0 || t >= hit.distance || t > ray.max_range) continue;
    hit.distance = static_cast<float>(t);
    hit.triangle = kObstacleHit;
    const Eigen::Vector2d n = (m + t * d).normalized();
    hit.normal = {static_cast<float>(n.x()), static_cast<float>(n.y()), 0.0f};
  }
}

}  // namespace

void SensorSimulator::scan(const Pose2& pose, Rng* rng, SensorReadings& out,
                           std::span<const DynamicObstacle> obstacles) {
  const RobotDescription& robot = world_.robot();
  const float c = static_cast<float>(std::cos(pose.theta)),
              s = static_cast<float>(std::sin(pose.theta));
  const float px = static_cast<float>(pose.x), py = static_cast<float>(pose.y);

  // lay out every ray of every sensor in world coordinates
  std::size_t k = 0;
  auto add_fan = [&](const SensorMount& m, const Fan& fan, double max_range) {
    const Eigen::Vector3f origin(px + c * float(m.x) - s * float(m.y),
                                 py + s * float(m.x) + c * float(m.y), float(m.z));
    for (std::size_t i = 0; i < fan.cos_a.size(); ++i, ++k) {
      rays_[k].origin = origin;
      rays_[k].direction = {c * fan.cos_a[i] - s * fan.sin_a[i],
                            s * fan.cos_a[i] + c * fan.sin_a[i], 0.0f};
      rays_[k].max_range = static_cast<float>(std::min(max_range, range_limit_));
    }
  };
  for (std::size_t l = 0; l < robot.lasers.size(); ++l)
    add_fan(robot.lasers[l].mount, laser_fans_[l], robot.lasers[l].max_range);
  for (std::size_t i = 0; i < robot.sonars.size(); ++i)
    add_fan(robot.sonars[i].mount, sonar_fans_[i], robot.sonars[i].max_range);
  world_.ray_scene().cast(rays_, hits_);
  if (!obstacles.empty()) {
    for (std::size_t i = 0; i < rays_.size(); ++i) cast_obstacles(rays_[i], obstacles, hits_[i]);
  }

  // lasers: the exact distance, plus Gaussian range noise
  k = 0;
  out.lasers.resize(robot.lasers.size());
  for (std::size_t l = 0; l < robot.lasers.size(); ++l) {
    const LaserSpec& spec = robot.lasers[l];
    LaserScan& scan = out.lasers[l];
    const int n = spec.beam_count();
    scan.name = spec.name;
    scan.angles.resize(n);
    scan.ranges.resize(n);
    for (int i = 0; i < n; ++i, ++k) {
      scan.angles[i] = static_cast<float>(spec.beam_angle(i));
      float r = hits_[k].hit() ? hits_[k].distance : kNoEcho;
      if (rng != nullptr && std::isfinite(r)) {
        r = std::clamp(static_cast<float>(r + rng->normal(0.0, spec.range_sigma)), 0.0f,
                       static_cast<float>(spec.max_range));
      }
      scan.ranges[i] = r;
    }
  }

  // sonars: the nearest echo across the cone; with noise, a surface hit at angle alpha to the
  // acoustic axis reflects the beam away with P(r | alpha, d) (paper 3.4). One draw per reading
  // decides for every ray, so rays that hit the same wall reflect together.
  out.sonars.resize(robot.sonars.size());
  for (std::size_t i = 0; i < robot.sonars.size(); ++i) {
    const SonarSpec& spec = robot.sonars[i];
    const double axis_angle = pose.theta + spec.mount.theta;
    const Eigen::Vector3f axis(static_cast<float>(std::cos(axis_angle)),
                               static_cast<float>(std::sin(axis_angle)), 0.0f);
    const double u = rng != nullptr ? rng->uniform() : 1.0;
    float best = kNoEcho;
    for (int r = 0; r < spec.cone_rays; ++r, ++k) {
      const RayHit& hit = hits_[k];
      if (!hit.hit() || hit.distance >= best) continue;
      if (rng != nullptr) {
        const double alpha =
            std::acos(std::clamp(-static_cast<double>(axis.dot(hit.normal)), -1.0, 1.0));
        const double p =
            hit.triangle == kObstacleHit
                ? 0.0
                : world_.material_of(hit.triangle).sonar.probability(alpha, hit.distance);
        if (u < p) continue;  // specular reflection: this surface returns no echo
      }
      best = hit.distance;
    }
    if (rng != nullptr && std::isfinite(best)) {
      best = static_cast<float>(best + rng->normal(0.0, spec.range_sigma));
      best = std::clamp(best, 0.0f, static_cast<float>(spec.max_range));
    }
    out.sonars[i].range = best;
  }
}

}  // namespace pss
