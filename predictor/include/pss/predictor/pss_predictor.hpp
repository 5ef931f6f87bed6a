// The predictive simulation scheme (paper section 3): between sync messages the robot is
// simulated as the RHINO system drives it. On a sync (3.5) the simulated B21 jumps to the
// message's pose and velocities, takes its goal and gets the planner's intermediate target at
// once (3.3); then it is stepped forward — odometry by the 3.1 scheme every `step` seconds, the
// proximity sensors ray-traced in the 3D model (3.4) and the dynamic window deciding the
// velocities at its rate (3.2) towards the planner's targets, re-taken as it moves — to any
// time asked for. Within the tolerance of its goal the robot stops and stays (a real robot
// dwells at its goal). Without a goal it keeps going along the sync's heading at the sync's
// speed, the dynamic window slowing it before walls and steering round them.
//
// Learning from the stream: real robots drive slower and less regularly than their data
// sheets. Each sync's |v| and |omega| are kept; the median speed of the syncs that drive (blind
// to the time spent standing, robust against the odd spike) is the cruise speed, and a high
// percentile of the turn rates of the syncs that move is the turn-rate limit the dynamic window
// searches, both within the drive's limits. A sync that drives or turns faster than that keeps
// its own speed or turn rate (the robot is cruising at it on this leg). Until the stream has
// shown the robot driving, half the data sheet's speed is assumed.
//
// The rollout is on a fixed grid of steps from the sync (RolloutPredictor): forward queries
// continue it, an earlier query restarts it, and the same syncs and time give the same state.
// Goals: a robot either stops at each goal (a delivery) or is sent along a route whose next
// waypoint is its goal (then the goal changes while it drives). The stream tells which: when
// the goal of a sync differs from the one before, the robot was either standing or driving. As
// long as standing wins, PSS stops at the goal; once driving wins, it drives through it and on
// along its heading until the next sync brings the next waypoint.
//
// Sensors are ideal by default (noise only adds variance to a prediction; with sensor_noise the
// noise is seeded from the sync's stamp and seq, so it is reproducible too).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <utility>
#include <memory>
#include <optional>

#include "pss/predictor/dynamic_window.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/rng.hpp"
#include "pss/predictor/sensors.hpp"

namespace pss {

class World;
class ValueFunction;
class ValueIterationPlanner;

struct PssParams {
  double step = 0.05;           // seconds per odometry step (3.1); divides dwa.period
  DwaParams dwa;                // decisions at 4 Hz
  double goal_tolerance = 0.2;  // metres: within this of its goal the robot stops there
  bool slow_in_turns = true;    // cruise * cos(bearing error to the target), 0 beyond 90 degrees:
                                // slow into turns, turn in place towards a target behind
  bool sensor_noise = false;    // simulate sensor noise (seeded from the sync) or ideal sensors
  // learning from the sync stream
  double speed_percentile = 0.5;        // of |v| over the syncs that drive: the cruise speed
  double turn_percentile = 0.9;         // of |omega| over the syncs that move: the turn rate
  bool keep_sync_speed = true;          // a sync driving or turning faster than that keeps its
                                        // own speed or turn rate
  double driving_speed = 0.05;          // m/s: slower syncs do not tell the cruise speed
  std::size_t min_samples = 3;          // driving syncs needed before the percentile is used
  // the robot's own motion, continued from the sync and fading into following the plan
  double steer_time = 1.0;          // s: the sync's turn rate gives way to the path's this fast
  double speed_time = 0.0;  // s: the sync's speed relaxes to the cruise speed this fast (0: learned)
  double follow_lookahead = 1.5;    // m: the path point steered for
  bool follow = true;               // steer for the path (else the dynamic window's objective)
  int goal_mode = 1;                // 0: every goal is a stop, 1: learned, 2: waypoints
  std::size_t history = 256;            // the most recent syncs learned from
  double default_speed_fraction = 0.5;  // of v_max, until the stream has shown driving
  double min_speed_fraction = 0.1;      // learned limits stay above these fractions of the
  double min_turn_fraction = 0.25;      // data sheet's v_max and omega_max
};

// What the sync stream tells about how the robot really drives.
class SpeedProfile {
 public:
  explicit SpeedProfile(std::size_t history = 256) : history_(history) {}
  void add(const SyncMessage& m);
  // cruise speed and turn-rate limit, within the drive's limits
  double cruise_speed(const DriveLimits& limits, const PssParams& p) const;
  double turn_rate(const DriveLimits& limits, const PssParams& p) const;
  // How long the speed of a sync persists before the robot is back at its cruise speed: the
  // time constant tau of v(t) = cruise + (v_sync - cruise) exp(-t / tau) that best predicts the
  // mean speed between consecutive syncs (their distance over their time apart), over the pairs
  // that drive at both ends; `fallback` until there are min_samples of them.
  double speed_persistence(double cruise, double fallback, const PssParams& p) const;
  std::size_t size() const { return syncs_.size(); }

