// The predictive simulation scheme (paper section 3): between sync messages the robot is
// simulated as it drives itself. On a sync (3.5) the simulated robot jumps to the message's pose
// and velocities, takes its goal and gets the planner's intermediate target at once (3.3); then
// it is stepped forward — odometry by the 3.1 scheme every `step` seconds, the proximity sensors
// ray-traced in the 3D model (3.4), and a decision at the dynamic window's rate (3.2) towards
// the planner's targets, re-taken as it moves — to any time asked for. Within the tolerance of
// its goal the robot stops and stays, unless it was standing at its goal when synced and the
// stream has shown how it leaves its stops (SpeedProfile::departure): then it turns on at the
// sync's turn rate for the time learned, and once that turn and the median stay are over leaves
// along the heading the turn gives it (the ray from the stop, pursued as the path is, the window
// keeping it clear) at the speed learned.
//
// The decisions: the robot's own motion, bent towards the plan. Right after a sync the robot
// keeps what it was doing — its speed and turn rate — and hands over to following the plan
// as the real robot does: its turn rate fades (steer_time) into the arc through the path's point
// a look-ahead distance on (learned, below), and its speed relaxes to its cruise speed at the
// rate the stream has shown (speed persistence, below), slower into sharp turns, no faster than
// stopping at the goal allows. That command is taken when the dynamic window admits it (the robot
// cannot reach an obstacle of its simulated sensor readings within a period and can stop before
// one); otherwise the dynamic window's objective G = sigma(alpha heading + beta dist + gamma vel)
// chooses among the admissible velocities, as in the paper. A window that has not let the robot
// drive (it braked, stood or turned on the spot) for unstick_time while the command towards a
// point of the planner's path drives on (a door narrower than the footprint and its safety
// margin, a passage the map's noise narrows: the real robot got through) gives way to that
// command until it admits one again; never towards a goal the planner has no path to, nor along
// a departure's ray. Without a goal it keeps the sync's heading and speed, the window slowing it
// before walls and steering round them.
//
// Learning from the stream (the last `history` syncs, so a robot rebuilt from them predicts
// the same; nothing is tuned per robot or building): real robots drive slower, faster and less
// regularly than their data sheets. The median |v| of the syncs that drive is the cruise speed;
// a high percentile of |omega| of those that move is the turn-rate limit; the speed of a sync
// relaxes to the cruise speed with the time constant that best predicts, over the pairs of
// consecutive syncs that drive, their mean speed between them (for a sync held up — standing
// away from its goal, blocked or turning towards it — the one that best predicts how far held-up
// syncs had got by the next, those just held up and those held up at the same place since the
// sync before apart: a robot stuck behind an obstacle stays, one just stopped may be turning
// towards its goal; one stuck stays until the stream has shown min_samples stuck pairs); a
// robot faster than its data sheet (a sync shows it) is simulated at its own speed. Until the
// stream has shown the robot driving, half the data sheet's speed is assumed. How tightly the robot
// holds to the plan — a robot that cuts across open halls, or one that keeps to the shortest path —
// is the look-ahead it is steered with: each of `lookahead_candidates` is rolled out (a shadow
// rollout) from every sync to the next, and the one whose rollouts came nearest the next syncs over
// the last `lookahead_pairs` pairs (each weighted by its time apart) steers the rollout from a
// sync; `follow_lookahead` until `lookahead_min_pairs` pairs have been seen.
//
// Uncertainty (enable_spread): an ensemble of rollouts with the paper's sensor noise and
// specular reflections (seeded from the sync and the member: deterministic) and perturbed
// learned parameters gives the spread of the route; what the route cannot know — how far the
// robot really gets along it, including leaving a stop — is the stream's own residual of the
// travelled distance between consecutive syncs against the speed model, for syncs that stand at
// their goal, that are held up and that drive apart. Together they give the raw 1-sigma radius
// sqrt(ensemble variance + that residual) of the motion, and, once the rollout stands at the goal
// it drove to, how far the stream has shown robots go on from the goals they reach (a goal may be
// a point of the way, not its end); the spread is it, scaled, with the localisation's jitter in
// quadrature.
// The scale is what the stream shows of this predictor's own errors: on each sync, where the
// rollout from the previous one put the robot at this sync's stamp against where it is, over the
// raw spread there (its ensemble's too), for the last `calibration_pairs` pairs (enough that the
// gaps of two packets lost in a row, one pair in twenty at a quarter lost, are among them by the
// handful). It puts `calibration_coverage` of those errors within 2 spreads, the pairs about as far
// apart as the time asked for weighing most (a robot's errors do not grow alike at every gap), each
// pair's factor first carried to that time along the trend from the shorter pairs' typical factor
// to the longer ones' where the time lies between their gaps (factor_trend: a quantile of a mix of
// two gaps' factors is wider than the one between them; acapulco was over-covered halfway between
// its 6 s and 12 s pairs, edmonton between its 12 s and 18 s ones); it is drawn towards all pairs'
// scale (but not below 1), and that towards 1, while there are fewer than `calibration_prior`
// pairs, and each is widened by how little its pairs tell of a new error (predictive_widening of
// their number: a sample quantile of a few errors covers a new one less often than its level, the
// largest of n only about n/(n+1) of the time); longer after a sync than any pair was apart, the
// spread is not narrowed below the raw one. Pairs the predictor did not roll out itself (learned
// only, or before the spread was asked for) are replayed from the learning window when the spread
// is next needed, so that the scale, too, is the same however the syncs arrived.
//
// The rollout is on a fixed grid of steps from the sync (RolloutPredictor): forward queries
// continue it, an earlier query restarts it, and the same syncs and time give the same state.
// Sensors are ideal in the main rollout (noise only adds variance to a prediction), and see as
// far as the dynamic window looks (it uses no farther point, and long rays are costly).
#pragma once

