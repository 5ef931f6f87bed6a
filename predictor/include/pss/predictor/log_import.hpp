// From a real robot's log to the files PSS is evaluated on (DESIGN.md, "Real robot logs"): a
// dense true trajectory, an occupancy map from the corrected laser scans, and sync streams as a
// viewer over a bad network would have received them, each sync carrying the goal the robot was
// driving to. Independent of the log's format: `pss import carmen` (carmen_log.hpp) and any
// other importer feed it corrected poses, odometry and scans.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "pss/predictor/occupancy_grid.hpp"
#include "pss/predictor/reference_robot.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

struct TimedPose {
  double t = 0.0;
  Pose2 pose;
};

struct OdometryPose {
  double t = 0.0;
  Pose2 pose;          // in the odometry's frame
  bool reset = false;  // the odometry was rebased here (the frame changes, the robot does not)
};

// The robot's true path: through every corrected pose, shaped between two of them by the
// odometry (its motion relative to the first of them), with the odometry's drift across the
// interval removed — spread over the interval in proportion to the motion, so a robot that
// stands still is not moved and no correction jumps. An interval without odometry is a straight
// line. Corrected poses or odometry whose timestamps run backwards (a jittery clock) are
// dropped: the longest run of increasing stamps is kept.
class DenseTrajectory {
 public:
  struct Stats {
    std::size_t corrected_kept = 0, corrected_dropped = 0;
    std::size_t odometry_kept = 0, odometry_dropped = 0;
    std::size_t intervals_without_odometry = 0;
    double max_correction = 0.0;  // metres of drift removed over one interval, the most
  };

  DenseTrajectory(std::vector<TimedPose> corrected, std::vector<OdometryPose> odometry);

  double begin() const { return knots_.front().t; }
  double end() const { return knots_.back().t; }
  // the pose at t, clamped to [begin, end]
  Pose2 at(double t) const;
  // the corrected poses kept, in time order
  const std::vector<TimedPose>& corrected() const { return corrected_; }
  const std::vector<TimedPose>& knots() const { return knots_; }
  const Stats& stats() const { return stats_; }

  // Samples at `rate` Hz from begin(), with v (signed along the heading) and omega from central
  // differences over one sample period.
  std::vector<TruthSample> sample(double rate) const;

 private:
  std::vector<TimedPose> corrected_;
  std::vector<TimedPose> knots_;
  Stats stats_;
};

// One laser scan at a corrected pose, for the map.
struct RangeScan {
  Pose2 laser;               // the laser's pose in the map
  double start_angle = 0.0;  // beam 0, from the laser's heading
  double angle_step = 0.0;
  double max_range = 0.0;  // readings at or beyond it saw nothing (0: only the default limit)
  std::vector<float> ranges;
};

struct ScanMapParams {
  double resolution = 0.05;     // metres a cell
  double max_range = 40.0;      // readings beyond this are no echo (and not mapped)
  double free_range = 20.0;     // beams clear the cells they pass, up to this far
  double margin = 1.0;          // metres of unknown around what was seen
  double join = 0.3;            // neighbouring echoes closer than this are one surface
  double occupied_ratio = 0.3;  // of the beams that reach a cell, the share that must end there
  double footprint = 0.3;       // metres around the true path that were free: the robot was there
};

struct ScanMap {
  OccupancyGrid grid;              // occupied cells
  std::vector<std::uint8_t> seen;  // one flag a cell: some beam reached it
};

// An occupancy map from scans at their corrected poses: each beam clears the cells it crosses
// and marks the one it ends in; echoes of one surface are joined, so a wall seen at a grazing
// angle stays closed; a cell is occupied when enough of the beams that reach it end in it
// (people walking by leave nothing); the robot's footprint along `path` is free.
ScanMap build_scan_map(const std::vector<RangeScan>& scans, const std::vector<TruthSample>& path,
                       const ScanMapParams& params = {});

// What a robot tells of its intent (DESIGN.md, "Real robot logs"), from its true path: the goal
// in each sync by `rule` — waypoint: the next place it stops (its speed below `stop_speed` for at
// least `stop_time`) or, when that is farther along its path than `ahead` metres, the point of its
// path `ahead` metres on; stop: the next place it stops however far; none: no goal — and, with
// `plan` > 0, its route towards the next stop, at most `plan` metres, a point every
// `plan_spacing` metres (what an autonomous robot's global plan tells).
enum class GoalRule { waypoint, stop, none };
struct GoalParams {
  GoalRule rule = GoalRule::waypoint;
  double ahead = 8.0;
  double plan = 0.0;
  double plan_spacing = 0.5;
  double stop_speed = 0.05;
  double stop_time = 2.0;
};
// "waypoint:M", "stop" or "none" into `params` (rule and ahead); throws pss::Error otherwise
void parse_goal_rule(const std::string& text, GoalParams& params);
std::string goal_rule_name(const GoalParams& params);  // as parse_goal_rule reads it

class GoalOracle {
 public:
  GoalOracle(const std::vector<TruthSample>& truth, const GoalParams& params);
  // the goal of the rule at t (none for `none`)
  std::optional<Eigen::Vector2d> goal_for(double t) const;
  // the waypoint rule's goal at t
  Eigen::Vector2d goal_at(double t) const;
  // the route from the pose at t towards the next stop, at most `plan` metres: a point every
  // `plan_spacing` metres of the path, and its end (empty where the robot stands at the stop)
  std::vector<Eigen::Vector2d> route_at(double t) const;
  std::size_t stops() const { return stops_.size(); }

 private:
  std::size_t sample_at(double t) const;
  // the stop the robot is at or drives to from sample i
  const std::pair<std::size_t, std::size_t>& stop_after(std::size_t i) const;
  // the point of the path `metres` along it (by the odometer) between samples i and j
  Eigen::Vector2d along(std::size_t i, std::size_t j, double metres) const;

  const std::vector<TruthSample>& truth_;
  GoalParams params_;
  std::vector<double> odometer_;                            // metres driven up to each sample
  std::vector<std::pair<std::size_t, std::size_t>> stops_;  // sample ranges standing still
};

// A goal the robot was given at time t (a recorded navigation goal).
struct TimedGoal {
  double t = 0.0;
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
};

struct SyncStreamParams {
  int runs = 6;
  double period = 6.0;  // s between packets sent
  double loss = 0.25;   // probability a packet is lost
  std::uint64_t seed = 1;
  std::string robot = "robot";
  GoalParams goals;
  // the goals the robot was given, in time order, when the log has them: a sync carries the
  // newest one given at or before its stamp; before the first (or when none), the rule of `goals`
  std::vector<TimedGoal> given_goals;
};

// Per run, the packets that arrived: one sent every `period` s from begin() + period * k / runs
// (run k), each lost with probability `loss` (seeded per run), carrying the pose, velocities
// and accelerations of the trajectory at its stamp, `seq` counting every packet sent, and the
// goal it was given or, where none is known, the goal of `goals`. Throws pss::Error when the
// trajectory is shorter than one period.
std::vector<std::vector<SyncMessage>> make_sync_streams(const DenseTrajectory& trajectory,
                                                        const std::vector<TruthSample>& truth,
                                                        const SyncStreamParams& params);

// Speed statistics of a truth: percentiles of |v| over the samples that drive (|v| >= 0.05).
struct SpeedStats {
  double length = 0.0;  // metres driven
  double p50 = 0.0, p90 = 0.0, p99 = 0.0, max = 0.0;
  double driving_fraction = 0.0;  // of the samples
};
SpeedStats speed_stats(const std::vector<TruthSample>& truth);

}  // namespace pss
