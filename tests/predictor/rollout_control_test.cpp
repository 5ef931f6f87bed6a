// How a PSS rollout decides (rollout_control.hpp): around a corner where extrapolation drives into
// the wall, dwelling at the goal, going on through a door the dynamic window's footprint does not
// fit but never through a wall, keeping its speed into gentle turns, driving on without a goal.
#include "pss/predictor/rollout_control.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include "pss/predictor/extrapolation.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/pss_predictor.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/world.hpp"
#include "pss_worlds.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using Box2 = Eigen::AlignedBox2d;
using test::LCorridor;

// A control of the default parameters on `world`, begun from `m` with the data sheet's limits, a
// cruise speed of 0.4 m/s and a look-ahead of 1.5 m.
struct Control {
  Control(const World& world, const SyncMessage& m)
      : planner(world), control(world, planner, params), sensors(world) {
    const DriveLimits& sheet = world.robot().limits;
    control.begin(m, {sheet, {0.4, sheet.omega_max, sheet.acc_v, sheet.acc_omega}, 0.4, 2.0, 1.5},
                  profile);
  }
  // grid step k's accelerations from s, the sensors simulated (ideal) where the control asks
  Acceleration at(const RobotState& s, std::int64_t k) {
    if (const auto stays = control.at_stop(s, k)) return *stays;
    return control.decide(s, k, sensors.scan(s.pose, nullptr));
  }
  PssParams params;
  ValueIterationPlanner planner;
  SpeedProfile profile;
  RolloutControl control;
  SensorSimulator sensors;
};

using test::clearance;
using test::corridor_with_door;
using test::sync_at;

TEST_F(LCorridor, PssTurnsIntoTheCorridorWhereExtrapolationDrivesIntoTheWall) {
  const SyncMessage m = sync_at(100.0, {2.0, 0.0, 0.0}, 0.5, 0.0, Eigen::Vector2d(9.0, 8.0));
  PssPredictor pss(*world_, *planner_);
  Extrapolator extrapolation;
  pss.sync(m);
  extrapolation.sync(m);
  const double radius = world_->robot().radius;
  for (double dt = 0.5; dt <= 30.0; dt += 0.5) {
    const PredictedState p = pss.predict(100.0 + dt);
    ASSERT_GE(clearance(p.pose, boxes_), radius) << "at +" << dt << " s";
  }
  // 7 m east and 8 m north at up to 0.5 m/s: round the corner after 30 s, near the goal
  const PredictedState p = pss.predict(130.0);
  EXPECT_GT(p.pose.y, 5.0);
  EXPECT_LT(std::hypot(p.pose.x - 9.0, p.pose.y - 8.0), 0.5);
  // the extrapolation goes straight on, through the east wall
  EXPECT_GT(extrapolation.predict(120.0).pose.x, 10.0);
}

TEST(PssPredictor, StopsAndDwellsAtTheGoal) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  p.sync(sync_at(0.0, {1.0, 2.0, 0.0}, 0.3, 0.0, Eigen::Vector2d(5.0, 2.5)));
  const PredictedState at = p.predict(25.0);
  EXPECT_TRUE(p.at_goal());
  // stops within the tolerance plus what braking from the approach speed adds
  EXPECT_LT(std::hypot(at.pose.x - 5.0, at.pose.y - 2.5), 0.5);
  EXPECT_NEAR(at.v, 0.0, 1e-9);
  const PredictedState later = p.predict(60.0);
  EXPECT_EQ(later.pose.x, at.pose.x);
  EXPECT_EQ(later.pose.y, at.pose.y);
}

