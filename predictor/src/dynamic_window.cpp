#include "pss/predictor/dynamic_window.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace pss {

namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kTwoPi = 2.0 * std::numbers::pi;
// below this curvature (1/m) an arc is driven as a straight line: over the 3 m horizon the arc
// of radius 1000 m departs from its chord by 4.5 mm
constexpr double kStraightCurvature = 1e-3;
// the footprint never shrinks below this, and shrinks to this much less than the clearance
constexpr double kMinFootprint = 0.05;
constexpr double kContactSlack = 0.005;

// the heading critic: 1 straight at the target, 0 facing away, at the pose after `t` seconds
double heading_score(double v, double omega, double t, const Eigen::Vector2d& target) {
  const Pose2 p = arc_step({}, v, omega, t);
  const double bearing = std::atan2(target.y() - p.y, target.x() - p.x);
  return 1.0 - std::abs(wrap_angle(bearing - p.theta)) / kPi;
}

}  // namespace

DynamicWindow::DynamicWindow(const RobotDescription& robot, DwaParams params)
    : params_(params), footprint_(robot.radius + params.safety_margin), footprint_now_(footprint_) {
  assert(params.v_samples >= 2 && params.omega_samples >= 2 && params.period > 0.0);
  max_point_range_ = params_.clearance_horizon + footprint_;
  // beam directions in the robot frame, once
  for (const auto& laser : robot.lasers) {
    std::vector<Beam> beams;
    for (int i = 0; i < laser.beam_count(); ++i) {
      const double a = laser.mount.theta + laser.beam_angle(i);
      beams.push_back({laser.mount.x, laser.mount.y, std::cos(a), std::sin(a)});
    }
    laser_beams_.push_back(std::move(beams));
  }
  for (const auto& sonar : robot.sonars) {
    sonar_beams_.push_back(
        {sonar.mount.x, sonar.mount.y, std::cos(sonar.mount.theta), std::sin(sonar.mount.theta)});
  }
  const std::size_t n = static_cast<std::size_t>(params_.v_samples * params_.omega_samples);
  g_.resize(n);
  smoothed_.resize(n);
  dist_.resize(n);
  admissible_.resize(n);
}

void DynamicWindow::add_point(double x, double y) {
  const double range = std::hypot(x, y);
  if (range <= max_point_range_) points_.push_back({x, y, range});
}

void DynamicWindow::finish_points() {
  // nearest first: a search along a curvature stops at the first point that cannot be nearer
  std::sort(points_.begin(), points_.end(),
            [](const Point& a, const Point& b) { return a.range < b.range; });
  // a robot already closer to an obstacle than its margin (localisation, a tight door) may
  // move along it and away, not closer: its footprint shrinks to the clearance it has
  const double nearest = points_.empty() ? footprint_ : points_.front().range;
  footprint_now_ = std::min(footprint_, std::max(kMinFootprint, nearest - kContactSlack));
}

void DynamicWindow::set_obstacles(const SensorReadings& readings) {
  assert(readings.lasers.size() == laser_beams_.size() &&
         readings.sonars.size() == sonar_beams_.size() &&
         "readings of a different robot than the window was built for");
  points_.clear();
  // laser beams: the echo along the beam; sonars: the echo on the acoustic axis
  for (std::size_t l = 0; l < laser_beams_.size(); ++l) {
    const auto& ranges = readings.lasers[l].ranges;
    const auto& beams = laser_beams_[l];
    assert(ranges.size() == beams.size());
    const std::size_t stride = static_cast<std::size_t>(std::max(1, params_.laser_stride));
    for (std::size_t first = 0; first < beams.size(); first += stride) {
      // the nearest echo of the group stands for it: a few cm from the others at the horizon
      std::size_t nearest = first;
      for (std::size_t i = first + 1; i < std::min(first + stride, beams.size()); ++i)
        if (ranges[i] < ranges[nearest]) nearest = i;
      const double r = ranges[nearest];
      const Beam& b = beams[nearest];
      if (std::isfinite(r)) add_point(b.x + r * b.c, b.y + r * b.s);
    }
  }
  for (std::size_t i = 0; i < sonar_beams_.size(); ++i) {
    const double r = readings.sonars[i].range;
    const Beam& b = sonar_beams_[i];
    if (std::isfinite(r)) add_point(b.x + r * b.c, b.y + r * b.s);
  }
  finish_points();
}

