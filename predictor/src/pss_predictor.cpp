#include "pss/predictor/pss_predictor.hpp"

#include <algorithm>
#include <bit>
#include <numbers>
#include <cassert>
#include <cmath>
#include <limits>
#include <cstdlib>
#include <string>
#include <vector>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

// the p-quantile of `values` (nearest rank below), which must not be empty
double percentile(std::vector<double> values, double p) {
  const auto k = static_cast<std::size_t>(std::floor(p * static_cast<double>(values.size() - 1)));
  std::nth_element(values.begin(), values.begin() + static_cast<std::ptrdiff_t>(k), values.end());
  return values[k];
}

// a value's robot-frame coordinates
Eigen::Vector2d to_robot_frame(const Pose2& pose, const Eigen::Vector2d& p) {
  const double c = std::cos(pose.theta), s = std::sin(pose.theta);
  const Eigen::Vector2d d = p - Eigen::Vector2d(pose.x, pose.y);
  return {c * d.x() + s * d.y(), -s * d.x() + c * d.y()};
}

// a reproducible seed from what identifies a sync
std::uint64_t seed_of(const SyncMessage& m) {
  return std::bit_cast<std::uint64_t>(m.stamp) ^ (m.seq.value_or(0) * 0x9e3779b97f4a7c15ULL);
}

constexpr double kTurningRate =
    0.05;                           // rad/s: a sync turning at least this fast tells the turn rate
constexpr double kFarAway = 100.0;  // metres: a target "far along the heading"
// speed persistence: pairs of syncs further apart say little; the time constants tried (s)
constexpr double kPersistenceGap = 30.0;
constexpr double kPersistenceCandidates[] = {0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0,
                                             8.0, 12.0, 16.0, 24.0, 32.0, 64.0, 1e9};

}  // namespace

void SpeedProfile::add(const SyncMessage& m) {
  syncs_.push_back({m.stamp, m.pose.x, m.pose.y, std::abs(m.v), std::abs(m.omega)});
  if (syncs_.size() > history_) syncs_.pop_front();
}

double SpeedProfile::cruise_speed(const DriveLimits& limits, const PssParams& p) const {
  // the speeds of the syncs that show the robot driving
  std::vector<double> driving;
  for (const Seen& s : syncs_)
    if (s.v >= p.driving_speed) driving.push_back(s.v);
  double cruise = p.default_speed_fraction * limits.v_max;
  if (driving.size() >= p.min_samples)
    cruise = percentile(std::move(driving), p.speed_percentile);
  else if (!driving.empty())
    cruise = *std::max_element(driving.begin(), driving.end());
  return std::clamp(cruise, p.min_speed_fraction * limits.v_max, limits.v_max);
}

double SpeedProfile::turn_rate(const DriveLimits& limits, const PssParams& p) const {
  // the turn rates of the syncs that show the robot moving or turning
  std::vector<double> moving;
  for (const Seen& s : syncs_)
    if (s.v >= p.driving_speed || s.omega >= kTurningRate) moving.push_back(s.omega);
  double rate = limits.omega_max;
  if (moving.size() >= p.min_samples) rate = percentile(std::move(moving), p.turn_percentile);
  return std::clamp(rate, p.min_turn_fraction * limits.omega_max, limits.omega_max);
}

double SpeedProfile::speed_persistence(double cruise, double fallback, const PssParams& p) const {
  // the pairs of consecutive syncs that drive at both ends: the speed at the first, and the mean
  // speed to the second
  struct Pair {
    double v0, dt, mean;
  };
  std::vector<Pair> pairs;
  for (std::size_t i = 1; i < syncs_.size(); ++i) {
    const Seen& a = syncs_[i - 1];
    const Seen& b = syncs_[i];
    const double dt = b.stamp - a.stamp;
    if (a.v < p.driving_speed || b.v < p.driving_speed || !(dt > 0.0) || dt > kPersistenceGap)
      continue;
    pairs.push_back({a.v, dt, std::hypot(b.x - a.x, b.y - a.y) / dt});
  }
  if (pairs.size() < p.min_samples) return fallback;
  // the time constant of the candidates that predicts those means best
  double best = fallback, best_error = std::numeric_limits<double>::infinity();
  for (double tau : kPersistenceCandidates) {
    double error = 0.0;
    for (const Pair& q : pairs) {
      const double kept = tau * (1.0 - std::exp(-q.dt / tau)) / q.dt;  // share of v0 - cruise
      const double r = q.mean - (cruise + (q.v0 - cruise) * kept);
      error += r * r;
    }
    if (error < best_error) {
      best_error = error;
      best = tau;
    }
  }
  return best;
}

