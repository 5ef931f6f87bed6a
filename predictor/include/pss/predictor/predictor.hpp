// The common interface of the predictors: each takes the newest sync message (paper 3.5) and
// answers where the robot is at a later time. PSS (pss_predictor.hpp) simulates the robot's
// planner, collision avoidance and sensors; the extrapolation (extrapolation.hpp) follows the
// last motion vector; the pursuit baseline follows the planner's path without sensors.
//
// Call order: sync() with the newest message, then predict() for any times. Predictors own
// mutable rollout state (one per robot session and thread) over a shared const World and
// planner.
#pragma once

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>

#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

class World;
class ValueIterationPlanner;

struct PredictedState {
  double t = 0.0;                // the query time, as given
  Pose2 pose;                    // theta wrapped into [-pi, pi)
  double v = 0.0;                // m/s
  double omega = 0.0;            // rad/s
  double since_sync = 0.0;       // t - stamp of the sync the prediction starts from, seconds
  std::optional<double> spread;  // 1-sigma radius (m) of where the robot may be, when asked
};

// A prediction as one `pss predict` line: {"t","x","y","theta","v","omega","since_sync",
// "predictor"} in that order (DESIGN.md), then "spread" when the state has one; the service
// adds fields to it.
nlohmann::ordered_json prediction_json(const PredictedState& s, std::string_view predictor);

class Predictor {
 public:
  virtual ~Predictor() = default;

  // "pss", "extrapolation", "pursuit": the name `pss predict --predictor` takes
  virtual std::string_view name() const = 0;

  // Resynchronises with `m`: every later prediction starts from it. The caller hands over the
  // newest message (SyncLog drops older ones); predictors may learn from the whole stream, so
  // sync(m) also learn()s it.
  virtual void sync(const SyncMessage& m) = 0;

  // Takes `m` into what the predictor learns from the stream, without resynchronising. A
  // predictor rebuilt from the last learning_window() messages — learn() each but the newest,
  // then sync() the newest — predicts exactly what one that sync()ed every message does, and
  // only the newest one costs a plan.
  virtual void learn(const SyncMessage&) {}
  virtual std::size_t learning_window() const { return 1; }

  // Whether predict() also estimates the spread of where the robot may be (predictors without
  // a model of their uncertainty ignore it). Off by default: it costs extra rollouts.
  virtual void enable_spread(bool) {}

  // The predicted state at robot time t. Requires a sync first. A t before the sync's stamp
  // answers the sync's own state (nothing is predicted backwards), with since_sync < 0.
  virtual PredictedState predict(double t) = 0;

  bool synced() const { return sync_.has_value(); }
  const SyncMessage& last_sync() const { return *sync_; }

 protected:
  std::optional<SyncMessage> sync_;
};

// A predictor that rolls the robot forward on a fixed grid of steps from the sync (time
// step_dt after the stamp, 2 step_dt, ...), with the 3.1 scheme between steps. Forward queries
// continue the rollout; an earlier one restarts it from the sync; a query between grid points
// steps the last grid state by the remainder without changing it, so any sequence of queries
// gives the same answers as a fresh rollout to each time.
class RolloutPredictor : public Predictor {
 public:
  RolloutPredictor(const DriveLimits& limits, double step_dt);
  void sync(const SyncMessage& m) override;
  PredictedState predict(double t) override;

  double step_dt() const { return step_dt_; }
  std::int64_t steps() const { return k_; }  // grid steps done since the sync

 protected:
  // Called on sync() and on a restart: the rollout begins at the sync's state.
  virtual void begin(const SyncMessage& m) = 0;
  // The accelerations for the grid step k (time k * step_dt after the stamp), starting at s;
  // called once per step, in order.
  virtual Acceleration command(const RobotState& s, std::int64_t k) = 0;
  const DriveLimits& limits() const { return limits_; }
  // the limits the motion model clamps to, from here on (begin() may widen them)
  void set_limits(const DriveLimits& limits) { limits_ = limits; }
  // resynchronises with `m` without learning it (it has been learned already)
  void resynchronise(const SyncMessage& m);

 private:
  void restart();
  void ensure_command();

  DriveLimits limits_;
  double step_dt_;
  RobotState state_;  // at grid step k_
  std::int64_t k_ = 0;
  std::int64_t commanded_ = -1;  // the grid step acc_ was computed for
  Acceleration acc_;
};

// The predictor named `kind` ("pss", "extrapolation" or "pursuit"). Throws pss::Error for any
// other name. `world` and `planner` must outlive it.
std::unique_ptr<Predictor> make_predictor(std::string_view kind, const World& world,
                                          const ValueIterationPlanner& planner);

}  // namespace pss
