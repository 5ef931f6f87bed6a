#include "pss/predictor/rollout_control.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/world.hpp"

namespace pss {

namespace {

constexpr double kFarAway = 100.0;    // metres: a target "far along the heading"
constexpr double kStuckSlack = 1e-9;  // s: decisions counted by their period, not rounded off
constexpr double kMostSlowFrom = 80.0 * std::numbers::pi / 180.0;
// the goal counts as in sight when the planner's target is this close to it
constexpr double kGoalInSight = 0.1;  // m

}  // namespace

RolloutControl::RolloutControl(const World& world, const ValueIterationPlanner& planner,
                               const PssParams& params)
    : world_(world),
      planner_(planner),
      params_(params),
      steps_per_decision_(std::max<std::int64_t>(1, std::llround(params.dwa.period / params.step))),
      window_(world.robot(), params.dwa) {
  assert(std::abs(steps_per_decision_ * params.step - params.dwa.period) < 1e-9 &&
         "the odometry step must divide the decision period");
}

RolloutControl::~RolloutControl() = default;

void RolloutControl::begin(const SyncMessage& m, const RolloutStart& start,
                           const SpeedProfile& profile) {
  limits_ = start.limits;
  dwa_limits_ = start.window;
  cruise_ = start.cruise;
  speed_time_ = start.speed_time;
  lookahead_ = start.lookahead;
  at_goal_ = false;
  blocked_ = 0;
  value_function_.reset();
  goal_.reset();
  heading_.reset();
  decision_ = {};
  acc_ = {};
  arrived_.reset();
  drives_to_goal_ = true;
  sync_speed_ = std::clamp(m.v, 0.0, limits_.v_max);
  sync_turn_ = std::clamp(m.omega, -limits_.omega_max, limits_.omega_max);
  // a sync driving or turning faster than the learned limits keeps its own (this leg's)
  if (std::abs(m.v) >= params_.driving_speed)
    dwa_limits_.v_max = std::max(dwa_limits_.v_max, sync_speed_);
  dwa_limits_.omega_max = std::max(dwa_limits_.omega_max, std::abs(sync_turn_));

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
  // standing at its goal: it leaves that stop as the stream has shown robots leave them
  departure_.reset();
  departure_from_.reset();
  if (goal_ && std::abs(m.v) < params_.driving_speed &&
      (Eigen::Vector2d(m.pose.x, m.pose.y) - *goal_).norm() <= SpeedProfile::kJitterMost)
    drives_to_goal_ = false;
  if (params_.depart && !drives_to_goal_) {
    departure_ = profile.departure(cruise_, params_);
    if (departure_) departure_heading_ = m.pose.theta + m.omega * departure_->turn;
  }
  // no goal: keep the sync's heading at the sync's speed
  if (!goal_) {
    heading_ = Eigen::Vector2d(std::cos(m.pose.theta), std::sin(m.pose.theta));
    dwa_limits_.v_max = sync_speed_;
  }
  target_ = next_target({m.pose.x, m.pose.y}, on_path_);
}

std::optional<Eigen::Vector2d> RolloutControl::next_target(const Eigen::Vector2d& p,
                                                         bool& on_path) const {
  on_path = false;
  if (value_function_) {
    const auto lookahead = params_.follow ? std::optional<double>(lookahead_) : std::nullopt;
    if (auto t = planner_.target(*value_function_, p, lookahead)) {
      on_path = true;
      return t;
    }
    return goal_;  // no path from here: head for the goal, the window keeps it clear
  }
  if (heading_ && departure_from_) {
    // leaving a stop: the ray from it along the heading it leaves in, pursued
    const double along = std::max(0.0, (p - *departure_from_).dot(*heading_));
    return *departure_from_ + (along + lookahead_) * *heading_;
  }
  if (heading_) return p + kFarAway * *heading_;
  return std::nullopt;
}

double RolloutControl::turn_slowing(double bearing_error) const {
  // slow_from within [0, 80 degrees]: beyond 90 its cosine would turn the speed negative
  const double from = std::clamp(params_.slow_from, 0.0, kMostSlowFrom);
  return std::min(1.0, std::max(0.0, std::cos(bearing_error)) / std::cos(from));
}

std::pair<double, double> RolloutControl::desired(const RobotState& s, std::int64_t k) const {
  const double t = static_cast<double>(k) * params_.step;
  const DriveLimits& lim = limits_;
  const Eigen::Vector2d p(s.pose.x, s.pose.y);

  // speed: the sync's, relaxing to the cruise speed (without a goal: the sync's); the goal in
  // sight: no faster than stopping at it allows
  double v =
      heading_ ? sync_speed_ : cruise_ + (sync_speed_ - cruise_) * std::exp(-t / speed_time_);
  if (goal_ && target_ && (*target_ - *goal_).norm() < kGoalInSight) {
    const double to_stop = std::max(0.0, (p - *goal_).norm() - 0.5 * params_.goal_tolerance);
    v = std::min(v, std::sqrt(2.0 * lim.acc_v * to_stop));
  }

  // steering: the sync's turn rate fading into the arc through the pursued point (turning on
  // the spot towards a point behind), slower into turns
  double omega_path = 0.0, slow = 1.0;
  if (target_) {
    const Eigen::Vector2d rf = to_robot_frame(s.pose, *target_);
    const double d = rf.norm(), alpha = std::atan2(rf.y(), rf.x());
    if (d > 1e-6) {
      const double turn = dwa_limits_.omega_max;
      omega_path = std::abs(alpha) > 0.5 * std::numbers::pi
                       ? std::copysign(turn, alpha)
                       : std::clamp(std::max(v, params_.driving_speed) * 2.0 * std::sin(alpha) / d,
                                    -turn, turn);
      if (params_.slow_in_turns) slow = turn_slowing(alpha);
    }
  }
  const double w = std::exp(-t / params_.steer_time);
  return {std::min(v * (w + (1.0 - w) * slow), lim.v_max), w * sync_turn_ + (1.0 - w) * omega_path};
}

std::optional<Acceleration> RolloutControl::at_stop(const RobotState& s, std::int64_t k) {
  // between decisions the commanded accelerations hold
  if (k % steps_per_decision_ != 0) return acc_;
  const double period = params_.dwa.period;
  const DriveLimits& lim = limits_;
  const Eigen::Vector2d p(s.pose.x, s.pose.y);

  // at the goal it stops and stays, or, at a stop when synced, leaves it when robots leave them:
  // along the heading it turns to, as without a goal
  const double t = static_cast<double>(k) * params_.step;
  if (goal_ && !at_goal_ && (p - *goal_).norm() <= params_.goal_tolerance) {
    at_goal_ = true;
    // driven to (a sync standing at its goal leaves it, or not, as the stream has shown)
    if (drives_to_goal_) arrived_ = t;
  }
  if (at_goal_ && departure_ && t >= std::max(departure_->wait, departure_->turn)) {
    heading_ = Eigen::Vector2d(std::cos(departure_heading_), std::sin(departure_heading_));
    departure_from_ = p;
    sync_speed_ = dwa_limits_.v_max = departure_->speed;
    goal_.reset();
    value_function_.reset();
    departure_.reset();
    at_goal_ = false;
  }
  if (at_goal_) {
    // (a robot about to leave turns on as the sync showed it turning, for the time learned)
    const double turn = departure_ && t < departure_->turn ? sync_turn_ : 0.0;
    decision_ = {};
    acc_ = {std::clamp(-s.v / period, -lim.acc_v, lim.acc_v),
            std::clamp((turn - s.omega) / period, -lim.acc_omega, lim.acc_omega)};
    return acc_;
  }

  return std::nullopt;
}

Acceleration RolloutControl::decide(const RobotState& s, std::int64_t k,
                                    const SensorReadings& readings) {
  const double period = params_.dwa.period;
  const DriveLimits& lim = limits_;
  const Eigen::Vector2d p(s.pose.x, s.pose.y);

  // re-take the planner's target from the sensors' view
  window_.set_obstacles(readings);
  target_ = next_target(p, on_path_);

  // the robot's own motion bent towards the plan, within a period's accelerations, when the
  // dynamic window admits it
  bool may_unstick = false;
  if (params_.follow) {
    auto [v, omega] = desired(s, k);
    v = std::max(0.0, std::clamp(v, s.v - lim.acc_v * period, s.v + lim.acc_v * period));
    omega = std::clamp(omega, s.omega - lim.acc_omega * period, s.omega + lim.acc_omega * period);
    // (only towards a point of the planner's path: in line of sight of the robot, clear of the
    // map's obstacles grown by its radius)
    may_unstick = v > 0.0 && on_path_ && params_.unstick_time > 0.0;
    const bool free = window_.admissible(v, omega, lim.acc_v);
    if (free) blocked_ = 0;
    // the window has not let the robot drive (it braked, stood or turned on the spot) for
    // unstick_time while the plan's command drives on: that command (the real robot got through)
    const bool stuck = static_cast<double>(blocked_) * period >= params_.unstick_time - kStuckSlack;
    if (free || (may_unstick && stuck)) {
      decision_ = {};
      decision_.v = v;
      decision_.omega = omega;
      decision_.outcome = v > 0.0 ? DwaDecision::Outcome::drive : DwaDecision::Outcome::rotate;
      acc_ = {(v - s.v) / period, (omega - s.omega) / period};
      return acc_;
    }
  }

  // otherwise the dynamic window's choice among the admissible velocities
  DwaLimits window_limits = dwa_limits_;
  if (goal_ && target_ && (*target_ - *goal_).norm() < 0.5 * params_.goal_tolerance) {
    // the goal in sight: no faster than stopping at it allows
    window_limits.v_max =
        std::min(window_limits.v_max, std::sqrt(2.0 * lim.acc_v * (p - *goal_).norm()));
  }
  std::optional<Eigen::Vector2d> target_rf;
  if (target_) target_rf = to_robot_frame(s.pose, *target_);
  if (target_rf && params_.slow_in_turns) {
    const double error = std::atan2(target_rf->y(), target_rf->x());
    window_limits.v_max *= turn_slowing(error);
  }
  decision_ = window_.decide(s.v, s.omega, target_rf, window_limits);
  blocked_ = may_unstick && decision_.v <= 0.0 ? blocked_ + 1 : 0;
  acc_ = {(decision_.v - s.v) / period, (decision_.omega - s.omega) / period};
  return acc_;
}

}  // namespace pss