namespace {
PssParams dev_params(PssParams p) {
  const char* env = std::getenv("PSS_DEV");
  if (!env) return p;
  std::string s(env);
  std::size_t i = 0;
  while (i < s.size()) {
    std::size_t j = s.find(',', i);
    if (j == std::string::npos) j = s.size();
    const std::string kv = s.substr(i, j - i);
    const auto eq = kv.find('=');
    const std::string k = kv.substr(0, eq);
    const double v = std::stod(kv.substr(eq + 1));
    if (k == "steer_time") p.steer_time = v;
    else if (k == "speed_time") p.speed_time = v;
    else if (k == "follow_lookahead") p.follow_lookahead = v;
    else if (k == "follow") p.follow = v != 0;
    else if (k == "goal_mode") p.goal_mode = static_cast<int>(v);
    else if (k == "slow_in_turns") p.slow_in_turns = v != 0;
    else if (k == "speed_percentile") p.speed_percentile = v;
    else if (k == "turn_percentile") p.turn_percentile = v;
    else std::abort();
    i = j + 1;
  }
  return p;
}
}  // namespace

PssPredictor::PssPredictor(const World& world, const ValueIterationPlanner& planner,
                           PssParams params_in)
    : RolloutPredictor(world.robot().limits, params_in.step),
      world_(world),
      planner_(planner),
      params_(dev_params(params_in)),
      steps_per_decision_(std::max<std::int64_t>(1, std::llround(params_.dwa.period / params_.step))),
      sensors_(world),
      window_(world.robot(), params_.dwa),
      profile_(params_.history) {
  assert(std::abs(steps_per_decision_ * params_.step - params_.dwa.period) < 1e-9 &&
         "the odometry step must divide the decision period");
}

PssPredictor::~PssPredictor() = default;

void PssPredictor::learn(const SyncMessage& m) {
  profile_.add(m);
  // a new goal: was the robot standing at the old one, or driving on?
  if (previous_ && previous_->goal && m.goal && (*previous_->goal - *m.goal).norm() > 0.5) {
    if (std::abs(previous_->v) >= params_.driving_speed && std::abs(m.v) >= params_.driving_speed) {
      ++waypoint_changes_;
    } else {
      ++stop_changes_;
    }
  }
  previous_ = m;
}

void PssPredictor::begin(const SyncMessage& m) {
  const DriveLimits& lim = limits();
  rng_ = Rng(seed_of(m));
  at_goal_ = false;
  value_function_.reset();
  goal_.reset();
  heading_.reset();
  decision_ = {};
  acc_ = {};
  dwa_limits_ = {profile_.cruise_speed(lim, params_), profile_.turn_rate(lim, params_), lim.acc_v,
                 lim.acc_omega};
  cruise_ = dwa_limits_.v_max;  // the learned cruise speed, before the sync's own
  speed_time_ = params_.speed_time > 0.0 ? params_.speed_time
                                         : profile_.speed_persistence(cruise_, 4.0, params_);
  sync_speed_ = std::clamp(m.v, 0.0, lim.v_max);
  sync_turn_ = std::clamp(m.omega, -lim.omega_max, lim.omega_max);
  if (params_.keep_sync_speed) {
    if (std::abs(m.v) >= params_.driving_speed)
      dwa_limits_.v_max = std::min(std::max(dwa_limits_.v_max, std::abs(m.v)), lim.v_max);
    dwa_limits_.omega_max =
        std::min(std::max(dwa_limits_.omega_max, std::abs(m.omega)), lim.omega_max);
  }

  // the goal, as the planner reaches it (a goal outside the grid counts as none)
  if (m.goal) {
    try {
      value_function_ = planner_.value_function(*m.goal, Eigen::Vector2d(m.pose.x, m.pose.y));
      const Eigen::Vector2d& snapped = value_function_->goal();
      goal_ = (snapped - *m.goal).norm() <= world_.grid().cell_size() ? *m.goal : snapped;
    } catch (const Error&) {
      value_function_.reset();
    }
  }
  // no goal: keep the sync's heading at the sync's speed
  if (!goal_) {
    heading_ = Eigen::Vector2d(std::cos(m.pose.theta), std::sin(m.pose.theta));
    dwa_limits_.v_max = std::min(std::abs(m.v), lim.v_max);
  }
  target_ = next_target({m.pose.x, m.pose.y});
}

