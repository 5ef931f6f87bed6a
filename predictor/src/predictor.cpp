#include "pss/predictor/predictor.hpp"

#include <cassert>
#include <cmath>
#include <string>

#include "pss/predictor/extrapolation.hpp"
#include "pss/predictor/pss_predictor.hpp"

namespace pss {

namespace {

// velocities decaying towards a standstill reach denormal values (1e-300 m/s): they are 0
double flushed(double v) {
  constexpr double kStill = 1e-12;
  return std::abs(v) < kStill ? 0.0 : v;
}

}  // namespace

nlohmann::ordered_json prediction_json(const PredictedState& s, std::string_view predictor) {
  nlohmann::ordered_json j = {{"t", s.t},
                              {"x", s.pose.x},
                              {"y", s.pose.y},
                              {"theta", s.pose.theta},
                              {"v", flushed(s.v)},
                              {"omega", flushed(s.omega)},
                              {"since_sync", s.since_sync},
                              {"predictor", std::string(predictor)}};
  if (s.spread) j["spread"] = *s.spread;
  return j;
}

RolloutPredictor::RolloutPredictor(const DriveLimits& limits, double step_dt)
    : limits_(limits), step_dt_(step_dt) {
  assert(step_dt > 0.0 && "RolloutPredictor: the step must be positive");
}

void RolloutPredictor::sync(const SyncMessage& m) {
  sync_ = m;
  learn(m);
  restart();
}

void RolloutPredictor::resynchronise(const SyncMessage& m) {
  sync_ = m;
  restart();
}

void RolloutPredictor::restart() {
  state_ = sync_->state();
  state_.pose.theta = wrap_angle(state_.pose.theta);
  k_ = 0;
  commanded_ = -1;
  begin(*sync_);
}

void RolloutPredictor::ensure_command() {
  if (commanded_ == k_) return;
  acc_ = command(state_, k_);
  commanded_ = k_;
}

PredictedState RolloutPredictor::predict(double t) {
  assert(synced() && "predict() before sync()");
  // the difference first: stamps may be Unix times, where t itself has ~0.2 us resolution
  const double since = t - sync_->stamp;
  if (since <= 0.0) {
    const RobotState s = sync_->state();
    return {t, {s.pose.x, s.pose.y, wrap_angle(s.pose.theta)}, s.v, s.omega, since, {}};
  }

  // an earlier time than the rollout has reached: start over from the sync
  if (since < static_cast<double>(k_) * step_dt_) restart();

  // whole grid steps up to the query, then the remainder from the last grid state
  while (static_cast<double>(k_ + 1) * step_dt_ <= since) {
    ensure_command();
    state_ = step_motion(state_, acc_, step_dt_, limits_);
    ++k_;
  }
  RobotState s = state_;
  const double rest = since - static_cast<double>(k_) * step_dt_;
  if (rest > 0.0) {
    ensure_command();
    s = step_motion(state_, acc_, rest, limits_);
  }
  return {t, s.pose, s.v, s.omega, since, {}};
}

std::unique_ptr<Predictor> make_predictor(std::string_view kind, const World& world,
                                          const ValueIterationPlanner& planner) {
  if (kind == "pss") return std::make_unique<PssPredictor>(world, planner);
  if (kind == "extrapolation") return std::make_unique<Extrapolator>();
  if (kind == "pursuit") return std::make_unique<PursuitPredictor>(world, planner);
  throw Error("unknown predictor '" + std::string(kind) +
              "' (expected pss, extrapolation or pursuit)");
}

}  // namespace pss
