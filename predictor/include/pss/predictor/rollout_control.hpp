// How a PSS rollout decides (paper 3.2, 3.3): the robot's own motion, bent towards the plan.
// Right after a sync the robot keeps what it was doing — its speed and turn rate — and hands over
// to following the plan as the real robot does: its turn rate fades (steer_time) into the arc
// through the path's point a look-ahead distance on, and its speed relaxes to its cruise speed at
// the rate the stream has shown (speed_profile.hpp), slower into sharp turns, no faster than
// stopping at the goal allows. That command is taken when the dynamic window admits it (the robot
// cannot reach an obstacle of its simulated sensor readings within a period and can stop before
// one); otherwise the window's objective G = sigma(alpha heading + beta dist + gamma vel) chooses
// among the admissible velocities, as in the paper. A window that has not let the robot drive for
// unstick_time while the command towards a point of the planner's path drives on (a door narrower
// than the footprint and its safety margin, a passage the map's noise narrows: the real robot got
// through) gives way to that command until it admits one again; never towards a goal the planner
// has no path to, nor along a departure's ray. Without a goal it keeps the sync's heading and
// speed, the window slowing it before walls and steering round them, and turns where robots
// were seen turning (flow_map.hpp): at each decision its heading becomes the direction robots
// drove in a look-ahead on, of those within flow_turn of it.
//
// A sync that carries the robot's own plan (`path`: its planner made it, so it is not planned
// again) has that plan followed in place of the planner's path: the point a look-ahead on from the
// nearest point of the plan is pursued, the window avoiding what is in the way, and the command
// given way to only where that point is in line of sight through the planner's free cells (a plan
// through a wall is followed where it can be). Its end is the goal, unless the sync's goal lies
// beyond it: then the planner takes over there.
//
// Within the tolerance of its goal the robot stops and stays, unless it was standing at its goal
// when synced and the stream has shown how it leaves its stops (SpeedProfile::departure): then it
// turns on at the sync's turn rate for the time learned, and once that turn and the median stay
// are over leaves along the heading the turn gives it (the ray from the stop, pursued as the path
// is, the window keeping it clear) at the speed learned.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <utility>
#include <vector>

#include "pss/predictor/dynamic_window.hpp"
#include "pss/predictor/pss_params.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/speed_profile.hpp"
#include "pss/predictor/sync_message.hpp"

namespace pss {

class FlowMap;
class World;
class ValueFunction;
class ValueIterationPlanner;
struct SensorReadings;

// What the stream has taught for a rollout from one sync.
struct RolloutStart {
  DriveLimits limits;   // the motion model's: the data sheet's, widened where the stream shows more
  DwaLimits window;     // the dynamic window's: the learned cruise speed and turn rate
  double cruise = 0.0;  // m/s
  double speed_time = 1.0;            // s: the sync's speed relaxes to the cruise speed this fast
  double lookahead = 1.5;             // m: the path point steered for
  GoalTrust trust = GoalTrust::full;  // in the sync's goal (its plan is trusted whatever this says)
  const FlowMap* flow = nullptr;      // where robots drive, for a rollout without a goal
};

// A polyline pursued from its point nearest the robot, that point only ever moving on.
class RoutePursuit {
 public:
  void reset(const Eigen::Vector2d& from, const std::vector<Eigen::Vector2d>& path);
  void clear() { points_.clear(); }
  bool empty() const { return points_.empty(); }
  // the point `lookahead` metres on from the route's point nearest p (among those at most
  // `kReach` metres on from the last), which becomes the progress made
  Eigen::Vector2d pursue(const Eigen::Vector2d& p, double lookahead);
  double left() const { return along_.empty() ? 0.0 : along_.back() - progress_; }  // metres
  const Eigen::Vector2d& end() const { return points_.back(); }

