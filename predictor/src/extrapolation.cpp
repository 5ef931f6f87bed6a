#include "pss/predictor/extrapolation.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

PredictedState Extrapolator::predict(double t) {
  assert(synced() && "predict() before sync()");
  const double since = t - sync_->stamp;
  RobotState s = sync_->state();
  s.pose.theta = wrap_angle(s.pose.theta);
  if (since <= 0.0) return {t, s.pose, s.v, s.omega, since, {}};

  // the paper's extrapolation: one closed-form arc of the constant motion vector
  if (!params_.use_acceleration)
    return {t, arc_step(s.pose, s.v, s.omega, since), s.v, s.omega, since, {}};

  // the 3.1 iterative scheme with the sync's accelerations, clamped to the limits
  const auto steps = static_cast<std::int64_t>(std::floor(since / params_.step));
  for (std::int64_t k = 0; k < steps; ++k)
    s = step_motion(s, sync_->acceleration, params_.step, params_.limits);
  const double rest = since - static_cast<double>(steps) * params_.step;
  if (rest > 0.0) s = step_motion(s, sync_->acceleration, rest, params_.limits);
  return {t, s.pose, s.v, s.omega, since, {}};
}

namespace {

// the point of segment a-b nearest to p, as the fraction along it
double project(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  return len2 > 0.0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
}

}  // namespace

PursuitPredictor::PursuitPredictor(const World& world, const ValueIterationPlanner& planner,
                                   PursuitParams params)
    : RolloutPredictor(world.robot().limits, params.step), planner_(planner), params_(params) {}

void PursuitPredictor::begin(const SyncMessage& m) {
  path_.clear();
  segment_ = 0;
  at_goal_ = false;
  speed_ = std::abs(m.v);
  // the robot's own plan when it sends one (its planner made it: not planned again)
  if (!m.path.empty()) {
    path_.push_back({m.pose.x, m.pose.y});
    path_.insert(path_.end(), m.path.begin(), m.path.end());
    return;
  }
  if (!m.goal) return;
  // a goal outside the grid or out of reach leaves the extrapolation
  try {
    auto plan = planner_.plan({m.pose.x, m.pose.y}, *m.goal);
    if (plan.reachable && plan.path.size() >= 2) path_ = std::move(plan.path);
  } catch (const Error&) {
  }
}

Acceleration PursuitPredictor::command(const RobotState& s, std::int64_t) {
  if (path_.empty()) return {};  // constant (v, omega): the extrapolation's arc
  const DriveLimits& lim = limits();
  const Eigen::Vector2d p(s.pose.x, s.pose.y);
  const std::size_t last = path_.size() - 1;

  // the nearest of the next few segments (progress only forwards)
  double best = std::numeric_limits<double>::infinity();
  std::size_t nearest = segment_;
  for (std::size_t i = segment_; i < std::min(last, segment_ + 4); ++i) {
    const double f = project(p, path_[i], path_[i + 1]);
    const double d = (path_[i] + f * (path_[i + 1] - path_[i]) - p).squaredNorm();
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  segment_ = nearest;

  // walk the path from the projection: the pursued point and the distance left to the goal
  const double f = project(p, path_[segment_], path_[segment_ + 1]);
  Eigen::Vector2d at = path_[segment_] + f * (path_[segment_ + 1] - path_[segment_]);
  Eigen::Vector2d look = path_[last];
  double remaining = 0.0;
  bool found = false;
  for (std::size_t i = segment_ + 1; i <= last; ++i) {
    const double len = (path_[i] - at).norm();
    if (!found && remaining + len >= params_.lookahead) {
      look = at + (params_.lookahead - remaining) / std::max(len, 1e-12) * (path_[i] - at);
      found = true;
    }
    remaining += len;
    at = path_[i];
  }
  if (remaining <= params_.goal_tolerance) at_goal_ = true;

  // pure pursuit: the arc through the pursued point, at the sync's speed, braking for the goal
  const double v_target = at_goal_ ? 0.0 : std::min(speed_, std::sqrt(2.0 * lim.acc_v * remaining));
  const Eigen::Vector2d to = look - p;
  const double alpha = wrap_angle(std::atan2(to.y(), to.x()) - s.pose.theta);
  const double kappa = 2.0 * std::sin(alpha) / std::max(to.norm(), 1e-3);
  const double w_target = std::clamp(v_target * kappa, -lim.omega_max, lim.omega_max);
  const double dt = step_dt();
  return {std::clamp((v_target - s.v) / dt, -lim.acc_v, lim.acc_v),
          std::clamp((w_target - s.omega) / dt, -lim.acc_omega, lim.acc_omega)};
}

}  // namespace pss
