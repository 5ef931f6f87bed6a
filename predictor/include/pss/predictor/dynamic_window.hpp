// The dynamic window approach to collision avoidance (paper 3.2, after Fox, Burgard and Thrun
// 1997), as the RHINO system runs it and PSS replicates it: every `period` seconds (4 Hz) it
// picks the velocities (v, omega) the robot commands next.
//
// Hard constraints, phase one: the dynamic window — the velocities reachable within one period
// under the acceleration limits, within the velocity limits — and admissibility: the robot must
// be able to drive one more period on the curvature (v, omega) and then brake to a stop before
// the nearest obstacle on it. The obstacles are the simulated proximity-sensor readings (laser
// and sonar, SensorSimulator), not the map, exactly as the robot sees them. The footprint is a
// disc of the robot's radius plus a safety margin; the distance along a curvature is found
// analytically per sensor point (its distance from the arc's centre), not by stepping. A sonar
// echo counts as a point on its acoustic axis; the lasers are thinned to their nearest echo per
// `laser_stride` beams. A robot already closer to an obstacle than its footprint (a tight door,
// a localisation jump) uses its current clearance as footprint: it may move along or away from
// the obstacle, never closer.
//
// Soft constraints, phase two: the admissible candidate that maximises
//   G(v, omega) = sigma(alpha * heading + beta * dist + gamma * vel)
// where each term is a small critic scoring in [0, 1], higher is better:
//   heading: 1 - |bearing error| / pi, the error between the robot's heading and the bearing to
//            the target, both at the pose reached after `heading_time` on the curvature
//            (constant 0 without a target);
//   dist:    the free distance along the curvature, capped at and divided by
//            `clearance_horizon` (1 for turning in place);
//   vel:     v / v_max of the searched limits;
// and sigma is a box filter over neighbouring candidates of the velocity grid in which
// inadmissible candidates count as 0: it moves the choice away from inadmissible velocities and
// so gives side clearance. Candidates are rejected with a reason; the window gives up (brakes
// along the current curvature) only when no candidate is admissible. Turning in place is
// always admissible for the disc-shaped synchro-drive, so once slow enough it can always turn.
// Forward velocities only: the RHINO collision avoidance does not drive backwards.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/sensors.hpp"

namespace pss {

struct DwaParams {
  double period = 0.25;            // seconds between decisions (paper: 4 Hz)
  int v_samples = 7;               // candidates across the window's v range (both ends included)
  int omega_samples = 15;          // likewise for omega
  double safety_margin = 0.05;     // metres added to the footprint radius
  double heading_weight = 2.0;     // alpha
  double clearance_weight = 0.2;   // beta
  double velocity_weight = 0.2;    // gamma
  double clearance_horizon = 3.0;  // metres: dist looks this far along a curvature
  double heading_time = 1.0;       // seconds on the curvature after which heading is judged
  int smoothing = 1;               // sigma: box over +-smoothing candidates in v and omega
  int laser_stride = 2;            // the nearest echo of each `laser_stride` neighbouring beams
};

// The velocity space searched. Tighter than the drive's limits where the caller knows better
// (PSS: the cruise speed and turn rate learned from the sync stream, the approach to a goal).
struct DwaLimits {
  double v_max = 0.0;
  double omega_max = 0.0;
  double acc_v = 0.0;
  double acc_omega = 0.0;

  static DwaLimits of(const DriveLimits& d) { return {d.v_max, d.omega_max, d.acc_v, d.acc_omega}; }
};

struct DwaDecision {
  enum class Outcome { drive, rotate, stop, brake };  // brake: nothing was admissible
  double v = 0.0;
  double omega = 0.0;
  Outcome outcome = Outcome::stop;
  double score = 0.0;      // the smoothed G of the choice; 0 when braking
  double clearance = 0.0;  // free distance along the chosen curvature, metres (capped)
  // why candidates were rejected
  int candidates = 0;
  int rejected_collision = 0;  // the obstacle is closer than one period of driving
  int rejected_braking = 0;    // cannot stop in time after one more period
};

class DynamicWindow {
 public:
  explicit DynamicWindow(const RobotDescription& robot, DwaParams params = {});

  // The obstacles for the next decision: the readings' points in the robot frame (beams
  // without an echo are skipped, and so is everything beyond the clearance horizon).
  void set_obstacles(const SensorReadings& readings);
  void set_obstacles(const std::vector<Eigen::Vector2d>& points_in_robot_frame);
  std::size_t obstacle_count() const { return points_.size(); }

  // How far (metres, along the path) the robot can drive on the curvature of (v, omega) from
  // the origin of the robot frame before its footprint (radius + margin) touches an obstacle,
  // capped at the clearance horizon; the horizon for v <= 0.
  double obstacle_distance(double v, double omega) const;

  // Whether the robot may command (v, omega) for one period: it does not reach an obstacle
  // within the period and can stop before one after it, braking at `brake` m/s^2.
  bool admissible(double v, double omega, double brake) const;

  // Phase one and two from the current velocities. `target` in the robot frame (nullopt: no
  // target, heading does not count).
  DwaDecision decide(double v, double omega, const std::optional<Eigen::Vector2d>& target,
                     const DwaLimits& limits);

  const DwaParams& params() const { return params_; }
  double footprint() const { return footprint_; }  // radius + margin
  // metres from the robot's origin: obstacle points farther than this are not looked at
  double point_range() const { return max_point_range_; }
  // the footprint of this decision: smaller when an obstacle is already closer than it
  double current_footprint() const { return footprint_now_; }

 private:
  void add_point(double x, double y);
  void finish_points();
  // the sampled range [lo, hi] of one velocity, 0 exactly when the range contains it
  static void sample(double lo, double hi, int n, std::vector<double>& out);

  DwaParams params_;
  double footprint_;
  double footprint_now_;
  double max_point_range_;
  // sensor geometry in the robot frame, precomputed: per laser beam and sonar axis
  struct Beam {
    double x, y, c, s;  // mount position and unit direction
  };
  std::vector<std::vector<Beam>> laser_beams_;
  std::vector<Beam> sonar_beams_;
  // obstacle points of this decision in the robot frame, nearest first
  struct Point {
    double x, y, range;
  };
  std::vector<Point> points_;
  // scratch of the candidate grid, reused between decisions
  std::vector<double> vs_, ws_, g_, smoothed_, dist_;
  std::vector<char> admissible_;
};

}  // namespace pss