 private:
  Eigen::Vector2d at(double along) const;  // the route's point `along` metres on
  static constexpr double kReach = 3.0;    // m: how far on the nearest point is looked for
  std::vector<Eigen::Vector2d> points_;
  std::vector<double> along_;  // metres from the first point to each
  double progress_ = 0.0;
  std::size_t segment_ = 0;  // the segment the progress lies on
};

class RolloutControl {
 public:
  // `world` and `planner` (built on it) are shared, read-only, and must outlive the control, as
  // must `params`
  RolloutControl(const World& world, const ValueIterationPlanner& planner, const PssParams& params);
  ~RolloutControl();

  // A rollout from `m`: its goal planned; standing at its goal, it leaves as `profile` shows
  // robots leaving their stops.
  void begin(const SyncMessage& m, const RolloutStart& start, const SpeedProfile& profile);

  // Grid step k's accelerations from s, in two parts so that the sensors are simulated only when
  // they are needed: at_stop() answers between decisions and at the goal (none: decide), and
  // decide() from the sensors' readings at s otherwise.
  std::optional<Acceleration> at_stop(const RobotState& s, std::int64_t k);
  Acceleration decide(const RobotState& s, std::int64_t k, const SensorReadings& readings);

  // the limits the window drives with, the planner's latest intermediate target (world frame),
  // the last decision, whether the rollout stands at its goal, and when (s after the sync) it
  // reached the goal it drove to
  const DwaLimits& window_limits() const { return dwa_limits_; }
  const std::optional<Eigen::Vector2d>& target() const { return target_; }
  const DwaDecision& last_decision() const { return decision_; }
  bool at_goal() const { return at_goal_; }
  const std::optional<double>& arrived() const { return arrived_; }
  // how far from the robot's origin the window uses its sensors' points (m)
  double point_range() const { return window_.point_range(); }

 private:
  // where to head from p: the plan's point (on_path: in line of sight), the planner's target
  // (on_path: true), else the goal, else far along the sync's heading
  std::optional<Eigen::Vector2d> next_target(const Eigen::Vector2d& p, bool& on_path);
  // the velocities the robot would command k steps after the sync, without obstacles
  std::pair<double, double> desired(const RobotState& s, std::int64_t k) const;
  // the share of the speed kept with `bearing_error` (rad) to the target (slow_in_turns)
  double turn_slowing(double bearing_error) const;
  // the goal `goal` as the planner reaches it from `from` (none outside the grid)
  void plan_to(const Eigen::Vector2d& goal, const Eigen::Vector2d& from);

  const World& world_;
  const ValueIterationPlanner& planner_;
  const PssParams& params_;
  std::int64_t steps_per_decision_;
  DynamicWindow window_;
  // the rollout's state besides the robot's
  DriveLimits limits_;
  DwaLimits dwa_limits_;
  double cruise_ = 0.0, speed_time_ = 1.0, lookahead_ = 0.0;
  std::shared_ptr<const ValueFunction> value_function_;
  std::optional<Eigen::Vector2d> goal_;     // as the planner snapped it
  std::optional<Eigen::Vector2d> heading_;  // no goal: the direction to keep
  const FlowMap* flow_ = nullptr;
  std::optional<Eigen::Vector2d> target_;
  RoutePursuit route_;                           // the sync's own plan, while it is followed
  std::optional<Eigen::Vector2d> beyond_route_;  // the sync's goal, beyond the plan's end
  DwaDecision decision_;
  Acceleration acc_;
  double sync_speed_ = 0.0, sync_turn_ = 0.0;  // the sync's own motion, within the limits
  // a sync at a stop: when the robot leaves it, along which heading, how fast
  std::optional<SpeedProfile::Departure> departure_;
  double departure_heading_ = 0.0;
  std::optional<Eigen::Vector2d> departure_from_;  // the stop it left
  std::optional<double> arrived_;  // s after the sync: the rollout reached the goal it drove to
  bool drives_to_goal_ = true;     // the sync does not stand at its goal
  bool at_goal_ = false;
  bool on_path_ = false;  // target_ is a point of the planner's path
  int blocked_ = 0;       // decisions the window has not let the robot drive as the plan would
};

}  // namespace pss
