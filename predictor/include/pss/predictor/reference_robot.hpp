// The reference robot: an honest stand-in for the real RHINO of the paper's section 4
// experiment. It navigates like the robot PSS replicates (the value-iteration planner on the
// model's grid, the dynamic window on its own sensor readings), but it lives in a truer world
// than the shared model, as a real robot does:
//   - people walk the floor (vertical cylinders the model does not have), seen by its sensors;
//   - furniture stands where the model does not have it (each piece of the model's furniture
//     moved and turned a little; where the model has none, as in a bare ROS map, unmodelled
//     boxes stand in free space instead);
//   - its actuation lags the commands (first order) and slips (the ground moves it a few per
//     cent more or less than its odometry says, a different amount each run);
//   - its sensors are noisy (laser range noise, sonar noise and specular reflections);
//   - its decisions come at jittered times;
//   - the poses it reports come from a localisation with a slowly drifting error, and its
//     velocities from odometry.
// It writes what really happened (the truth, at truth_rate) and the sync messages it would send
// (paper 3.5) at every sync_period. The prediction side only ever sees the sync messages.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "pss/predictor/mission.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/sync_message.hpp"

namespace pss {

class World;
class ValueIterationPlanner;

struct ReferenceParams {
  // the truer world
  int people = 3;                           // people walking the floor
  double people_speed = 0.8;                // m/s
  double person_radius = 0.25;              // m
  double furniture_shift = 0.2;             // m, the most a piece of furniture is moved
  double furniture_turn = deg_to_rad(8.0);  // rad, the most it is turned
  int clutter = -1;  // unmodelled boxes; < 0: only where the model has no furniture
  // actuation
  double lag_v = 0.3;        // s, first-order time constant of the translation
  double lag_omega = 0.2;    // s, likewise of the rotation
  double slip_sigma = 0.04;  // relative ground-speed error (per run), translation and rotation
  // navigation: the robot's own tuning (real robots drive slower than their data sheet)
  double cruise_speed = 0.6;            // m/s
  double turn_rate = deg_to_rad(60.0);  // rad/s
  double decision_period = 0.25;        // s (4 Hz, paper 3.2)
  double decision_jitter = 0.06;        // s, uniform +- around the period
  double goal_tolerance = 0.3;          // m
  // navigation mismatch: per run, the robot's own navigation parameters (the window's weights,
  // margin and horizon, speed, turn rate and acceleration limits, look-ahead) are drawn up to
  // +-mismatch (relative) from the ones PSS replicates; 0: the same navigation code as PSS
  double mismatch = 0.0;
  // sensing and reporting
  double localisation_sigma = 0.04;  // m, stationary error of the reported position
  double localisation_theta_sigma = deg_to_rad(1.5);  // rad
  double odometry_sigma = 0.01;                       // m/s, noise on the reported velocities
  double truth_rate = 10.0;                           // Hz
  double sync_period = 0.1;                           // s between the sync messages it would send
  double stamp_offset = 0.0;                          // s, robot clock at the start
  // giving up
  double stuck_timeout = 40.0;   // s without progress towards a goal: skip it
  double max_duration = 3600.0;  // s
  std::string robot_id = "rhino";
};

struct TruthSample {
  double t = 0.0;
  Pose2 pose;
  double v = 0.0;
  double omega = 0.0;
};

// How the truer world departs from the model, for the record.
struct WorldDepartures {
  int people = 0;
  int furniture_moved = 0;
  int clutter_added = 0;
  double slip_v = 0.0;  // this run's relative ground-speed error
  double slip_omega = 0.0;
  // the navigation mismatch drawn for this run: each factor multiplies PSS's own value
  struct Navigation {
    double heading_weight = 1.0, clearance_weight = 1.0, velocity_weight = 1.0;
    double safety_margin = 1.0, clearance_horizon = 1.0;
    double cruise_speed = 1.0, turn_rate = 1.0, acc_v = 1.0, acc_omega = 1.0, lookahead = 1.0;
  } navigation;
};

struct ReferenceRun {
  std::vector<TruthSample> truth;
  std::vector<SyncMessage> syncs;
  std::vector<int> unreachable_goals;  // 0-based goal indices skipped: no path in the model
  std::vector<int> abandoned_goals;    // skipped after stuck_timeout without progress
  int goals_reached = 0;
  double length = 0.0;    // metres the robot really travelled
  double duration = 0.0;  // seconds from start to the end of the last dwell
  WorldDepartures departures;
};

// The model with this run's furniture moved and clutter added (people move, so they are not in
// it). Deterministic for the Rng's state.
std::unique_ptr<World> make_truer_world(const World& model, const Mission& mission,
                                        const ReferenceParams& params, Rng& rng,
                                        WorldDepartures& departures);

// Runs the reference robot through the mission. `planner` plans on the model (the robot's
// map); everything else happens in the truer world. Deterministic for a seed.
ReferenceRun simulate_reference_robot(const World& model, const ValueIterationPlanner& planner,
                                      const Mission& mission, const ReferenceParams& params,
                                      std::uint64_t seed);

// Lines of truth.jsonl: {"t","x","y","theta","v","omega"}.
std::string truth_line(const TruthSample& s);

}  // namespace pss
