// Worlds and sync streams the PSS tests share (pss_predictor_test, rollout_control_test,
// speed_profile_test): walled corridors with a B21, and streams of a robot shuttling, held up,
// leaving its stops and driving through its goals.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include "pss/predictor/mesh.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/rng.hpp"
#include "pss/predictor/sync_message.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss::test {

using Box2 = Eigen::AlignedBox2d;

inline SyncMessage sync_at(double stamp, Pose2 pose, double v, double omega,
                           std::optional<Eigen::Vector2d> goal = {}) {
  SyncMessage m;
  m.stamp = stamp;
  m.pose = pose;
  m.v = v;
  m.omega = omega;
  m.goal = goal;
  return m;
}

inline double clearance(const Pose2& p, const std::vector<Box2>& boxes) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& b : boxes) best = std::min(best, b.exteriorDistance(Eigen::Vector2d(p.x, p.y)));
  return best;
}

// A world of walls 2 m high (each also kept in `boxes`) on a floor under all of them, and a B21.
inline std::unique_ptr<World> walled(const char* name, const std::vector<Box2>& walls,
                                     std::vector<Box2>& boxes) {
  TriangleMesh mesh;
  Box2 all;
  for (const Box2& w : walls) {
    mesh.add_box({static_cast<float>(w.min().x()), static_cast<float>(w.min().y()), 0.0f},
                 {static_cast<float>(w.max().x()), static_cast<float>(w.max().y()), 2.0f}, 0);
    boxes.push_back(w);
    all.extend(w);
  }
  mesh.add_box({static_cast<float>(all.min().x()), static_cast<float>(all.min().y()), -0.05f},
               {static_cast<float>(all.max().x()), static_cast<float>(all.max().y()), 0.0f}, 1);
  Material floor = plaster_material();
  floor.name = "floor";
  return std::make_unique<World>(name, std::move(mesh),
                                 std::vector<Material>{plaster_material(), floor},
                                 load_robot(test::models_dir() / "b21" / "b21.json"));
}

inline Box2 wall(double x0, double y0, double x1, double y1) {
  return {Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y1)};
}

// An L-shaped corridor 2 m wide: east along y = 0 from x = 0 to 10, then north along x = 9 up to
// y = 10. Walls 0.1 m thick.
inline std::unique_ptr<World> l_corridor(std::vector<Box2>& boxes) {
  return walled("l-corridor",
                {
                    wall(-0.1, -1.1, 10.1, -1.0),  // south
                    wall(-0.1, 1.0, 8.0, 1.1),     // north of the east leg
                    wall(-0.1, -1.0, 0.0, 1.0),    // west end
                    wall(10.0, -1.1, 10.1, 10.1),  // east
                    wall(7.9, 1.0, 8.0, 10.0),     // west of the north leg
                    wall(7.9, 10.0, 10.1, 10.1),   // north end
                },
                boxes);
}

// A corridor 2 m wide along y = 0 from x = 0 to 12, closed at both ends, and across it at
// x = 5 a wall with a door `door` wide about y = 0 (0: none). Walls 0.1 m thick.
inline std::unique_ptr<World> corridor_with_door(double door, std::vector<Box2>& boxes) {
  return walled("corridor",
                {
                    wall(-0.1, -1.1, 12.1, -1.0),       // south
                    wall(-0.1, 1.0, 12.1, 1.1),         // north
                    wall(-0.1, -1.0, 0.0, 1.0),         // west end
                    wall(12.0, -1.0, 12.1, 1.0),        // east end
                    wall(5.0, -1.0, 5.1, -0.5 * door),  // the door's south jamb
                    wall(5.0, 0.5 * door, 5.1, 1.0),    // its north jamb
                },
                boxes);
}

class LCorridor : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = l_corridor(boxes_);
    planner_ = std::make_unique<ValueIterationPlanner>(*world_);
  }
  std::vector<Box2> boxes_;
  std::unique_ptr<World> world_;
  std::unique_ptr<ValueIterationPlanner> planner_;
};

