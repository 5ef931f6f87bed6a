// The baselines PSS is measured against.
//
// Extrapolator: the paper's comparison (sections 3.1 and 4): the robot keeps the last motion
// vector received, so it moves on the circular arc of the sync's constant (v, omega) — "since
// the extrapolation does not change the velocities of the robot during a transmission gap, the
// robot moves on a circular trajectory". Obstacles are ignored. This is `--predictor
// extrapolation`. The 3.1 scheme also allows advancing v and omega by the sync's accelerations
// between arc steps, clamped to the drive limits; that variant is available
// (ExtrapolationParams::use_acceleration) but is not what the paper's Figures 5, 7 and 9 show.
//
// PursuitPredictor: a planner-pursuit baseline, to show what the full scheme earns over a
// simple one: the grid shortest path from the sync's pose to its goal, followed by pure pursuit
// at the speed seen in the sync, starting with the sync's turn rate, braking to stop at the
// goal; no sensors and no collision avoidance. A sync that carries the robot's own plan (`path`)
// has that followed instead, to its end. Without a goal or a plan (or a path) it extrapolates.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "pss/predictor/motion_model.hpp"
#include "pss/predictor/predictor.hpp"
#include "pss/predictor/robot.hpp"

namespace pss {

class World;
class ValueIterationPlanner;

struct ExtrapolationParams {
  bool use_acceleration = false;  // false: constant (v, omega) arcs, the paper's extrapolation
  double step = 0.05;             // seconds per 3.1 step when accelerations are applied
  DriveLimits limits;             // clamps v and omega when accelerations are applied
};

class Extrapolator : public Predictor {
 public:
  explicit Extrapolator(ExtrapolationParams params = {}) : params_(params) {}
  std::string_view name() const override { return "extrapolation"; }
  void sync(const SyncMessage& m) override { sync_ = m; }
  PredictedState predict(double t) override;

 private:
  ExtrapolationParams params_;
};

struct PursuitParams {
  double step = 0.05;           // seconds per 3.1 step
  double lookahead = 1.0;       // metres along the path to the pursued point
  double goal_tolerance = 0.3;  // metres: within this of the goal the robot stops
};

class PursuitPredictor : public RolloutPredictor {
 public:
  PursuitPredictor(const World& world, const ValueIterationPlanner& planner,
                   PursuitParams params = {});
  std::string_view name() const override { return "pursuit"; }

  const std::vector<Eigen::Vector2d>& path() const { return path_; }

 protected:
  void begin(const SyncMessage& m) override;
  Acceleration command(const RobotState& s, std::int64_t k) override;

 private:
  const ValueIterationPlanner& planner_;
  PursuitParams params_;
  std::vector<Eigen::Vector2d> path_;  // empty: extrapolate
  std::size_t segment_ = 0;            // the path segment the robot is on
  double speed_ = 0.0;
  bool at_goal_ = false;
};

}  // namespace pss