#include <Eigen/Core>
#include <deque>
#include <limits>
#include <memory>
#include <numbers>
#include <optional>
#include <vector>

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
  // slower into turns: beyond slow_from (rad, at most 80 degrees) of bearing error to the
  // target, the speed times cos(error) / cos(slow_from), 0 beyond 90 degrees; within it, none
  // (the robots of the CARMEN logs keep their speed along the gentle curves of their way: from
  // the error's 0, edmonton's rollouts were 16% slower than its robot 2 s after a sync)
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
                                       // otherwise than at the pairs' ends: 0.92 covered 84%)
  double calibration_prior = 8.0;      // pairs needed before the calibration counts in full
  double calibration_width = 0.25;     // of ln(gap): the pairs of gaps like the one asked for
};

// How much wider than an estimate from n samples of an error a bound must be to hold a new error
// as often, p: for 2-D Gaussian errors whose scale is estimated from the mean square of n of
// them, the ratio of a new one's square to that estimate is F(2, 2n)-distributed, whose
// p-quantile is n ((1 - p)^(-1/n) - 1) where the known scale's is -ln(1 - p); the widening is the
// square root of their ratio (at p = 0.94: 1.29 for 3 samples, 1.10 for 8, 1.01 for 72, 1 for
// many). The calibration applies it to sample quantiles, which scatter more than the mean square
// does: for Gaussian errors a widened 94% quantile of 3 samples covers a new error about 87% of
// the time (75% unwidened), of 8 about 92% (89%). n below 1 counts as 1; p outside (0, 1) gives 1.
double predictive_widening(double n, double p);

// What the sync stream tells about how the robot really drives.
class SpeedProfile {
 public:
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
  // stands within 0.3 m of its goal: the median time it stays (the hazard of leaving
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

class PssPredictor : public RolloutPredictor {
 public:
  // `world` and `planner` (built on the same world) are shared, read-only, by many predictors
  // and must outlive this one.
  PssPredictor(const World& world, const ValueIterationPlanner& planner, PssParams params = {});
  ~PssPredictor() override;

  std::string_view name() const override { return "pss"; }
  void sync(const SyncMessage& m) override;
  void learn(const SyncMessage& m) override;
  // the profile's history, and before it the syncs of the look-ahead's pairs and of the
  // calibration's pairs
  std::size_t learning_window() const override {
    return params_.history + params_.lookahead_pairs + params_.calibration_pairs + 1;
  }
  void enable_spread(bool on) override;
  PredictedState predict(double t) override;