TEST(PssPredictor, ARolloutHeldInPlaceByTheWindowGoesOnAlongThePlan) {
  // a door 0.64 m wide: the planner's way goes through it (the B21 is 0.52 m across), but the
  // dynamic window's footprint, the radius and its safety margin, is 0.62 m across and touches
  // the jambs, so the window stops the robot before the door and holds it there; the real robot
  // got through, and so does the rollout, along the plan, once held longer than unstick_time
  std::vector<Box2> boxes;
  const auto world = corridor_with_door(0.64, boxes);
  const ValueIterationPlanner planner(*world);
  const SyncMessage m = sync_at(0.0, {1.0, 0.0, 0.0}, 0.3, 0.0, Eigen::Vector2d(9.0, 0.0));
  PssParams never;
  never.unstick_time = 0.0;
  PssPredictor held(*world, planner, never), freed(*world, planner);
  held.sync(m);
  freed.sync(m);
  const PredictedState stood = held.predict(40.0);
  EXPECT_LT(stood.pose.x, 5.0);  // in the door's mouth, its centre short of the wall's face
  EXPECT_NEAR(stood.v, 0.0, 1e-9);
  double closest = std::numeric_limits<double>::infinity();
  for (double t = 0.5; t <= 40.0; t += 0.5)
    closest = std::min(closest, clearance(freed.predict(t).pose, boxes));
  const PredictedState end = freed.predict(40.0);
  EXPECT_TRUE(freed.at_goal());
  // stopped within the goal's tolerance plus what braking from 0.3 m/s adds
  EXPECT_LT(std::hypot(end.pose.x - 9.0, end.pose.y), 0.5);
  // through the door, not through a jamb: the B21 itself touched nothing
  EXPECT_GT(closest, world->robot().radius);
}

TEST(PssPredictor, NeverGoesOnThroughAWallTheWindowStopsItBefore) {
  // a door narrower than the B21 (0.4 m, the robot 0.52 m across) and a wall without one: the
  // planner has no path to the goal beyond, the rollout heads for the goal itself and the window
  // stops it before the wall, where it stays (the way on is unknown, not blocked by the map's
  // noise); synced driving straight at it and turning
  for (const double door : {0.4, 0.0}) {
    for (const double omega : {0.0, 0.3}) {
      std::vector<Box2> boxes;
      const auto world = corridor_with_door(door, boxes);
      const ValueIterationPlanner planner(*world);
      PssPredictor p(*world, planner);
      p.sync(sync_at(0.0, {1.0, 0.0, 0.0}, 0.3, omega, Eigen::Vector2d(9.0, 0.0)));
      double closest = std::numeric_limits<double>::infinity();
      for (double t = 0.5; t <= 40.0; t += 0.5)
        closest = std::min(closest, clearance(p.predict(t).pose, boxes));
      EXPECT_LT(p.predict(40.0).pose.x, 5.0) << "door " << door << ", turn rate " << omega;
      // the footprint touched nothing (the window stops it its safety margin short of a wall)
      EXPECT_GT(closest, world->robot().radius) << "door " << door << ", turn rate " << omega;
    }
  }
}

TEST(PssPredictor, KeepsItsSpeedIntoAGentleTurnAndTurnsOnTheSpotTowardsAGoalBehind) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  // the goal 0.5 rad off the heading (within slow_from, 45 degrees): on at the sync's speed (the
  // one sync that drives is the cruise speed)
  const SyncMessage gentle = sync_at(0.0, {1.0, 2.0, 0.5}, 0.4, 0.0, Eigen::Vector2d(7.0, 2.0));
  PssParams from_0;
  from_0.slow_from = 0.0;
  PssPredictor keeps(*world, planner), slows(*world, planner, from_0);
  keeps.sync(gentle);
  slows.sync(gentle);
  EXPECT_NEAR(keeps.predict(1.0).v, 0.4, 1e-9);
  // slowed from a bearing error of 0: by 1 s the path's arc has 63% of the say (the sync's turn
  // rate fades with e^-1), and cos(0.5) = 0.88 of the speed would take 8% off; at least 3%
  // leaves for the error the turn has taken off by then (0.376 m/s as measured)
  EXPECT_LT(slows.predict(1.0).v, 0.97 * 0.4);
  // the goal behind: it turns on the spot (within 0.1 m: the window's decisions creep) towards
  // it before it drives
  PssPredictor turns(*world, planner);
  turns.sync(sync_at(0.0, {4.0, 2.0, std::numbers::pi}, 0.0, 0.0, Eigen::Vector2d(7.0, 2.0)));
  const PredictedState turned = turns.predict(2.5);
  EXPECT_LT(std::hypot(turned.pose.x - 4.0, turned.pose.y - 2.0), 0.1);
  EXPECT_LT(std::abs(turned.pose.theta), 1.2);  // from pi, most of the way to the goal's 0
  // and then drives: 0.3 m on by 5 s (0.51 m as measured; on the spot it would stay at 4.0)
  EXPECT_GT(turns.predict(5.0).pose.x, 4.3);
}