void DynamicWindow::set_obstacles(const std::vector<Eigen::Vector2d>& points) {
  points_.clear();
  for (const auto& p : points) add_point(p.x(), p.y());
  finish_points();
}

double DynamicWindow::obstacle_distance(double v, double omega) const {
  const double horizon = params_.clearance_horizon;
  if (v <= 0.0) return horizon;  // turning in place sweeps nothing beyond the footprint
  const double r = footprint_now_, r2 = r * r;
  const double kappa = omega / v;

  // straight line: a point at lateral offset |y| < r is touched after x - sqrt(r^2 - y^2)
  if (std::abs(kappa) < kStraightCurvature) {
    double best = horizon;
    for (const Point& q : points_) {
      // the contact is at least range - r away
      if (q.range - r >= best) break;
      const double x = q.x, y = q.y;
      if (x <= 0.0 || y * y >= r2) continue;
      best = std::min(best, std::max(0.0, x - std::sqrt(r2 - y * y)));
    }
    return best;
  }

  // arc: mirror right turns into left turns; the centre is then (0, R) and the robot travels
  // counter-clockwise from the angle -pi/2 around it. A point at distance rho from the centre
  // lies in the swept band when |rho - R| < r; the footprint first touches it half an angle
  // beta before the point's own angle, cos(beta) = (rho^2 + R^2 - r^2) / (2 rho R).
  const double sign = kappa > 0.0 ? 1.0 : -1.0;
  const double radius = 1.0 / std::abs(kappa);
  const double lo = std::max(0.0, radius - r), lo2 = lo * lo;
  const double hi2 = (radius + r) * (radius + r);
  double best_angle = horizon / radius;
  for (const Point& q : points_) {
    // the path to the contact is no shorter than the straight line to it
    if (q.range - r >= best_angle * radius) break;
    const double qx = q.x, qy = sign * q.y - radius;
    const double rho2 = qx * qx + qy * qy;
    if (rho2 >= hi2 || rho2 <= lo2) continue;
    // the point's angle travelled from the robot, in [0, 2 pi)
    double delta = std::atan2(qy, qx) + 0.5 * kPi;
    if (delta < 0.0) delta += kTwoPi;
    if (delta >= kTwoPi) delta -= kTwoPi;
    const double rho = std::sqrt(rho2);
    const double cos_beta = (rho2 + radius * radius - r2) / (2.0 * rho * radius);
    const double beta = cos_beta <= -1.0 ? kPi : std::acos(std::min(1.0, cos_beta));
    double entry = delta - beta;
    if (entry < 0.0) {
      // already touching: a point ahead stops the robot at once, one behind is being left
      if (delta < kPi)
        entry = 0.0;
      else
        continue;
    }
    best_angle = std::min(best_angle, entry);
  }
  return std::min(horizon, best_angle * radius);
}

bool DynamicWindow::admissible(double v, double omega, double brake) const {
  if (v <= 0.0) return true;  // turning in place sweeps nothing beyond the footprint
  const double free = obstacle_distance(v, omega);
  const double period = params_.period;
  return free >= v * period && v * period + v * v / (2.0 * std::max(brake, 1e-6)) <= free;
}

void DynamicWindow::sample(double lo, double hi, int n, std::vector<double>& out) {
  out.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) out[i] = lo + (hi - lo) * i / (n - 1);
  // make 0 (straight ahead, standing still) a candidate whenever the range holds it
  if (lo < 0.0 && hi > 0.0) {
    const auto nearest = std::min_element(
        out.begin(), out.end(), [](double a, double b) { return std::abs(a) < std::abs(b); });
    *nearest = 0.0;
  }
}