std::pair<double, double> PssPredictor::desired(const RobotState& s, std::int64_t k) {
  const double t = static_cast<double>(k) * params_.step;
  const DriveLimits& lim = limits();
  const Eigen::Vector2d p(s.pose.x, s.pose.y);
  // speed: the sync's, relaxing to the cruise speed; no goal: the sync's
  double v = cruise_ + (sync_speed_ - cruise_) * std::exp(-t / speed_time_);
  if (heading_) v = sync_speed_;
  // the goal in sight: no faster than stopping at it allows
  if (goal_ && !goals_are_waypoints() && target_ && (*target_ - *goal_).norm() < 0.1)
    v = std::min(v, std::sqrt(2.0 * lim.acc_v * std::max(0.0, (p - *goal_).norm() - 0.5 * params_.goal_tolerance)));
  // steering for the path: the arc through the pursued point, the sync's turn rate fading
  double omega_path = 0.0;
  double slow = 1.0;
  if (target_) {
    const Eigen::Vector2d rf = to_robot_frame(s.pose, *target_);
    const double d = rf.norm();
    const double alpha = std::atan2(rf.y(), rf.x());
    if (d > 1e-6) {
      const double kappa = 2.0 * std::sin(alpha) / d;
      omega_path = std::abs(alpha) > 0.5 * std::numbers::pi
                       ? std::copysign(dwa_limits_.omega_max, alpha)
                       : std::clamp(std::max(v, 0.05) * kappa, -dwa_limits_.omega_max, dwa_limits_.omega_max);
      if (params_.slow_in_turns) slow = std::max(0.0, std::cos(alpha));
    }
  }
  const double w = std::exp(-t / params_.steer_time);
  const double omega = w * sync_turn_ + (1.0 - w) * omega_path;
  v *= w + (1.0 - w) * slow;
  return {std::min(v, lim.v_max), omega};
}

std::optional<Eigen::Vector2d> PssPredictor::next_target(const Eigen::Vector2d& p) const {
  if (value_function_) {
    if (auto t = planner_.target(*value_function_, p,
                                 params_.follow ? std::optional<double>(params_.follow_lookahead)
                                                : std::nullopt))
      return t;
    return goal_;  // no path from here: head for the goal, the window keeps it clear
  }
  if (heading_) return p + kFarAway * *heading_;
  return std::nullopt;
}

Acceleration PssPredictor::command(const RobotState& s, std::int64_t k) {
  // between decisions the commanded accelerations hold
  if (k % steps_per_decision_ != 0) return acc_;
  const double period = params_.dwa.period;
  const DriveLimits& lim = limits();
  const Eigen::Vector2d p(s.pose.x, s.pose.y);

  // at the goal: a waypoint is passed, the robot driving on along its heading; at a stop it
  // stops there and stays
  if (goal_ && !at_goal_ && (p - *goal_).norm() <= params_.goal_tolerance) {
    if (goals_are_waypoints()) {
      goal_.reset();
      value_function_.reset();
      heading_ = Eigen::Vector2d(std::cos(s.pose.theta), std::sin(s.pose.theta));
    } else {
      at_goal_ = true;
    }
  }
  if (at_goal_) {
    decision_ = {};
    acc_ = {std::clamp(-s.v / period, -lim.acc_v, lim.acc_v),
            std::clamp(-s.omega / period, -lim.acc_omega, lim.acc_omega)};
    return acc_;
  }

  // sense, re-take the planner's target, and let the dynamic window decide
  sensors_.scan(s.pose, params_.sensor_noise ? &rng_ : nullptr, readings_);
  window_.set_obstacles(readings_);
  target_ = next_target(p);
  if (params_.follow) {
    // the robot's own motion fading into following the plan, when it is safe
    auto [v, omega] = desired(s, k);
    // no faster than the accelerations allow within a period
    v = std::clamp(v, s.v - lim.acc_v * period, s.v + lim.acc_v * period);
    omega = std::clamp(omega, s.omega - lim.acc_omega * period, s.omega + lim.acc_omega * period);
    v = std::max(v, 0.0);
    if (window_.admissible(v, omega, lim.acc_v)) {
      decision_ = {};
      decision_.v = v;
      decision_.omega = omega;
      decision_.outcome = v > 0.0 ? DwaDecision::Outcome::drive : DwaDecision::Outcome::rotate;
      acc_ = {(v - s.v) / period, (omega - s.omega) / period};
      return acc_;
    }
  }
  DwaLimits window_limits = dwa_limits_;
  if (goal_ && target_ && !goals_are_waypoints() &&
      (*target_ - *goal_).norm() < 0.5 * params_.goal_tolerance) {
    // the goal in sight: no faster than stopping at it allows
    window_limits.v_max =
        std::min(window_limits.v_max, std::sqrt(2.0 * lim.acc_v * (p - *goal_).norm()));
  }
  std::optional<Eigen::Vector2d> target_rf;
  if (target_) target_rf = to_robot_frame(s.pose, *target_);
  if (target_rf && params_.slow_in_turns) {
    const double error = std::atan2(target_rf->y(), target_rf->x());
    window_limits.v_max *= std::max(0.0, std::cos(error));
  }
  decision_ = window_.decide(s.v, s.omega, target_rf, window_limits);
  acc_ = {(decision_.v - s.v) / period, (decision_.omega - s.omega) / period};
  return acc_;
}

}  // namespace pss
