// The motion model of the synchro-drive (paper 3.1): the robot is commanded by translational and
// rotational accelerations that stay constant between commands. The exact motion integrates
//   x(t) = x0 + ∫ v(t) cos θ(t) dt,  y(t) = y0 + ∫ v(t) sin θ(t) dt,
//   v(t) = v0 + a_v t,  θ(t) = θ0 + ω0 t + ½ a_ω t².
// The paper writes y(t) = y0 - ∫ v sin θ dt because its y axis points the other way; here poses
// follow REP-103 (x forward, y left, θ counter-clockwise), so the sign is plus.
// The extrapolation steps the closed-form circular arcs of constant (v, ω) instead, then advances
// v and ω by the accelerations ("the iterative scheme").
#pragma once

#include <Eigen/Core>
#include <cmath>

#include "pss/predictor/robot.hpp"
#include "pss/predictor/types.hpp"

namespace pss {

struct RobotState {
  Pose2 pose;
  double v = 0.0;      // translational velocity, m/s
  double omega = 0.0;  // rotational velocity, rad/s
};

struct Acceleration {
  double v = 0.0;      // m/s^2
  double omega = 0.0;  // rad/s^2
};

// The coordinates of the world point p in the frame of a robot at `pose` (x ahead, y left), for
// double or float points.
template <typename Scalar>
Eigen::Matrix<Scalar, 2, 1> to_robot_frame(const Pose2& pose,
                                           const Eigen::Matrix<Scalar, 2, 1>& p) {
  const Scalar c = static_cast<Scalar>(std::cos(pose.theta));
  const Scalar s = static_cast<Scalar>(std::sin(pose.theta));
  const Scalar dx = p.x() - static_cast<Scalar>(pose.x), dy = p.y() - static_cast<Scalar>(pose.y);
  return {c * dx + s * dy, -s * dx + c * dy};
}

// The closed-form arc of 3.1: the pose after driving with constant (v, omega) for dt. A straight
// line when omega is 0; computed through sin(x)/x so that it is smooth and exact near omega = 0.
// The returned heading is wrapped into [-pi, pi).
Pose2 arc_step(const Pose2& pose, double v, double omega, double dt);

// One step of the iterative scheme of 3.1: the pose follows the arc of the current (v, omega)
// for dt, then v and omega advance by a * dt and are clamped to the limits (v in
// [v_min, v_max], |omega| <= omega_max). The accelerations themselves are not clamped to
// acc_v / acc_omega: choosing admissible accelerations is the caller's (the dynamic window's).
RobotState step_motion(const RobotState& s, const Acceleration& a, double dt,
                       const DriveLimits& limits);

// The exact integral of 3.1 for constant accelerations over dt, without clamping: the reference
// the arc steps are measured against. Adaptive Simpson quadrature to about 1e-12 m.
RobotState exact_motion(const RobotState& s, const Acceleration& a, double dt);

}  // namespace pss