// a long stream: a robot shuttling along the box room between two goals, its speed varying,
// standing at each end for a while; a sync a second
inline std::vector<SyncMessage> shuttle(std::size_t count) {
  std::vector<SyncMessage> out;
  Rng rng(11);
  double x = 1.0, dir = 1.0, wait = 0.0;
  for (std::size_t i = 0; i < count; ++i) {
    const double v = wait > 0.0 ? 0.0 : 0.25 + 0.1 * rng.uniform();
    const Eigen::Vector2d goal(dir > 0 ? 7.0 : 1.0, 2.0);
    SyncMessage m =
        sync_at(static_cast<double>(i), {x, 2.0, dir > 0 ? 0.0 : 3.14159}, v, 0.0, goal);
    m.seq = i;
    out.push_back(m);
    if (wait > 0.0) {
      wait -= 1.0;
      continue;
    }
    x += dir * v;
    if ((dir > 0 && x >= 7.0) || (dir < 0 && x <= 1.0)) {
      x = std::clamp(x, 1.0, 7.0);
      dir = -dir;
      wait = 3.0;
    }
  }
  return out;
}

// A robot held up on its way along y = 2 to a goal 30 m on, a sync every 6 s: standing at each
// sync, it is where it stood at the next (stuck) or `gets_going` m on.
inline std::vector<SyncMessage> held_up(int n, double gets_going) {
  std::vector<SyncMessage> stream;
  double x = 2.0;
  for (int i = 0; i < n; ++i) {
    stream.push_back(sync_at(6.0 * i, {x, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(x + 30.0, 2.0)));
    x += gets_going;
  }
  return stream;
}

// Just held up, the robot got going (2.5 m on by the next sync, as in held_up(8, 2.5)); then
// held up at x = 22 for good, a sync every 6 s.
inline std::vector<SyncMessage> held_up_then_stuck() {
  auto stream = held_up(8, 2.5);  // x = 2 .. 19.5, stamps 0 .. 42
  for (int i = 0; i < 6; ++i)
    stream.push_back(
        sync_at(48.0 + 6.0 * i, {22.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(52.0, 2.0)));
  return stream;
}

// A robot that, at each of its stops, turns at 0.3 rad/s and leaves along the heading 2 s of
// that turn give it (0.6 rad on), 0.9 m on by the next sync 6 s later; between stops it drives at
// 0.3 m/s. `leave` sets the direction it leaves in, relative to its heading at the stop, and
// `turn` its turn rate at the stop.
inline std::vector<SyncMessage> stops_and_leaves(
    int stops, const std::function<double(int)>& leave,
    const std::function<double(int)>& turn = [](int) { return 0.3; }) {
  std::vector<SyncMessage> stream;
  double t = 0.0;
  for (int i = 0; i < stops; ++i) {
    const Eigen::Vector2d stop(2.0 + 0.5 * (i % 4), 2.0 + 0.5 * (i % 3));
    const double theta = 0.4 * i;
    stream.push_back(sync_at(t, {stop.x(), stop.y(), theta}, 0.0, turn(i), stop));
    const double heading = theta + leave(i);
    const Eigen::Vector2d on = stop + 0.9 * Eigen::Vector2d(std::cos(heading), std::sin(heading));
    stream.push_back(sync_at(t + 6.0, {on.x(), on.y(), heading}, 0.3, 0.0, on));
    t += 12.0;
  }
  return stream;
}

// A robot that drives along y = 3 at 0.5 m/s, a sync every 6 s, each with a goal 1 m ahead:
// the next sync finds it 3 m on (it goes on beyond its goals) or at that goal (it stops there).
inline std::vector<SyncMessage> through_goals(int n, bool goes_on) {
  std::vector<SyncMessage> stream;
  double x = 2.0;
  for (int i = 0; i < n; ++i) {
    stream.push_back(sync_at(6.0 * i, {x, 3.0, 0.0}, 0.5, 0.0, Eigen::Vector2d(x + 1.0, 3.0)));
    x += goes_on ? 3.0 : 1.0;
  }
  return stream;
}

}  // namespace pss::test
