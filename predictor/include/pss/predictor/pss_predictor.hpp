// The predictive simulation scheme (paper section 3): between sync messages the robot is
// simulated as it drives itself, from the newest sync to any time asked for.
//  1. Sync (3.5): the simulated robot jumps to the message's pose and velocities and takes its
//     goal; the planner's value function to that goal gives the intermediate targets (3.3).
//  2. Learn (speed_profile.hpp): the last `history` syncs tell how this robot really drives —
//     cruise speed, turn rate, how long a sync's speed persists, how it leaves its stops; shadow
//     rollouts from each sync to the next choose the look-ahead it follows the plan with.
//  3. Roll out on a fixed grid of steps (RolloutPredictor): odometry by the 3.1 scheme every
//     `step` s; at the dynamic window's rate the proximity sensors ray-traced in the 3D model
//     (3.4, ideal in the main rollout) and a decision (3.2; rollout_control.hpp): the robot's own
//     motion bent towards the plan where the window admits it, the window's choice otherwise.
//  4. Spread (enable_spread): an ensemble of rollouts with the paper's sensor noise and specular
//     reflections (seeded from the sync and the member: deterministic) and perturbed learned
//     parameters, with the stream's residual of the travelled distance, gives the raw 1-sigma
//     radius; the stream's own errors of this predictor scale it (spread_calibration.hpp), with
//     the localisation's jitter in quadrature.
// Forward queries continue the rollout, an earlier query restarts it, and the same syncs and time
// give the same state; a predictor rebuilt from the last learning_window() syncs predicts the
// same (pairs the predictor did not roll out itself are replayed when the spread is next needed).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <deque>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "pss/predictor/dynamic_window.hpp"
#include "pss/predictor/flow_map.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/pss_params.hpp"
#include "pss/predictor/rng.hpp"
#include "pss/predictor/rollout_control.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/speed_profile.hpp"
#include "pss/predictor/spread_calibration.hpp"

namespace pss {

class World;
class ValueIterationPlanner;

class PssPredictor : public RolloutPredictor {
 public:
  // `world` and `planner` (built on the same world) are shared, read-only, by many predictors
  // and must outlive this one.
  PssPredictor(const World& world, const ValueIterationPlanner& planner, PssParams params = {});
  ~PssPredictor() override;
  // the rollout's control refers to this predictor's parameters: it stays where it is made
  PssPredictor(const PssPredictor&) = delete;
  PssPredictor& operator=(const PssPredictor&) = delete;

  std::string_view name() const override { return "pss"; }
  void sync(const SyncMessage& m) override;
  void learn(const SyncMessage& m) override;
  // the profile's history, and before it the syncs of the look-ahead's pairs and of the
  // calibration's pairs
  std::size_t learning_window() const override {
    return std::max(pairs_window(), params_.flow ? params_.flow_history + 1 : 0);
  }
  void enable_spread(bool on) override;
  PredictedState predict(double t) override;