  const PssParams& params() const { return params_; }
  const SpeedProfile& profile() const { return profile_; }
  // the limits the rollout drives with: the data sheet's, widened where the stream shows more
  const DwaLimits& dwa_limits() const { return dwa_limits_; }
  double cruise_speed() const { return cruise_; }
  // the speed persistence of the rollout from the newest sync (the held-up one for a held-up sync)
  double speed_persistence() const { return speed_time_; }
  // what the spread's calibration has learned: the pairs of syncs (oldest first), each its time
  // apart and the rollout's error there over the raw spread, and the factor on the raw spread
  // `h` seconds after a sync
  struct CalibrationPair {
    double gap, error;
  };
  // what the look-ahead has learned: per pair of consecutive syncs (oldest first), the second's
  // stamp, their time apart and the distance by which the rollout with each candidate missed it
  struct LookaheadPair {
    double stamp, gap;
    std::vector<double> misses;
  };
  const std::deque<LookaheadPair>& lookahead_pairs() const { return lookahead_pairs_; }
  // the look-ahead (m) the rollout from the newest sync steers with
  double lookahead() const { return lookahead_; }
  const std::deque<CalibrationPair>& calibration() const { return calibration_; }
  double spread_scale(double h) const;
  // d ln(factor) / d ln(gap) about h: of the calibration's pairs shorter and longer than h
  // (weighted as spread_scale weighs them), the logarithm of the ratio of their factors'
  // weighted medians over the distance of their ln(gap)s' weighted medians; 0 unless each side
  // has min_samples pairs, those medians are at least the kernel's width apart (not within the
  // jitter of one gap) and both factors' are above 0; drawn towards 0 while the side with fewer
  // has fewer (effective) pairs than the calibration's prior, and within [-2, 2]
  double factor_trend(double h) const;
  // The calibration and the look-ahead's pairs, to hand to a predictor rebuilt from the same
  // stream (an evicted robot's): it then rolls out only the pairs after `to` and
  // `lookahead_to`, which it would otherwise roll out all of again.
  struct CalibrationState {
    std::deque<CalibrationPair> pairs;
    double to = -std::numeric_limits<double>::infinity();  // the newest stamp the pairs cover
    std::deque<LookaheadPair> lookahead;
    double lookahead_to = -std::numeric_limits<double>::infinity();
  };
  CalibrationState calibration_state() const {
    return {calibration_, calibrated_to_, lookahead_pairs_, lookahead_to_};
  }
  void restore_calibration(CalibrationState state);
  // the planner's latest intermediate target (world frame), the last decision, and whether
  // the simulated robot has reached its goal
  const std::optional<Eigen::Vector2d>& target() const { return target_; }
  const DwaDecision& last_decision() const { return decision_; }
  bool at_goal() const { return at_goal_; }

 protected:
  void begin(const SyncMessage& m) override;
  Acceleration command(const RobotState& s, std::int64_t k) override;

 private:
  // the calibration's pairs as seen from h seconds after a sync: each its ln(gap / h), its weight
  // (the nearest pairs' 1) and its factor
  struct WeighedPair {
    double x, w, factor;
  };
  std::vector<WeighedPair> weigh_calibration(double h) const;
  double trend_of(const std::vector<WeighedPair>& pairs) const;
  // where to head from p: the planner's target (on_path: true), else the goal, else far along
  // the sync's heading
  std::optional<Eigen::Vector2d> next_target(const Eigen::Vector2d& p, bool& on_path) const;
  // the velocities the robot would command k steps after the sync, without obstacles
  std::pair<double, double> desired(const RobotState& s, std::int64_t k) const;
  // the share of the speed kept with `bearing_error` (rad) to the target (slow_in_turns)
  double turn_slowing(double bearing_error) const;
  // the ensemble's members: this predictor's parameters, perturbed, with noisy sensors
  void build_ensemble();
  // the least spread (the localisation's jitter), and the raw spread of the motion `h` seconds
  // after the sync, given the ensemble's scatter (m^2), which the calibration scales; a rollout
  // that stands at the goal it drove to adds how far the robot may have gone on since
  double floor_spread() const;
  // the members' mean squared distance from `pose` at t (m^2)
  double scatter_about(double t, const Pose2& pose);
  double raw_spread(double h, double scatter) const;
  // the error of this rollout at `next`'s stamp over the raw spread there (main rollout only);
  // none for a pair too far apart in time to tell
  std::optional<CalibrationPair> calibration_error(const SyncMessage& next);
  // brings the calibration up to the pair ending with `m`, before `m` is synced
  void calibrate(const SyncMessage& m);
  void update_pooled_scale();
  // whether this predictor learns the look-ahead itself (the main rollout of a live predictor,
  // not a member, a shadow or a calibration's replay)
  bool learns_lookahead() const;
  // brings the look-ahead's pairs up to the pair ending with `m`, before `m` is synced
  void cover_lookahead(const SyncMessage& m);
  // the look-ahead for a rollout from a sync stamped `stamp`
  double choose_lookahead(double stamp) const;

