// What the sync stream tells about how the robot really drives (PSS learns it; nothing is tuned per
// robot or building): the cruise speed and turn-rate limit, how long a sync's speed persists (for
// driving syncs, those held up away from their goal and those stuck there), how wrong that speed
// model is about the distance travelled, how far robots go on from the goals they reach, how they
// leave their stops, and the jitter of their localisation. All from the last `history` syncs, so
// that a predictor rebuilt from them learns the same.
#pragma once

#include <cstddef>
#include <deque>
#include <optional>

#include "pss/predictor/pss_params.hpp"
#include "pss/predictor/robot.hpp"
#include "pss/predictor/sync_message.hpp"

namespace pss {

// What the sync stream tells about how the robot really drives.
class SpeedProfile {
 public:
  // pairs of consecutive syncs farther apart than this (s) say little of how the robot drives
  static constexpr double kPairGap = 30.0;
  // two positions of a standing robot farther apart than this (m) are a move, not jitter; a robot
  // standing this near its goal stands at it
  static constexpr double kJitterMost = 0.3;

  explicit SpeedProfile(std::size_t history = 128) : history_(history) {}
  void add(const SyncMessage& m);
  std::size_t size() const { return syncs_.size(); }

  // cruise speed and turn-rate limit, within the drive's limits
  double cruise_speed(const DriveLimits& limits, const PssParams& p) const;
  double turn_rate(const DriveLimits& limits, const PssParams& p) const;
  // the fastest |v| and |omega| of the syncs (a robot faster than its data sheet)
  double top_speed() const;
  double top_turn_rate() const;

  // How a sync starts: driving, standing at its goal (or without one), held up (standing farther
  // than 0.3 m from its goal), or stuck: held up where the sync before it (the one the profile
  // learned before it; for a sync it has not learned, the newest stamped earlier) was held up
  // too, no farther than 0.3 m away and with a goal no farther than that from its own (it has
  // not got going since: a robot blocked for good, where one just stopped may be turning towards
  // a new goal).
  enum class Start { driving, standing, held_up, stuck };
  Start start_of(const SyncMessage& m, const PssParams& p) const;
  static bool held(Start start);  // held up or stuck

  // The time constant tau of v(t) = cruise + (v_sync - cruise) exp(-t / tau) that best predicts
  // the mean speed between consecutive syncs (their distance over their time apart), over the
  // pairs that drive at both ends; `fallback` until there are min_samples of them.
  double speed_persistence(double cruise, double fallback, const PssParams& p) const;

  // The same over the pairs whose first sync is held up or stuck (stands farther than 0.3 m from
  // its goal: blocked, or turning towards it), the model's travel no farther than the goal: how
  // soon such a robot gets going (a candidate of 1e9 s: it stays); `fallback` until there are
  // min_samples of them.
  double hold_persistence(double cruise, double fallback, const PssParams& p) const;
  // The same over the pairs whose first sync starts as `start` (held_up: just held up; stuck:
  // held up since the sync before): a robot that has not got going by a sync is less likely to
  // get going by the next. Until there are min_samples of its own: just held up, the held-up
  // pairs of both kinds (`fallback` until there are min_samples of those); stuck, it stays (1e9
  // s: what the stream has shown of this robot held up there is the pair from the sync before,
  // through which it stayed).
  double hold_persistence(Start start, double cruise, double fallback, const PssParams& p) const;

  // How wrong that speed model is about the distance travelled: the mean of (residual / time
  // apart)^2 over consecutive pairs whose first sync starts as `start` (one standing at its goal
  // is expected to stay), m^2/s^2, with one pair of the default doubt, (cruise / 2)^2, among them
  // (a stream whose standing robot always stayed has not shown that it never leaves); that doubt
  // until there are min_samples. A held-up or stuck start: the pairs of both kinds until there
  // are min_samples of its own.
  double travel_residual(Start start, double cruise, double tau, const PssParams& p) const;

  // How far from a goal it reached a robot is, over the consecutive pairs whose first sync
  // drives with a goal nearer than the speed model expects it to travel until the second: the
  // root of sum |second - goal|^2 / sum (that travel - distance to the goal)^2, the doubt per
  // metre the robot would have gone on (0: its goals are where it stops; 1: it drives on as
  // fast, straight away from them), at most 2. 0.5 until there are min_samples such pairs.
  double beyond_goal(double cruise, double tau, const PssParams& p) const;

  // How a robot that stands at its goal leaves that stop, from the consecutive syncs whose first
  // stands within 0.3 m of its goal or without one: the median time it stays (the hazard of leaving
  // that best explains which pairs had moved apart, assumed constant), the time its turn rate
  // carries on before it leaves along its heading (that best predicting the direction of those
  // that left), and the speed along it that best predicts all those pairs' second positions (a
  // fraction of the cruise speed: where it is unsure which way the robot goes, the prediction
  // that errs least stays nearer the stop). None while fewer than min_samples pairs have left,
  // or when staying predicts best.
  struct Departure {
    double wait = 0.0;   // s after a sync at the stop
    double turn = 0.0;   // s of the sync's turn rate that the heading it leaves along includes
    double speed = 0.0;  // m/s
  };
  std::optional<Departure> departure(double cruise, const PssParams& p) const;

  // The jitter of the reported position: from consecutive syncs that both stand, whose
  // positions differ by two localisation errors, the 1-sigma error per axis (m); 0 until
  // there are min_samples of them.
  double position_jitter(const PssParams& p) const;

 private:
  // the sync before one, as it was learned (its start does not change when that one leaves the
  // history)
  struct Before {
    double v, to_goal, x, y, goal_x, goal_y;
  };
  struct Seen {
    double stamp, x, y, v, omega;  // |v| and |omega|
    double theta, turn;            // the heading and the signed turn rate
    double to_goal;                // m from the goal (infinite without one)
    double goal_x, goal_y;         // the goal (the position itself without one)
    std::optional<Before> before;  // none: the first the profile learned
  };
  static Seen seen(const SyncMessage& m);
  static Before before_of(const Seen& s);
  // the distance the speed model expects in dt from speed v0
  static double expected_travel(double v0, double dt, double cruise, double tau);
  // how `a` starts (after a.before)
  static Start start_of(const Seen& a, const PssParams& p);
  // how syncs_[i] starts
  Start start_at(std::size_t i, const PssParams& p) const;
  // expected_travel from a held-up sync, no farther than its goal
  static double held_travel(const Seen& a, double dt, double cruise, double tau);
  // whether syncs_[i] starts as `start` (none: held up or stuck)
  bool starts_as(std::size_t i, std::optional<Start> start, const PssParams& p) const;
  // whether the pair ending with syncs_[i] is apart by a time that tells (within the
  // persistence's gap)
  bool apart(std::size_t i) const;
  // the same, and its first starts as `start`
  bool pair_starts_as(std::size_t i, std::optional<Start> start, const PssParams& p) const;
  // the kind whose pairs tell of `start`: itself, but for a held-up or stuck start of which
  // the stream has shown fewer than min_samples pairs, both kinds (none)
  std::optional<Start> held_kind(Start start, const PssParams& p) const;
  // over the pairs that drive at both ends (start: driving) or whose first starts as `start`
  // (none: held up or stuck)
  double persistence(std::optional<Start> start, double cruise, double fallback,
                     const PssParams& p) const;
  std::size_t history_;
  std::deque<Seen> syncs_;  // the most recent syncs
};

}  // namespace pss