DwaDecision DynamicWindow::decide(double v, double omega,
                                  const std::optional<Eigen::Vector2d>& target,
                                  const DwaLimits& limits) {
  const double period = params_.period;
  const int nv = params_.v_samples, nw = params_.omega_samples;
  DwaDecision d;

  // phase one: the dynamic window, the velocities reachable within one period inside the
  // limits (when the robot is beyond a limit, the closest reachable velocity)
  const double dv = limits.acc_v * period, dw = limits.acc_omega * period;
  const double v_lo = std::max(0.0, v - dv);
  const double v_hi = std::max(v_lo, std::min(v + dv, limits.v_max));
  double w_lo = std::max(omega - dw, -limits.omega_max);
  double w_hi = std::min(omega + dw, limits.omega_max);
  if (w_lo > w_hi) w_lo = w_hi = omega > 0.0 ? omega - dw : omega + dw;
  sample(v_lo, v_hi, nv, vs_);
  sample(w_lo, w_hi, nw, ws_);

  // admissibility and the weighted critics of each candidate
  const double brake = std::max(limits.acc_v, 1e-6);
  for (int i = 0; i < nv; ++i) {
    for (int j = 0; j < nw; ++j) {
      const std::size_t c = static_cast<std::size_t>(i * nw + j);
      const double cv = vs_[i], cw = ws_[j];
      ++d.candidates;
      const double free = obstacle_distance(cv, cw);
      dist_[c] = free;
      admissible_[c] = 0;
      g_[c] = 0.0;
      if (cv > 0.0 && free < cv * period) {
        ++d.rejected_collision;
        continue;
      }
      if (cv > 0.0 && cv * period + cv * cv / (2.0 * brake) > free) {
        ++d.rejected_braking;
        continue;
      }
      admissible_[c] = 1;
      const double heading = target ? heading_score(cv, cw, params_.heading_time, *target) : 0.0;
      const double clearance = free / params_.clearance_horizon;
      const double vel = limits.v_max > 0.0 ? cv / limits.v_max : 0.0;
      g_[c] = params_.heading_weight * heading + params_.clearance_weight * clearance +
              params_.velocity_weight * vel;
    }
  }

  // phase two: sigma smooths G over the grid (inadmissible neighbours count 0), then the best
  // admissible candidate
  const int s = params_.smoothing;
  double best = -1.0;
  std::size_t chosen = 0;
  for (int i = 0; i < nv; ++i) {
    for (int j = 0; j < nw; ++j) {
      const std::size_t c = static_cast<std::size_t>(i * nw + j);
      if (!admissible_[c]) continue;
      double sum = 0.0;
      int count = 0;
      for (int a = std::max(0, i - s); a <= std::min(nv - 1, i + s); ++a) {
        for (int b = std::max(0, j - s); b <= std::min(nw - 1, j + s); ++b) {
          sum += g_[static_cast<std::size_t>(a * nw + b)];
          ++count;
        }
      }
      smoothed_[c] = sum / count;
      if (smoothed_[c] > best) {
        best = smoothed_[c];
        chosen = c;
      }
    }
  }

  // nothing admissible: brake as hard as allowed along the current curvature
  if (best < 0.0) {
    d.outcome = DwaDecision::Outcome::brake;
    d.v = v_lo;
    d.omega = v > 0.0 ? std::clamp(omega * v_lo / v, w_lo, w_hi) : std::clamp(0.0, w_lo, w_hi);
    d.clearance = obstacle_distance(v, omega);
    return d;
  }
  d.v = vs_[chosen / nw];
  d.omega = ws_[chosen % nw];
  d.score = best;
  d.clearance = dist_[chosen];
  d.outcome = d.v > 0.0        ? DwaDecision::Outcome::drive
              : d.omega != 0.0 ? DwaDecision::Outcome::rotate
                               : DwaDecision::Outcome::stop;
  return d;
}

}  // namespace pss