  const World& world_;
  const ValueIterationPlanner& planner_;
  PssParams params_;
  std::uint64_t member_ = 0;  // 0: the main rollout; k: the k-th member of an ensemble
  std::int64_t steps_per_decision_;
  SensorSimulator sensors_;
  SensorReadings readings_;
  DynamicWindow window_;
  SpeedProfile profile_;
  std::vector<std::unique_ptr<PssPredictor>> ensemble_;  // empty until the spread is asked for
  bool spread_ = false;
  // the calibration (main rollout only): the learning window's syncs, the errors of the recent
  // pairs, the newest stamp they cover, whether this rollout is the one from the newest sync
  std::deque<SyncMessage> window_syncs_;
  std::deque<CalibrationPair> calibration_;
  double calibrated_to_ = -std::numeric_limits<double>::infinity();
  bool rolled_from_newest_ = false;
  bool replaying_ = false;     // a replay of the calibration's pairs, not calibrated itself
  double pooled_scale_ = 1.0;  // all pairs alike, shrunk towards 1
  // the look-ahead: the shadow rollouts (one per candidate, synced at `shadows_at_`), the pairs
  // they gave, the newest stamp those cover; a shadow, a member's leader (whose look-ahead it
  // scales by `lookahead_factor_`), the pairs a calibration's replay takes its look-ahead from
  std::vector<std::unique_ptr<PssPredictor>> shadows_;
  double shadows_at_ = -std::numeric_limits<double>::infinity();
  std::deque<LookaheadPair> lookahead_pairs_;
  double lookahead_to_ = -std::numeric_limits<double>::infinity();
  bool shadow_ = false;
  const PssPredictor* leader_ = nullptr;
  double lookahead_factor_ = 1.0;
  const std::deque<LookaheadPair>* lookahead_source_ = nullptr;
  double lookahead_ = 0.0;  // this rollout's
  // the rollout's state besides the robot's
  Rng rng_{0};
  std::shared_ptr<const ValueFunction> value_function_;
  std::optional<Eigen::Vector2d> goal_;     // as the planner snapped it
  std::optional<Eigen::Vector2d> heading_;  // no goal: the direction to keep
  std::optional<Eigen::Vector2d> target_;
  DwaLimits dwa_limits_;
  DwaDecision decision_;
  Acceleration acc_;
  double sync_speed_ = 0.0, sync_turn_ = 0.0;  // the sync's own motion, within the limits
  // a sync at a stop: when the robot leaves it, along which heading, how fast
  std::optional<SpeedProfile::Departure> departure_;
  double departure_heading_ = 0.0;
  std::optional<Eigen::Vector2d> departure_from_;  // the stop it left
  double cruise_ = 0.0, speed_time_ = 0.0;         // learned, for this rollout
  double residual_ = 0.0;                          // travel residual of this sync's kind, m^2/s^2
  double beyond_ = 0.0;            // doubt per metre gone on from a goal reached (learned)
  std::optional<double> arrived_;  // s after the sync: the rollout reached the goal it drove to
  bool drives_to_goal_ = true;     // the sync does not stand at its goal
  double jitter_ = 0.0;            // of the reported positions, m
  bool at_goal_ = false;
  bool on_path_ = false;  // target_ is a point of the planner's path
  int blocked_ = 0;       // decisions the window has not let the robot drive as the plan would
};

}  // namespace pss