TEST(PssPredictor, WithoutAGoalKeepsItsHeadingAndStopsBeforeTheWall) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  p.sync(sync_at(0.0, {1.0, 2.0, 0.0}, 0.4, 0.0));
  const PredictedState mid = p.predict(5.0);
  EXPECT_NEAR(mid.pose.y, 2.0, 1e-6);  // straight on: no reason to turn
  EXPECT_NEAR(mid.v, 0.4, 1e-9);       // at the sync's speed
  const PredictedState end = p.predict(40.0);
  EXPECT_LT(end.pose.x, 8.0 - world->robot().radius);
  EXPECT_GT(end.pose.x, 6.5);  // slowed before the wall, not long before it
  EXPECT_NEAR(end.v, 0.0, 1e-9);
}

TEST(PssPredictor, OnTheOfficeReachesAnOfficeThroughItsDoor) {
  const auto world = World::load(test::office_manifest());
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  const Pose2 start = *world->start();
  // office 3's centre, through its door at x = 10.5 (models/office/README.md)
  p.sync(sync_at(0.0, start, 0.4, 0.0, Eigen::Vector2d(11.25, 3.72)));
  for (double t = 1.0; t <= 60.0; t += 1.0) {
    const PredictedState s = p.predict(t);
    ASSERT_FALSE(world->pose_problem(s.pose).has_value()) << "at " << t << " s";
  }
  EXPECT_TRUE(p.at_goal());
}

TEST(RolloutControl, ContinuesTheSyncsMotionAndTakesThePlansTargetWhenTheWindowAdmitsIt) {
  // driving east at 0.3 m/s down the middle of an open room towards a goal 5 m ahead
  const auto world = test::box_room(10.0f, 4.0f);
  const SyncMessage m = sync_at(0.0, {2.0, 2.0, 0.0}, 0.3, 0.0, Eigen::Vector2d(7.0, 2.0));
  Control c(*world, m);
  ASSERT_TRUE(c.control.target());
  // the planner's target is on the way (the look-ahead's 1.5 m on, within a cell of 5 cm)
  EXPECT_GT(c.control.target()->x(), 2.0);
  EXPECT_NEAR(c.control.target()->y(), 2.0, 0.05);
  // right after the sync it keeps what it was doing: the sync's speed, no turn on a straight
  // path (1e-6: the path's cells are 5 cm apart)
  const Acceleration a = c.at(m.state(), 0);
  EXPECT_EQ(c.control.last_decision().outcome, DwaDecision::Outcome::drive);
  EXPECT_DOUBLE_EQ(c.control.last_decision().v, 0.3);
  EXPECT_NEAR(c.control.last_decision().omega, 0.0, 1e-6);
  EXPECT_NEAR(a.v, 0.0, 1e-12);
  // between decisions (4 Hz: every 5th step of 0.05 s) the accelerations hold
  const Acceleration held = c.at(m.state(), 1);
  EXPECT_EQ(held.v, a.v);
  EXPECT_EQ(held.omega, a.omega);
  // a second on, its speed relaxes towards the cruise speed of 0.4 m/s: 0.4 - 0.1 exp(-1 / 2)
  const RobotState on{{2.3, 2.0, 0.0}, 0.3, 0.0};
  c.at(on, 20);
  EXPECT_NEAR(c.control.last_decision().v, 0.4 - 0.1 * std::exp(-0.5), 1e-9);
}