 private:
  struct Seen {
    double stamp, x, y, v, omega;
  };
  std::size_t history_;
  std::deque<Seen> syncs_;  // the most recent syncs
};

class PssPredictor : public RolloutPredictor {
 public:
  // `world` and `planner` (built on the same world) are shared, read-only, by many predictors
  // and must outlive this one.
  PssPredictor(const World& world, const ValueIterationPlanner& planner, PssParams params = {});
  ~PssPredictor() override;

  std::string_view name() const override { return "pss"; }

  const PssParams& params() const { return params_; }
  const SpeedProfile& profile() const { return profile_; }
  // the limits the dynamic window searches in the current rollout
  const DwaLimits& dwa_limits() const { return dwa_limits_; }
  // the planner's latest intermediate target (world frame), the last decision, and whether
  // the simulated robot has reached its goal
  const std::optional<Eigen::Vector2d>& target() const { return target_; }
  const DwaDecision& last_decision() const { return decision_; }
  bool at_goal() const { return at_goal_; }
  // what the stream says the goals are: stops (the robot is standing when its goal changes)
  // or waypoints of a route (it is driving when its goal changes); stops until shown otherwise
  bool goals_are_waypoints() const {
    return params_.goal_mode == 2 || (params_.goal_mode == 1 && waypoint_changes_ > stop_changes_);
  }

  void learn(const SyncMessage& m) override;
  std::size_t learning_window() const override { return params_.history; }

 protected:
  void begin(const SyncMessage& m) override;
  Acceleration command(const RobotState& s, std::int64_t k) override;

 private:
  // where the dynamic window should head from p: the planner's target, else the goal, else a
  // point far along the sync's heading
  std::optional<Eigen::Vector2d> next_target(const Eigen::Vector2d& p) const;
  // the velocities the robot would command k steps after the sync, without obstacles
  std::pair<double, double> desired(const RobotState& s, std::int64_t k);

  const World& world_;
  const ValueIterationPlanner& planner_;
  PssParams params_;
  std::int64_t steps_per_decision_;
  SensorSimulator sensors_;
  SensorReadings readings_;
  DynamicWindow window_;
  SpeedProfile profile_;
  // the rollout's state besides the robot's
  Rng rng_{0};
  std::shared_ptr<const ValueFunction> value_function_;
  std::optional<Eigen::Vector2d> goal_;     // as the planner snapped it
  std::optional<Eigen::Vector2d> heading_;  // no goal: the direction to keep
  std::optional<Eigen::Vector2d> target_;
  DwaLimits dwa_limits_;
  DwaDecision decision_;
  Acceleration acc_;
  double sync_speed_ = 0.0, sync_turn_ = 0.0, cruise_ = 0.0, speed_time_ = 0.0;
  bool at_goal_ = false;
  // how the goal changed in the stream so far: while driving, or standing
  std::size_t waypoint_changes_ = 0;
  std::size_t stop_changes_ = 0;
  std::optional<SyncMessage> previous_;
};

}  // namespace pss
