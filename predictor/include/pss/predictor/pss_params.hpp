// The parameters of the predictive simulation scheme (pss_predictor.hpp): the rollout's step and
// decisions (paper 3.1, 3.2), how it follows the plan (rollout_control.hpp), what it learns from
// the sync stream (speed_profile.hpp) and its spread (spread_calibration.hpp).
#pragma once

#include <cstddef>
#include <numbers>
#include <vector>

#include "pss/predictor/dynamic_window.hpp"

namespace pss {

// How far a rollout trusts the sync's goal: it heads for it (full); it heads for it while the
// robot drives the planner's way there, within goal_gate of its heading, and otherwise as without
// a goal (while_headed); it heads for none.
enum class GoalTrust { full, while_headed, none };

struct PssParams {
  double step = 0.05;           // seconds per odometry step (3.1); divides dwa.period
  DwaParams dwa;                // decisions at 4 Hz
  double goal_tolerance = 0.2;  // metres: within this of its goal the robot stops there
  // slower into turns: beyond slow_from (rad, at most 80 degrees) of bearing error to the
  // target, the speed times cos(error) / cos(slow_from), 0 beyond 90 degrees; within it, none
  // (real robots keep their speed along the gentle curves of their way: docs/decisions/)
  bool slow_in_turns = true;
  double slow_from = 0.25 * std::numbers::pi;
  bool sensor_noise = false;  // simulate sensor noise (seeded from the sync) or ideal sensors
  // the robot's own motion, continued from the sync and bent towards the plan
  bool follow = true;             // false: the dynamic window's objective alone (the paper's)
  double steer_time = 1.0;        // s: the sync's turn rate gives way to the path's this fast
  double follow_lookahead = 1.5;  // m: the path point steered for, until the stream tells
  // the look-ahead distances tried against the stream (m; empty: follow_lookahead throughout),
  // and the most recent pairs of consecutive syncs that choose among them
  std::vector<double> lookahead_candidates = {0.75, 1.5, 2.5, 4.0};
  std::size_t lookahead_pairs = 128;
  std::size_t lookahead_min_pairs = 32;  // before these, follow_lookahead (a short run's few
                                         // pairs choose by chance)
  // trust in the goal: the shadows also roll out from each sync trusting the goal only while the
  // robot drives the planner's way there, and as if it had none, and the one that predicted the
  // stream best steers the rollout from a sync (a robot that does not drive the shortest way to
  // its destination: the destination must not make it worse); while_headed until the stream has
  // shown lookahead_min_pairs pairs
  bool goal_trust = true;
  GoalTrust trust = GoalTrust::full;  // a shadow's (its candidates cleared)
  std::size_t trust_min_pairs = 3;    // before lookahead_min_pairs, the trust alone is chosen
  double goal_gate = 0.25 * std::numbers::pi;  // rad
  double goal_gate_reach = 3.0;                // m along the planner's path: its way there
  // where robots drive (flow_map.hpp), learned from the last flow_history syncs: a rollout
  // without a goal turns, at most flow_turn (rad) from its heading, the way robots went before
  bool flow = true;
  std::size_t flow_history = 512;
  double flow_turn = 0.6 * std::numbers::pi;
  double speed_time = 0.0;  // s: the sync's speed relaxes to the cruise speed; 0: learned
  // s: once the dynamic window has not let the robot drive this long while the command towards
  // a point of the planner's path would, it takes that command (0: never)
  double unstick_time = 1.0;
  // learning from the sync stream
  double speed_percentile = 0.5;        // of |v| over the syncs that drive: the cruise speed
  double turn_percentile = 0.9;         // of |omega| over the syncs that move: the turn rate
  double driving_speed = 0.05;          // m/s: slower syncs do not tell the cruise speed
  std::size_t min_samples = 3;          // syncs (or pairs) needed before a statistic is used
  std::size_t history = 128;            // the most recent syncs learned from
  double default_speed_fraction = 0.5;  // of v_max, until the stream has shown driving
  double min_speed_fraction = 0.1;      // learned limits stay above these fractions of the
  double min_turn_fraction = 0.25;      // data sheet's v_max and omega_max
  bool depart = true;                   // a robot at a stop leaves it as the stream has shown
  // the spread
  int ensemble = 8;              // rollouts besides the main one
  double parameter_sigma = 0.3;  // relative spread of the members' learned parameters
  double spread_floor = 0.02;    // m: the least uncertainty of a reported position
  double residual_scale = 2.0;   // of the travel residual in the spread: real errors, a
                                 // robot that stops and goes, are heavier-tailed than Gaussian
  // the spread's own calibration: the prediction's errors at the last pairs of syncs scale it
  std::size_t calibration_pairs = 96;  // the most recent pairs of consecutive syncs
  double calibration_coverage = 0.94;  // of their errors within 2 spreads (mid-gap errors grow
                                       // otherwise than at the pairs' ends: above 0.9)
  double calibration_prior = 8.0;      // pairs needed before the calibration counts in full
  double calibration_width = 0.25;     // of ln(gap): the pairs of gaps like the one asked for
};

}  // namespace pss