  const PssParams& params() const { return params_; }
  const SpeedProfile& profile() const { return profile_; }
  // where this robot has driven (none without params().flow)
  const FlowMap* flow() const {
    return flow_ ? flow_.get() : flow_owner_ != nullptr ? flow_owner_->flow() : nullptr;
  }
  // the limits the rollout drives with: the data sheet's, widened where the stream shows more
  const DwaLimits& dwa_limits() const { return control_.window_limits(); }
  double cruise_speed() const { return cruise_; }
  // the speed persistence of the rollout from the newest sync (the held-up one for a held-up sync)
  double speed_persistence() const { return speed_time_; }
  // what the spread's calibration has learned: the pairs of syncs (oldest first), each its time
  // apart and the rollout's error there over the raw spread, and the factor on the raw spread
  // `h` seconds after a sync (spread_calibration.hpp)
  using CalibrationPair = pss::CalibrationPair;
  // what the look-ahead has learned: per pair of consecutive syncs (oldest first), the second's
  // stamp, their time apart and the distance by which the rollout with each candidate missed it
  struct LookaheadPair {
    double stamp, gap;
    std::vector<double> misses;
  };
  const std::deque<LookaheadPair>& lookahead_pairs() const { return lookahead_pairs_; }
  // the look-ahead (m) the rollout from the newest sync steers with, and whether it heads for
  // the sync's goal (trust in the goal)
  double lookahead() const { return lookahead_; }
  GoalTrust goal_trust() const { return trust_; }
  // what the shadows roll out, one per candidate: the look-ahead candidates trusting the goal,
  // then (goal_trust) the default look-ahead trusting it while headed and trusting none;
  // LookaheadPair::misses in this order
  struct Intent {
    double lookahead;
    GoalTrust trust;
  };
  std::vector<Intent> intents() const;
  const std::deque<CalibrationPair>& calibration() const { return calibration_.pairs(); }
  double spread_scale(double h) const { return calibration_.scale(h); }
  double factor_trend(double h) const { return calibration_.factor_trend(h); }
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
    return {calibration_.pairs(), calibration_.covered_to(), lookahead_pairs_, lookahead_to_};
  }
  void restore_calibration(CalibrationState state);
  // the planner's latest intermediate target (world frame), the last decision, and whether
  // the simulated robot has reached its goal
  const std::optional<Eigen::Vector2d>& target() const { return control_.target(); }
  const DwaDecision& last_decision() const { return control_.last_decision(); }
  bool at_goal() const { return control_.at_goal(); }

 protected:
  void begin(const SyncMessage& m) override;
  Acceleration command(const RobotState& s, std::int64_t k) override;

 private:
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
  // the syncs the calibration and the look-ahead keep
  std::size_t pairs_window() const {
    return params_.history + params_.lookahead_pairs + params_.calibration_pairs + 1;
  }
  void learn_flow(const SyncMessage& m);
  // whether this predictor learns the look-ahead itself (the main rollout of a live predictor,
  // not a member, a shadow or a calibration's replay)
  bool learns_lookahead() const;
  // brings the look-ahead's pairs up to the pair ending with `m`, before `m` is synced
  void cover_lookahead(const SyncMessage& m);
  // the look-ahead and the goal's trust for a rollout from a sync stamped `stamp`
  Intent choose_intent(double stamp) const;

  const World& world_;
  const ValueIterationPlanner& planner_;
  PssParams params_;
  std::uint64_t member_ = 0;  // 0: the main rollout; k: the k-th member of an ensemble
  SensorSimulator sensors_;
  SensorReadings readings_;
  RolloutControl control_;
  SpeedProfile profile_;
  // where robots drive: this predictor's own (the main rollout's), or
  // the one of the predictor it rolls out for (a member, shadow or replay)
  std::unique_ptr<FlowMap> flow_;
  // (the owner, not its map: a shadow or member may be made before the owner learns its first
  // sync, and so its map)
  const PssPredictor* flow_owner_ = nullptr;
  std::vector<std::unique_ptr<PssPredictor>> ensemble_;  // empty until the spread is asked for
  bool spread_ = false;
  // the calibration (main rollout only): the learning window's syncs, the errors of the recent
  // pairs, the newest stamp they cover, whether this rollout is the one from the newest sync
  std::deque<SyncMessage> window_syncs_;  // the calibration's and the look-ahead's
  SpreadCalibration calibration_;
  bool rolled_from_newest_ = false;
  bool replaying_ = false;  // a replay of the calibration's pairs, not calibrated itself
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
  double lookahead_ = 0.0;             // this rollout's
  GoalTrust trust_ = GoalTrust::full;  // this rollout's
  // the rollout's state besides the robot's and its control's
  Rng rng_{0};
  double cruise_ = 0.0, speed_time_ = 0.0;  // learned, for this rollout
  double residual_ = 0.0;                   // travel residual of this sync's kind, m^2/s^2
  double beyond_ = 0.0;                     // doubt per metre gone on from a goal reached (learned)
  double jitter_ = 0.0;                     // of the reported positions, m
};

}  // namespace pss