TEST(RolloutControl, AtItsGoalItBrakesWithoutAskingTheSensors) {
  const auto world = test::box_room(10.0f, 4.0f);
  // within the goal's tolerance, still moving at 0.2 m/s
  const SyncMessage m = sync_at(0.0, {5.0, 2.0, 0.0}, 0.2, 0.0, Eigen::Vector2d(5.1, 2.0));
  Control c(*world, m);
  const auto stays = c.control.at_stop(m.state(), 0);
  ASSERT_TRUE(stays);
  EXPECT_TRUE(c.control.at_goal());
  EXPECT_LT(stays->v, 0.0);  // braking
  // it drove to this goal (the sync did not stand at it): arrived at once
  ASSERT_TRUE(c.control.arrived());
  EXPECT_EQ(*c.control.arrived(), 0.0);
}

TEST(RolloutControl, WithoutAGoalKeepsTheSyncsHeadingItsSpeedRelaxingToTheCruiseSpeed) {
  const auto world = test::box_room(10.0f, 4.0f);
  const SyncMessage m = sync_at(0.0, {2.0, 2.0, 0.0}, 0.25, 0.0);
  Control c(*world, m);
  ASSERT_TRUE(c.control.target());
  // far along the heading; right after the sync, its own speed, a second on relaxing towards
  // the cruise speed of 0.4 m/s as with a goal (0.4 - 0.15 exp(-1 / 2))
  EXPECT_GT(c.control.target()->x(), 50.0);
  EXPECT_EQ(c.control.window_limits().v_max, 0.4);
  c.at(m.state(), 0);
  EXPECT_DOUBLE_EQ(c.control.last_decision().v, 0.25);
  c.at({{2.25, 2.0, 0.0}, 0.25, 0.0}, 20);
  EXPECT_NEAR(c.control.last_decision().v, 0.4 - 0.15 * std::exp(-0.5), 1e-9);
}

TEST(RolloutControl, StandingWithoutAGoalItStays) {
  // (the stream has shown no robot leaving a stop: it stays for good)
  const auto world = test::box_room(10.0f, 4.0f);
  const SyncMessage m = sync_at(0.0, {2.0, 2.0, 0.0}, 0.0, 0.0);
  Control c(*world, m);
  const auto stays = c.control.at_stop(m.state(), 0);
  ASSERT_TRUE(stays);
  EXPECT_EQ(stays->v, 0.0);
  EXPECT_TRUE(c.control.at_goal());
  EXPECT_FALSE(c.control.arrived());  // it did not drive there
}

// A room 12 m x 6 m split at x = 6 by a wall with two doors 1 m wide, about y = 1 and y = 5.
std::unique_ptr<World> two_doors(std::vector<Box2>& boxes) {
  return test::walled("two-doors",
                      {
                          test::wall(-0.1, -0.1, 12.1, 0.0),  // south
                          test::wall(-0.1, 6.0, 12.1, 6.1),   // north
                          test::wall(-0.1, 0.0, 0.0, 6.0),    // west
                          test::wall(12.0, 0.0, 12.1, 6.0),   // east
                          test::wall(6.0, 0.0, 6.1, 0.5),     // the middle wall, below door A
                          test::wall(6.0, 1.5, 6.1, 4.5),     // between the doors
                          test::wall(6.0, 5.5, 6.1, 6.0),     // above door B
                      },
                      boxes);
}

