#include "pss/predictor/rollout_control.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <limits>
#include <numbers>

#include "pss/predictor/flow_map.hpp"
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
// a plan ending this near the sync's goal ends at it (a ROS plan ends at the goal; a plan cut
// short by its length does not)
constexpr double kPlanEndsAtGoal = 0.5;  // m

}  // namespace

void RoutePursuit::reset(const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& path) {
  points_.assign(1, from);
  for (const Eigen::Vector2d& q : path)
    if ((q - points_.back()).norm() > 1e-9) points_.push_back(q);
  along_.assign(1, 0.0);
  for (std::size_t i = 1; i < points_.size(); ++i)
    along_.push_back(along_.back() + (points_[i] - points_[i - 1]).norm());
  progress_ = 0.0;
  segment_ = 0;
}

Eigen::Vector2d RoutePursuit::at(double along) const {
  if (points_.size() == 1 || along <= 0.0) return points_.front();
  if (along >= along_.back()) return points_.back();
  const auto hi = std::upper_bound(along_.begin(), along_.end(), along);
  const std::size_t j = static_cast<std::size_t>(hi - along_.begin());
  const double f = (along - along_[j - 1]) / (along_[j] - along_[j - 1]);
  return points_[j - 1] + f * (points_[j] - points_[j - 1]);
}

Eigen::Vector2d RoutePursuit::pursue(const Eigen::Vector2d& p, double lookahead) {
  // the nearest point of the segments from the progress on, within reach
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = segment_; i + 1 < points_.size() && along_[i] <= progress_ + kReach; ++i) {
    const Eigen::Vector2d d = points_[i + 1] - points_[i];
    const double f = std::clamp((p - points_[i]).dot(d) / d.squaredNorm(), 0.0, 1.0);
    const double along = std::max(progress_, along_[i] + f * d.norm());
    const double miss = (at(along) - p).squaredNorm();
    if (miss < best) {
      best = miss;
      progress_ = along;
      segment_ = i;
    }
  }
  return at(progress_ + lookahead);
}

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
  flow_ = params_.flow ? start.flow : nullptr;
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

  // the robot's own plan, its end the goal unless the sync's goal lies beyond it; else the goal,
  // as the planner reaches it
  route_.clear();
  beyond_route_.reset();
  const Eigen::Vector2d at(m.pose.x, m.pose.y);
  const bool goal = m.goal && start.trust != GoalTrust::none;
  if (!m.path.empty()) {
    route_.reset(at, m.path);
    goal_ = route_.end();
    if (goal && (*m.goal - route_.end()).norm() > kPlanEndsAtGoal) beyond_route_ = m.goal;
  } else if (goal) {
    plan_to(*m.goal, at);
    // a robot driving away from the way to its goal is not driving the shortest way there: the
    // goal says nothing of its way until it turns to it
    if (value_function_ && start.trust == GoalTrust::while_headed &&
        std::abs(m.v) >= params_.driving_speed) {
      if (const auto t = planner_.target(*value_function_, at, params_.goal_gate_reach)) {
        const double heading = m.v >= 0.0 ? m.pose.theta : m.pose.theta + std::numbers::pi;
        const Eigen::Vector2d d = *t - at;
        if (d.norm() > 1e-6 &&
            std::abs(std::remainder(std::atan2(d.y(), d.x()) - heading, 2.0 * std::numbers::pi)) >
                params_.goal_gate) {
          value_function_.reset();
          goal_.reset();
        }
      }
    }
  }
  // standing at its goal: it leaves that stop as the stream has shown robots leave them (without
  // a goal, standing where it is: it stays and leaves as robots without one do)
  departure_.reset();
  departure_from_.reset();
  const bool stands = std::abs(m.v) < params_.driving_speed;
  if (stands && (!goal_ || (at - *goal_).norm() <= SpeedProfile::kJitterMost))
    drives_to_goal_ = false;
  if (params_.depart && !drives_to_goal_) {
    departure_ = profile.departure(cruise_, params_);
    if (departure_) departure_heading_ = m.pose.theta + m.omega * departure_->turn;
  }
  // no goal: keep the sync's heading, at its speed relaxing to the cruise speed as with one
  if (!goal_) {
    heading_ = Eigen::Vector2d(std::cos(m.pose.theta), std::sin(m.pose.theta));
    at_goal_ = !drives_to_goal_;
  }
  target_ = next_target(at, on_path_);
}

void RolloutControl::plan_to(const Eigen::Vector2d& goal, const Eigen::Vector2d& from) {
  // (a goal outside the grid counts as none)
  try {
    value_function_ = planner_.value_function(goal, from);
    const Eigen::Vector2d& snapped = value_function_->goal();
    goal_ = (snapped - goal).norm() <= world_.grid().cell_size() ? goal : snapped;
  } catch (const Error&) {
    value_function_.reset();
  }
}

std::optional<Eigen::Vector2d> RolloutControl::next_target(const Eigen::Vector2d& p,
                                                           bool& on_path) {
  on_path = false;
  if (!route_.empty()) {
    const Eigen::Vector2d t = route_.pursue(p, lookahead_);
    // at the plan's end with the goal beyond it, the planner takes over from here
    if (!(beyond_route_ && route_.left() <= lookahead_)) {
      on_path = planner_.line_of_sight(p, t);
      return t;
    }
    route_.clear();
    goal_.reset();
    plan_to(*beyond_route_, p);
    beyond_route_.reset();
  }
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
  if (heading_) {
    // where robots drive a look-ahead on, turning the way they went
    if (flow_ != nullptr) {
      const double heading = std::atan2(heading_->y(), heading_->x());
      if (const auto d = flow_->direction(p + lookahead_ * *heading_, heading, params_.flow_turn))
        heading_ = Eigen::Vector2d(std::cos(*d), std::sin(*d));
    }
    return p + kFarAway * *heading_;
  }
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

  // speed: the sync's, relaxing to the cruise speed (departing from a stop: the speed learned
  // for that); the goal in sight: no faster than stopping at it allows
  double v = departure_from_ ? sync_speed_
                             : cruise_ + (sync_speed_ - cruise_) * std::exp(-t / speed_time_);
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