TEST(RolloutControl, APlanThroughADoorIsFollowedWhereThePlannerWouldGoTheOtherWay) {
  std::vector<Box2> boxes;
  const auto world = two_doors(boxes);
  const ValueIterationPlanner planner(*world);
  // at (2, 1) heading east for a goal at (10, 1): the planner's way is door A, straight on; the
  // robot's own plan goes round by door B
  SyncMessage m = sync_at(0.0, {2.0, 1.0, 0.0}, 0.3, 0.0, Eigen::Vector2d(10.0, 1.0));
  m.path = {{3.0, 2.5}, {5.0, 5.0}, {6.05, 5.0}, {7.0, 5.0}, {9.0, 2.5}, {10.0, 1.0}};
  PssPredictor with_plan(*world, planner), without(*world, planner);
  with_plan.sync(m);
  SyncMessage bare = m;
  bare.path.clear();
  without.sync(bare);
  // where each crosses the middle wall: through door B with its plan, door A without
  auto crossing = [](PssPredictor& p) {
    for (double t = 0.0; t < 120.0; t += 0.1)
      if (const PredictedState q = p.predict(t); q.pose.x >= 6.05) return q.pose.y;
    return -1.0;
  };
  EXPECT_GT(crossing(with_plan), 4.5);
  EXPECT_LT(crossing(without), 1.5);
  EXPECT_GE(crossing(without), 0.5);
  // and it ends at the plan's end, the goal
  const PredictedState end = with_plan.predict(120.0);
  EXPECT_LT(std::hypot(end.pose.x - 10.0, end.pose.y - 1.0), 0.5);  // (the goal's tolerance and
                                                                    // braking from its approach)
}

TEST(RolloutControl, APlanThroughAWallIsFollowedWhereItCanBeAndTheRobotStaysInFreeSpace) {
  // a corridor closed by a wall at x = 5; the plan runs straight through it
  std::vector<Box2> boxes;
  const auto world = test::corridor_with_door(0.0, boxes);
  const ValueIterationPlanner planner(*world);
  SyncMessage m = sync_at(0.0, {2.0, 0.0, 0.0}, 0.4, 0.0);
  for (double x = 2.5; x <= 10.0; x += 0.5) m.path.emplace_back(x, 0.0);
  PssPredictor p(*world, planner);
  p.sync(m);
  double farthest = 0.0;
  for (double t = 0.0; t <= 30.0; t += 0.1) {
    const PredictedState q = p.predict(t);
    // (the footprint, 0.26 m of the B21, stays clear of every wall)
    ASSERT_GT(test::clearance(q.pose, boxes), world->robot().radius - 1e-6) << t;
    farthest = std::max(farthest, q.pose.x);
  }
  // followed up to the wall: it got there (within the window's safety margin of it)
  EXPECT_GT(farthest, 4.0);
  EXPECT_LT(farthest, 5.0);
}

TEST(RolloutControl, WhereRobotsDroveTurnsARolloutWithoutAGoalAtTheCorner) {
  std::vector<Box2> boxes;
  const auto world = test::l_corridor(boxes);
  const ValueIterationPlanner planner(*world);
  // three times round the corner without a goal, a sync every 2 s at 0.5 m/s: east along y = 0,
  // turned north at the corner, then north along x = 9
  std::vector<SyncMessage> stream;
  double t = 0.0;
  for (int lap = 0; lap < 3; ++lap) {
    for (double x = 1.0; x <= 9.0; x += 1.0, t += 2.0)
      stream.push_back(sync_at(t, {x, 0.0, x < 9.0 ? 0.0 : 0.5 * std::numbers::pi}, 0.5, 0.0));
    for (double y = 1.0; y <= 9.0; y += 1.0, t += 2.0)
      stream.push_back(sync_at(t, {9.0, y, 0.5 * std::numbers::pi}, 0.5, 0.0));
    t += 20.0;  // and back to the start, unseen
  }
  stream.push_back(sync_at(t, {3.0, 0.0, 0.0}, 0.5, 0.0));
  PssParams params, no_flow;
  no_flow.flow = false;
  PssPredictor learned(*world, planner, params), blind(*world, planner, no_flow);
  for (const auto& m : stream) {
    learned.sync(m);
    blind.sync(m);
  }
  ASSERT_NE(learned.flow(), nullptr);
  // 32 s on: round the corner (the window turns it slowly in the corner's tight room) and 3 m up
  // the north leg, where the robot went before; without the map it stays in the east leg, held
  // at its end
  EXPECT_GT(learned.predict(t + 32.0).pose.y, 3.0);
  EXPECT_LT(blind.predict(t + 32.0).pose.y, 0.5);
}

}  // namespace
}  // namespace pss
