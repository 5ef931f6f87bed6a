// PSS (paper section 3): around a corner where extrapolation drives into the wall, resyncing
// mid-rollout, determinism of forward and restarted rollouts, dwelling at the goal, going on
// through a door the dynamic window's footprint does not fit, driving on without a goal,
// learning the cruise speed and the look-ahead from the sync stream, and leaving a stop as the
// stream shows the robot leaving them.
#include "pss/predictor/pss_predictor.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include "pss/predictor/extrapolation.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using Box2 = Eigen::AlignedBox2d;

SyncMessage sync_at(double stamp, Pose2 pose, double v, double omega,
                    std::optional<Eigen::Vector2d> goal = {}) {
  SyncMessage m;
  m.stamp = stamp;
  m.pose = pose;
  m.v = v;
  m.omega = omega;
  m.goal = goal;
  return m;
}

double clearance(const Pose2& p, const std::vector<Box2>& boxes) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& b : boxes) best = std::min(best, b.exteriorDistance(Eigen::Vector2d(p.x, p.y)));
  return best;
}

// A world of walls 2 m high (each also kept in `boxes`) on a floor under all of them, and a B21.
std::unique_ptr<World> walled(const char* name, const std::vector<Box2>& walls,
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

Box2 wall(double x0, double y0, double x1, double y1) {
  return {Eigen::Vector2d(x0, y0), Eigen::Vector2d(x1, y1)};
}

// An L-shaped corridor 2 m wide: east along y = 0 from x = 0 to 10, then north along x = 9 up to
// y = 10. Walls 0.1 m thick.
std::unique_ptr<World> l_corridor(std::vector<Box2>& boxes) {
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
std::unique_ptr<World> corridor_with_door(double door, std::vector<Box2>& boxes) {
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

TEST_F(LCorridor, ForwardQueriesEqualAFreshRollout) {
  const SyncMessage m = sync_at(1700000000.25, {2.0, 0.2, 0.1}, 0.4, 0.05,
                                Eigen::Vector2d(9.0, 8.0));  // a Unix-time stamp
  PssPredictor forward(*world_, *planner_);
  forward.sync(m);
  for (double dt = 0.3; dt <= 14.0; dt += 0.7) {
    const double t = m.stamp + dt;
    const PredictedState a = forward.predict(t);
    PssPredictor fresh(*world_, *planner_);
    fresh.sync(m);
    const PredictedState b = fresh.predict(t);
    // the same grid of steps from the sync: bit for bit
    EXPECT_EQ(a.pose.x, b.pose.x) << dt;
    EXPECT_EQ(a.pose.y, b.pose.y) << dt;
    EXPECT_EQ(a.pose.theta, b.pose.theta) << dt;
    EXPECT_EQ(a.v, b.v) << dt;
    EXPECT_EQ(a.t, t);
  }
  // an earlier query restarts from the sync and gives the same answer again
  const PredictedState late = forward.predict(m.stamp + 3.0);
  PssPredictor fresh(*world_, *planner_);
  fresh.sync(m);
  EXPECT_EQ(late.pose.x, fresh.predict(m.stamp + 3.0).pose.x);
}

TEST_F(LCorridor, ResyncMidRolloutJumpsToTheNewSync) {
  const Eigen::Vector2d goal(9.0, 8.0);
  const SyncMessage a = sync_at(10.0, {1.0, 0.0, 0.0}, 0.5, 0.0, goal);
  const SyncMessage b = sync_at(16.0, {9.0, 3.0, 1.5}, 0.4, 0.0, goal);
  PssPredictor p(*world_, *planner_);
  p.sync(a);
  p.predict(15.0);
  p.sync(b);
  // it starts from b at once: b's pose at b's stamp, then on up the north leg
  const PredictedState at_b = p.predict(16.0);
  EXPECT_EQ(at_b.pose.x, 9.0);
  EXPECT_EQ(at_b.pose.y, 3.0);
  EXPECT_EQ(at_b.since_sync, 0.0);
  const PredictedState later = p.predict(20.0);
  EXPECT_GT(later.pose.y, 4.0);
  EXPECT_EQ(later.since_sync, 4.0);
  // the same as a predictor that saw the same two syncs without the queries between them
  PssPredictor q(*world_, *planner_);
  q.sync(a);
  q.sync(b);
  EXPECT_EQ(q.predict(20.0).pose.y, later.pose.y);
}

TEST_F(LCorridor, LearnsTheLookAheadThatPredictsTheStream) {
  // the stream of a robot that is itself a PSS rollout steered with a fixed look-ahead, shuttling
  // round the corner: the learner's shadow with that look-ahead repeats it exactly, the others
  // cut the corner otherwise
  const PssParams defaults;
  for (const std::size_t truth : {std::size_t{0}, defaults.lookahead_candidates.size() - 1}) {
    const double lookahead = defaults.lookahead_candidates[truth];
    PssParams fixed;
    fixed.lookahead_candidates.clear();
    fixed.follow_lookahead = lookahead;
    fixed.ensemble = 0;
    PssPredictor robot(*world_, *planner_, fixed), learner(*world_, *planner_);
    const Eigen::Vector2d ends[] = {{9.0, 9.0}, {1.0, 0.0}};
    SyncMessage m = sync_at(0.0, {1.0, 0.0, 0.0}, 0.3, 0.0, ends[0]);
    int leg = 0;
    for (std::uint64_t i = 0; i < 60; ++i) {
      m.seq = i;
      robot.sync(m);
      learner.sync(m);
      EXPECT_EQ(robot.lookahead(), lookahead);
      // i pairs so far: too few to choose by, the default steers
      if (i < defaults.lookahead_min_pairs) {
        EXPECT_EQ(learner.lookahead(), defaults.follow_lookahead);
      }
      // two seconds on, where the robot is, heading for the other end once at this one
      const PredictedState q = robot.predict(m.stamp + 2.0);
      if ((Eigen::Vector2d(q.pose.x, q.pose.y) - ends[leg]).norm() < 0.3) leg = 1 - leg;
      m = sync_at(q.t, q.pose, q.v, q.omega, ends[leg]);
    }
    ASSERT_GE(learner.lookahead_pairs().size(), 50u);
    EXPECT_EQ(learner.lookahead(), lookahead);
    double others = 0.0;
    for (const auto& pair : learner.lookahead_pairs()) {
      ASSERT_EQ(pair.misses.size(), defaults.lookahead_candidates.size());
      EXPECT_EQ(pair.misses[truth], 0.0);  // the same computation as the robot's
      for (std::size_t k = 0; k < pair.misses.size(); ++k)
        if (k != truth) others += pair.misses[k];
    }
    EXPECT_GT(others, 0.1);  // metres: the corner told them apart
  }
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

TEST(PssPredictor, LearnsTheCruiseSpeedFromTheStream) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  const DriveLimits& lim = world->robot().limits;
  const Eigen::Vector2d goal(7.0, 2.0);
  // before any driving sync: half the data sheet's speed
  p.sync(sync_at(0.0, {1.0, 2.0, 0.0}, 0.0, 0.0, goal));
  EXPECT_DOUBLE_EQ(p.dwa_limits().v_max, 0.5 * lim.v_max);
  // a robot that drives at about 0.30 m/s with one 0.6 m/s spike: the median ignores it
  double t = 6.0;
  for (double v : {0.3, 0.28, 0.3, 0.31, 0.29, 0.3, 0.3, 0.29, 0.3, 0.3, 0.6, 0.0, 0.0})
    p.sync(sync_at(t += 6.0, {1.0, 2.0, 0.0}, v, 0.0, goal));
  EXPECT_DOUBLE_EQ(p.dwa_limits().v_max, 0.3);
  // the turn rate stays within [min_turn_fraction, 1] of the data sheet's
  EXPECT_DOUBLE_EQ(p.dwa_limits().omega_max, 0.25 * lim.omega_max);
  // and the prediction drives no faster than that
  EXPECT_LE(p.predict(t + 3.0).v, 0.3 + 1e-12);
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

// a long stream: a robot shuttling along the box room between two goals, its speed varying,
// standing at each end for a while; a sync a second
std::vector<SyncMessage> shuttle(std::size_t count) {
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

TEST(PssPredictor, ARebuiltPredictorPredictsExactlyWhatTheOriginalDid) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  const auto stream = shuttle(700);  // far more than the learning window
  for (bool spread : {false, true}) {
    // the original: every sync as it arrived
    PssPredictor original(*world, planner);
    original.enable_spread(spread);
    for (const auto& m : stream) original.sync(m);
    // rebuilt from the last learning_window() syncs: learned, the newest synced
    PssPredictor rebuilt(*world, planner);
    rebuilt.enable_spread(spread);
    const std::size_t window = rebuilt.learning_window();
    ASSERT_LT(window, stream.size());
    for (std::size_t i = stream.size() - window; i + 1 < stream.size(); ++i)
      rebuilt.learn(stream[i]);
    rebuilt.sync(stream.back());
    EXPECT_EQ(rebuilt.cruise_speed(), original.cruise_speed());
    EXPECT_EQ(rebuilt.speed_persistence(), original.speed_persistence());
    EXPECT_EQ(rebuilt.lookahead(), original.lookahead());
    ASSERT_EQ(rebuilt.lookahead_pairs().size(), original.lookahead_pairs().size());
    EXPECT_EQ(rebuilt.lookahead_pairs().back().misses, original.lookahead_pairs().back().misses);
    for (double dt : {0.0, 0.7, 3.0, 9.5, 20.0}) {
      const double t = stream.back().stamp + dt;
      const PredictedState a = original.predict(t), b = rebuilt.predict(t);
      EXPECT_EQ(a.pose.x, b.pose.x) << dt;
      EXPECT_EQ(a.pose.y, b.pose.y) << dt;
      EXPECT_EQ(a.v, b.v) << dt;
      EXPECT_EQ(a.spread.has_value(), spread);
      if (spread) {
        EXPECT_EQ(*a.spread, *b.spread) << dt;
      }
    }
  }
}

TEST(PssPredictor, LearnsHowLongTheSyncsSpeedPersists) {
  const auto world = test::box_room(40.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  const Eigen::Vector2d goal(39.0, 2.0);
  // a robot whose reported speed is noise about 0.3 m/s: between syncs 6 s apart it always
  // covers 1.8 m, whatever the sync said
  PssPredictor noisy(*world, planner);
  Rng rng(5);
  for (int i = 0; i < 6; ++i)
    noisy.sync(
        sync_at(6.0 * i, {1.0 + 1.8 * i, 2.0, 0.0}, 0.3 + 0.2 * (rng.uniform() - 0.5), 0.0, goal));
  EXPECT_LE(noisy.speed_persistence(), 1.0);
  // a robot that keeps what it reports: speeds from 0.2 to 0.4, distances to match
  PssPredictor steady(*world, planner);
  double x = 1.0;
  for (int i = 0; i < 6; ++i) {
    const double v = 0.2 + 0.04 * i;
    steady.sync(sync_at(6.0 * i, {x, 2.0, 0.0}, v, 0.0, goal));
    x += 6.0 * v;
  }
  EXPECT_GE(steady.speed_persistence(), 16.0);
}

// A robot held up on its way along y = 2 to a goal 30 m on, a sync every 6 s: standing at each
// sync, it is where it stood at the next (stuck) or `gets_going` m on.
std::vector<SyncMessage> held_up(int n, double gets_going) {
  std::vector<SyncMessage> stream;
  double x = 2.0;
  for (int i = 0; i < n; ++i) {
    stream.push_back(sync_at(6.0 * i, {x, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(x + 30.0, 2.0)));
    x += gets_going;
  }
  return stream;
}

TEST(SpeedProfile, ADrivingRobotsGoalsNearerThanItsTravelDoNotCapItsPersistence) {
  // a robot driving on at 0.2 m/s past goals 1 m ahead (waypoints): 1.2 m on by each next sync,
  // as its own speed kept for good predicts (the goal caps only a held-up robot's travel)
  PssParams params;
  SpeedProfile profile;
  for (int i = 0; i < 8; ++i)
    profile.add(
        sync_at(6.0 * i, {1.2 * i, 2.0, 0.0}, 0.2, 0.0, Eigen::Vector2d(1.2 * i + 1.0, 2.0)));
  EXPECT_GE(profile.speed_persistence(0.5, 4.0, params), 1e9);
}

TEST(SpeedProfile, ASyncStaysStuckWhenTheOneBeforeItLeavesTheHistory) {
  // held up at one place for good, a history of 4: the oldest kept is stuck as it was learned
  PssParams params;
  SpeedProfile profile(4);
  for (const auto& m : held_up(8, 0.0)) profile.add(m);
  for (const auto& m : held_up(8, 0.0)) {
    if (m.stamp < 24.0) continue;
    EXPECT_EQ(profile.start_of(m, params), SpeedProfile::Start::stuck) << m.stamp;
  }
}

TEST(SpeedProfile, LearnsHowSoonAHeldUpRobotGetsGoing) {
  PssParams params;
  SpeedProfile stuck, going, early;
  for (const auto& m : held_up(8, 0.0)) stuck.add(m);
  // at a cruise of 0.5 m/s, 2.5 m in 6 s: 1 s to get going (0.5 (6 - 1 (1 - e^-6)) = 2.5)
  for (const auto& m : held_up(8, 0.5 * (6.0 - (1.0 - std::exp(-6.0))))) going.add(m);
  for (const auto& m : held_up(3, 0.0)) early.add(m);
  EXPECT_GE(stuck.hold_persistence(0.5, 4.0, params), 1e9);  // it stays
  EXPECT_DOUBLE_EQ(going.hold_persistence(0.5, 4.0, params), 1.0);
  // two pairs are fewer than min_samples: the fallback (the driving syncs' persistence)
  EXPECT_DOUBLE_EQ(early.hold_persistence(0.5, 4.0, params), 4.0);
  // the driving syncs' own persistence knows nothing of them
  EXPECT_DOUBLE_EQ(stuck.speed_persistence(0.5, 4.0, params), 4.0);
  // a robot that stayed where the model said: no residual but the default doubt as one pair
  EXPECT_NEAR(stuck.travel_residual(SpeedProfile::Start::held_up, 0.5, 1e9, params),
              0.25 * 0.25 / 8.0, 1e-12);  // the model's travel in 6 s at tau = 1e9 s: 9e-9 m
}

// Just held up, the robot got going (2.5 m on by the next sync, as in held_up(8, 2.5)); then
// held up at x = 22 for good, a sync every 6 s.
std::vector<SyncMessage> held_up_then_stuck() {
  auto stream = held_up(8, 2.5);  // x = 2 .. 19.5, stamps 0 .. 42
  for (int i = 0; i < 6; ++i)
    stream.push_back(
        sync_at(48.0 + 6.0 * i, {22.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(52.0, 2.0)));
  return stream;
}

TEST(SpeedProfile, TellsARobotHeldUpSinceTheSyncBeforeFromOneJustHeldUp) {
  PssParams params;
  SpeedProfile profile;
  const auto stream = held_up_then_stuck();
  for (const auto& m : stream) profile.add(m);
  using Start = SpeedProfile::Start;
  // held at x = 22 since the sync before: stuck; the first there, and one elsewhere: just held up
  EXPECT_EQ(profile.start_of(sync_at(84.0, {22.1, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(52.0, 2.0)),
                             params),
            Start::stuck);
  EXPECT_EQ(profile.start_of(stream[8], params), Start::held_up);
  EXPECT_EQ(profile.start_of(sync_at(84.0, {25.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(55.0, 2.0)),
                             params),
            Start::held_up);
  // (a new goal where it stood: just held up, it may be turning towards it)
  EXPECT_EQ(profile.start_of(sync_at(84.0, {22.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(22.0, 9.0)),
                             params),
            Start::held_up);
  // stuck, it stayed (four pairs); just held up, it got going in about a second (eight pairs
  // 2.5 m on, 1 s, and one that stayed, the first at x = 22: 1.5 s predicts them best); all
  // held-up pairs alike, the five that stayed pull the time constant to 4 s
  EXPECT_GE(profile.hold_persistence(Start::stuck, 0.5, 4.0, params), 1e9);
  EXPECT_DOUBLE_EQ(profile.hold_persistence(Start::held_up, 0.5, 4.0, params), 1.5);
  EXPECT_DOUBLE_EQ(profile.hold_persistence(0.5, 4.0, params), 4.0);
  // too few pairs of its own (here none stuck): it stays, as the pair that makes it stuck showed,
  // however soon the just held-up robots got going
  SpeedProfile going;
  for (const auto& m : held_up(8, 2.5)) going.add(m);
  EXPECT_GE(going.hold_persistence(Start::stuck, 0.5, 4.0, params), 1e9);
  EXPECT_DOUBLE_EQ(going.hold_persistence(Start::held_up, 0.5, 4.0, params), 1.0);
  // the travel residual too: the stuck pairs stayed, as the model has them (the default doubt
  // as a fifth pair)
  EXPECT_NEAR(profile.travel_residual(Start::stuck, 0.5, 1e9, params), 0.25 * 0.25 / 5.0, 1e-12);
}

TEST(PssPredictor, ARobotStuckSinceTheSyncBeforeStaysWhereOneJustHeldUpGetsGoing) {
  const auto world = test::box_room(60.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  for (const auto& m : held_up_then_stuck()) p.sync(m);
  // 0.05 m: a robot that stays creeps micrometres (its zero speed relaxes to the cruise speed
  // with a time constant of 1e9 s); one that got going would be metres on
  EXPECT_LT(std::abs(p.predict(84.0).pose.x - 22.0), 0.05);
  // held up at a new place: on its way, as just held-up robots were (2.5 m by the next sync,
  // less the acceleration the speed model does not know)
  p.sync(sync_at(84.0, {25.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(55.0, 2.0)));
  EXPECT_GT(p.predict(90.0).pose.x - 25.0, 2.0);
}

TEST(PssPredictor, ARobotStuckBeforeTheStreamHasShownStuckPairsStays) {
  // driving at 0.5 m/s along y = 2, a sync every 6 s; then held up at x = 26 at two syncs
  const auto world = test::box_room(60.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  for (int i = 0; i < 8; ++i)
    p.sync(sync_at(6.0 * i, {2.0 + 3.0 * i, 2.0, 0.0}, 0.5, 0.0,
                   Eigen::Vector2d(32.0 + 3.0 * i, 2.0)));
  const Eigen::Vector2d goal(56.0, 2.0);
  // just held up, nothing shown of held-up robots yet: it gets going as the driving syncs relax
  // to their speed (1 m: less than the 2.75 m of their 0.5 s time constant, far more than the
  // micrometres of one that stays)
  p.sync(sync_at(48.0, {26.0, 2.0, 0.0}, 0.0, 0.0, goal));
  EXPECT_GT(p.predict(54.0).pose.x - 26.0, 1.0);
  // still there at the next: it stays, as it did through that gap (0.05 m: it creeps
  // micrometres, its zero speed relaxing to the cruise speed with a time constant of 1e9 s; one
  // that got going would be metres on)
  p.sync(sync_at(54.0, {26.0, 2.0, 0.0}, 0.0, 0.0, goal));
  EXPECT_LT(std::abs(p.predict(60.0).pose.x - 26.0), 0.05);
  EXPECT_LT(std::abs(p.predict(66.0).pose.x - 26.0), 0.05);
}

TEST(PssPredictor, AHeldUpRobotStaysWhereTheStreamShowsHeldUpRobotsStaying) {
  const auto world = test::box_room(60.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor stuck(*world, planner), going(*world, planner);
  for (const auto& m : held_up(8, 0.0)) stuck.sync(m);
  for (const auto& m : held_up(8, 2.5)) going.sync(m);
  const auto start = [](const PssPredictor& p) { return p.last_sync().pose.x; };
  // 0.05 m: a robot that stays creeps micrometres (its zero speed relaxes to the cruise speed
  // with a time constant of 1e9 s); one that got going would be metres on
  EXPECT_LT(std::abs(stuck.predict(stuck.last_sync().stamp + 6.0).pose.x - start(stuck)), 0.05);
  // 2.5 m by the next sync, less the acceleration the speed model does not know
  EXPECT_GT(going.predict(going.last_sync().stamp + 6.0).pose.x - start(going), 2.0);
}

// A robot that, at each of its stops, turns at 0.3 rad/s and leaves along the heading 2 s of
// that turn give it (0.6 rad on), 0.9 m on by the next sync 6 s later; between stops it drives at
// 0.3 m/s. `leave` sets the direction it leaves in, relative to its heading at the stop, and
// `turn` its turn rate at the stop.
std::vector<SyncMessage> stops_and_leaves(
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

TEST(SpeedProfile, LearnsHowTheRobotLeavesItsStops) {
  PssParams params;
  SpeedProfile profile;
  for (const auto& m : stops_and_leaves(8, [](int) { return 0.6; })) profile.add(m);
  const auto d = profile.departure(0.3, params);
  ASSERT_TRUE(d);
  // every pair left: the stay is a fraction of a second (hazards beyond e^1.85 /s, a stay of
  // 0.11 s, are as likely as any higher one in double precision)
  EXPECT_LT(d->wait, 0.2);
  EXPECT_DOUBLE_EQ(d->turn, 2.0);  // 0.6 rad at 0.3 rad/s, on the grid of turns tried
  // 0.9 m in the 6 s less the turn (longer than the stay): 0.225 m/s, within half the grid's
  // step of 5% of the cruise speed
  EXPECT_NEAR(d->speed, 0.9 / (6.0 - 2.0), 0.5 * 0.05 * 0.3 + 1e-9);
}

TEST(SpeedProfile, NoDepartureWhenTheRobotStaysOrLeavesAnyWay) {
  PssParams params;
  // it never leaves between two syncs: none
  SpeedProfile staying;
  double t = 0.0;
  for (int i = 0; i < 10; ++i)
    staying.add(sync_at(t += 6.0, {2.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(2.0, 2.0)));
  EXPECT_FALSE(staying.departure(0.3, params));
  // it leaves to its left and its right by turns, a little backwards, turning at the stop the
  // other way: the prediction that errs least is to stay
  SpeedProfile either;
  for (const auto& m : stops_and_leaves(
           8, [](int i) { return i % 2 ? 1.7 : -1.7; }, [](int i) { return i % 2 ? -0.3 : 0.3; }))
    either.add(m);
  EXPECT_FALSE(either.departure(0.3, params));
  // fewer than min_samples pairs have left: none yet
  SpeedProfile early;
  for (const auto& m : stops_and_leaves(2, [](int) { return 0.6; })) early.add(m);
  EXPECT_FALSE(early.departure(0.3, params));
}

// A robot that drives along y = 3 at 0.5 m/s, a sync every 6 s, each with a goal 1 m ahead:
// the next sync finds it 3 m on (it goes on beyond its goals) or at that goal (it stops there).
std::vector<SyncMessage> through_goals(int n, bool goes_on) {
  std::vector<SyncMessage> stream;
  double x = 2.0;
  for (int i = 0; i < n; ++i) {
    stream.push_back(sync_at(6.0 * i, {x, 3.0, 0.0}, 0.5, 0.0, Eigen::Vector2d(x + 1.0, 3.0)));
    x += goes_on ? 3.0 : 1.0;
  }
  return stream;
}

TEST(SpeedProfile, LearnsHowFarTheRobotGoesOnFromTheGoalsItReaches) {
  PssParams params;
  // at its cruise speed the speed model takes it 3 m in 6 s, 2 m beyond the goal
  SpeedProfile on, stops, early;
  for (const auto& m : through_goals(10, true)) on.add(m);
  for (const auto& m : through_goals(10, false)) stops.add(m);
  for (const auto& m : through_goals(3, true)) early.add(m);
  // it went on exactly those 2 m, straight away from the goal
  EXPECT_NEAR(on.beyond_goal(0.5, 4.0, params), 1.0, 1e-12);
  EXPECT_NEAR(stops.beyond_goal(0.5, 4.0, params), 0.0, 1e-12);
  // two pairs are fewer than min_samples: the default doubt
  EXPECT_DOUBLE_EQ(early.beyond_goal(0.5, 4.0, params), 0.5);
}

TEST(SpeedProfile, ARobotThatAlwaysStayedKeepsADoubtOfLeaving) {
  PssParams params;
  SpeedProfile staying;
  for (int i = 0; i < 10; ++i)
    staying.add(sync_at(6.0 * i, {2.0, 2.0, 0.0}, 0.0, 0.0, Eigen::Vector2d(2.0, 2.0)));
  // nine pairs that did not move and one of the default doubt, (cruise / 2)^2
  EXPECT_DOUBLE_EQ(staying.travel_residual(SpeedProfile::Start::standing, 0.5, 4.0, params),
                   0.25 * 0.25 / 10.0);
}

TEST(PssPredictor, TheSpreadOfARolloutAtItsGoalGrowsAsRobotsGoOnFromTheirs) {
  const auto world = test::box_room(140.0f, 6.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  p.enable_spread(true);
  for (const auto& m : through_goals(20, true)) p.sync(m);
  const double newest = p.last_sync().stamp;
  ASSERT_TRUE(p.predict(newest + 8.0).v < 1e-6);  // the rollout stands at its goal, 1 m on
  // the raw spread 20 s after the sync (the spread over its calibrated factor; the floor,
  // 0.02 m in quadrature, is negligible): the robot may have gone on at its 0.5 m/s since the
  // rollout arrived (within 8 s): at least sqrt(0.5) 0.5 (20 - 8) = 4.2 m per axis. The travel
  // residual alone (a robot at its cruise speed throughout, the default doubt as one pair
  // among 20) and the members' scatter at the same goal would give about 1 m.
  const double spread = *p.predict(newest + 20.0).spread;
  EXPECT_GT(spread / p.spread_scale(20.0), 4.2);
  // the next sync's goal is 100 m on: its rollout drives for all of the 20 s, and the spread
  // has nothing of the goal the rollout before it reached (the 1 m above, with 2 m of margin
  // for the members' scatter along the hall)
  const double x = p.last_sync().pose.x + 3.0;
  p.sync(sync_at(newest + 6.0, {x, 3.0, 0.0}, 0.5, 0.0, Eigen::Vector2d(130.0, 3.0)));
  ASSERT_GT(p.predict(newest + 26.0).v, 0.3);
  EXPECT_LT(*p.predict(newest + 26.0).spread / p.spread_scale(20.0), 2.0);
}

TEST(PssPredictor, LeavesAStopAsTheStreamShowsTheRobotLeavingThem) {
  const auto world = test::box_room(12.0f, 12.0f);
  const ValueIterationPlanner planner(*world);
  PssParams stays;
  stays.depart = false;
  PssPredictor p(*world, planner), q(*world, planner, stays);
  for (const auto& m : stops_and_leaves(8, [](int) { return 0.6; })) {
    p.sync(m);
    q.sync(m);
  }
  // a new stop in the open, turning as the others did
  const SyncMessage at_stop = sync_at(200.0, {6.0, 6.0, 0.0}, 0.0, 0.3, Eigen::Vector2d(6.0, 6.0));
  p.sync(at_stop);
  q.sync(at_stop);
  // it turns on the spot for 2 s (0.6 rad) and then leaves along that heading at the learned
  // 0.225 m/s: 0.9 m in the 4 s left, less the time to accelerate
  const PredictedState turned = p.predict(202.0);
  EXPECT_NEAR(turned.pose.theta, 0.6, 0.05);  // 0.05 rad: the turn rate braked within a period
  EXPECT_LT(std::hypot(turned.pose.x - 6.0, turned.pose.y - 6.0), 0.05);
  const PredictedState later = p.predict(206.0);
  const double travelled = std::hypot(later.pose.x - 6.0, later.pose.y - 6.0);
  EXPECT_GT(travelled, 0.7);
  EXPECT_LT(travelled, 0.9);
  // 0.1 rad: the braked turn's overshoot, steered back onto the ray from the stop
  EXPECT_NEAR(std::atan2(later.pose.y - 6.0, later.pose.x - 6.0), 0.6, 0.1);
  // without departures it stays where it is, its turn braked
  const PredictedState stayed = q.predict(206.0);
  EXPECT_LT(std::hypot(stayed.pose.x - 6.0, stayed.pose.y - 6.0), 0.05);
  EXPECT_NEAR(stayed.omega, 0.0, 1e-9);
}

TEST(PssPredictor, TheSpreadGrowsWithTheGapAndCostsNothingWhenNotAsked) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  const auto stream = shuttle(120);
  PssPredictor plain(*world, planner), spread(*world, planner), again(*world, planner);
  spread.enable_spread(true);
  again.enable_spread(true);
  for (const auto& m : stream) {
    plain.sync(m);
    spread.sync(m);
    again.sync(m);
  }
  double last = 0.0;
  for (double dt : {0.0, 1.0, 3.0, 6.0, 12.0}) {
    const double t = stream.back().stamp + dt;
    const PredictedState s = spread.predict(t);
    ASSERT_TRUE(s.spread.has_value());
    EXPECT_GE(*s.spread, last) << dt;
    EXPECT_GE(*s.spread, spread.params().spread_floor);
    last = *s.spread;
    EXPECT_EQ(*again.predict(t).spread, *s.spread);  // seeded: deterministic
    // the ensemble leaves the main rollout as it is
    EXPECT_EQ(plain.predict(t).pose.x, s.pose.x);
    EXPECT_FALSE(plain.predict(t).spread.has_value());
  }
  EXPECT_GT(last, 0.1);  // a robot that stops and goes: metres of doubt after 12 s
}

// A robot that drives up a long hall as PSS would, each sync where the previous sync's rollout
// puts it 6 s on, but off the hall's middle line by a seeded normal error of `sigma` metres (a
// sideways error the travelled distance does not show): `errors` gets the prediction's error at
// each sync.
std::vector<SyncMessage> displaced_drive(const World& world, const ValueIterationPlanner& planner,
                                         double sigma, std::vector<double>& errors) {
  PssPredictor gen(world, planner);
  Rng rng(23);
  std::vector<SyncMessage> out{sync_at(0.0, {2.0, 3.0, 0.0}, 0.3, 0.0)};
  for (int i = 1; i < 110; ++i) {
    gen.sync(out.back());
    const double t = 6.0 * i;
    const PredictedState p = gen.predict(t);
    const double y = 3.0 + sigma * rng.normal();
    errors.push_back(std::abs(p.pose.y - y));
    out.push_back(sync_at(t, {p.pose.x, y, 0.0}, 0.3, 0.0));
  }
  return out;
}

TEST(PssPredictor, TheSpreadLearnsHowWrongThePredictionsAtTheSyncsWere) {
  // 110 syncs 1.8 m apart: more pairs than the calibration keeps
  const auto world = test::box_room(220.0f, 6.0f);
  const ValueIterationPlanner planner(*world);
  std::vector<double> spreads;
  for (double sigma : {0.5, 0.1}) {
    std::vector<double> errors;
    const auto stream = displaced_drive(*world, planner, sigma, errors);
    PssPredictor p(*world, planner);
    p.enable_spread(true);
    for (const auto& m : stream) p.sync(m);
    const std::size_t pairs = p.params().calibration_pairs;
    ASSERT_GT(stream.size() - 1, pairs);
    ASSERT_EQ(p.calibration().size(), pairs);
    const double spread = *p.predict(stream.back().stamp + 6.0).spread;
    spreads.push_back(spread);
    // the share of the last pairs' errors within 2 spreads: calibration_coverage (0.94), less
    // what the quantile of 96 samples allows (the raw spread it scales moves along the stream,
    // as the travel residual is learned)
    std::size_t within = 0;
    for (std::size_t i = errors.size() - pairs; i < errors.size(); ++i)
      within += errors[i] <= 2.0 * spread;
    const double share = static_cast<double>(within) / static_cast<double>(pairs);
    EXPECT_GE(share, 0.8) << sigma;
    // the raw spread knows nothing of sideways errors: without the calibration, far too narrow
    // for errors of 0.5 m (for 0.1 m its travel doubt, the default as one pair, is about right)
    if (sigma == 0.5) {
      EXPECT_GT(p.spread_scale(6.0), 3.0);
    }
  }
  // errors 5 times smaller, spread about 5 times smaller: the quantile of 96 samples of each
  // and the floor (0.02 m in quadrature) keep it from being exactly 5
  EXPECT_GT(spreads[0] / spreads[1], 3.5);
  EXPECT_LT(spreads[0] / spreads[1], 6.5);
}

// The share of `trials` new 2-D Gaussian errors within the bound `bound` gives from the n errors
// before them (seeded).
double new_error_coverage(int n, int trials, std::uint64_t seed,
                          const std::function<double(std::vector<double>&)>& bound) {
  Rng rng(seed);
  int within = 0;
  std::vector<double> errors(static_cast<std::size_t>(n));
  for (int t = 0; t < trials; ++t) {
    for (double& e : errors) e = std::hypot(rng.normal(), rng.normal());
    within += std::hypot(rng.normal(), rng.normal()) <= bound(errors);
  }
  return static_cast<double>(within) / trials;
}

// The p-quantile of a Rayleigh distribution at the scale estimated from the errors' mean square,
// widened by `widen`.
double predictive_coverage(int n, double p, double widen, int trials) {
  return new_error_coverage(n, trials, 41, [&](std::vector<double>& errors) {
    double squares = 0.0;
    for (double e : errors) squares += e * e;
    return std::sqrt(squares / n * -std::log1p(-p)) * widen;
  });
}

TEST(PredictiveWidening, BoundsFromFewErrorsCoverNewOnesAsOftenAsAsked) {
  // 40000 trials: the share's standard error is 0.0012 at 0.94; 0.005 is four of them
  for (int n : {3, 8, 30}) {
    EXPECT_NEAR(predictive_coverage(n, 0.94, predictive_widening(n, 0.94), 40000), 0.94, 0.005)
        << n;
  }
  // unwidened, 3 errors' bound covers a new one 1 - (1 + 2 (-ln 0.06) / 6)^-3 = 86% of the time
  EXPECT_NEAR(predictive_coverage(3, 0.94, 1.0, 40000), 0.862, 0.006);
  EXPECT_NEAR(predictive_widening(3, 0.94), 1.287, 1e-3);
  EXPECT_NEAR(predictive_widening(1e6, 0.94), 1.0, 1e-5);
  EXPECT_DOUBLE_EQ(predictive_widening(0.2, 0.94), predictive_widening(1.0, 0.94));
  EXPECT_EQ(predictive_widening(3, 1.0), 1.0);  // no level to widen for
  EXPECT_EQ(predictive_widening(3, 0.0), 1.0);
}

// The same for the bound the calibration takes: the ceil(p n)-th smallest of the n errors.
double quantile_coverage(int n, double p, double widen, int trials) {
  return new_error_coverage(n, trials, 43, [&](std::vector<double>& errors) {
    std::sort(errors.begin(), errors.end());
    return errors[static_cast<std::size_t>(std::ceil(p * n)) - 1] * widen;
  });
}

TEST(PredictiveWidening, WidensASampleQuantileOfFewErrorsTowardsItsLevel) {
  // a sample quantile scatters more than the mean square: widened, it still falls short of 0.94
  // (0.006: three standard errors of 40000 seeded trials at 0.75, four at 0.92)
  EXPECT_NEAR(quantile_coverage(3, 0.94, 1.0, 40000), 0.75, 0.006);  // the largest of 3: 3/4
  EXPECT_NEAR(quantile_coverage(3, 0.94, predictive_widening(3, 0.94), 40000), 0.868, 0.006);
  EXPECT_NEAR(quantile_coverage(8, 0.94, 1.0, 40000), 0.889, 0.006);  // the largest of 8: 8/9
  EXPECT_NEAR(quantile_coverage(8, 0.94, predictive_widening(8, 0.94), 40000), 0.922, 0.006);
}

TEST(PssPredictor, WhereFewPairsWereAsFarApartTheSpreadIsDrawnTowardsTheRawOne) {
  // a robot that drives up a long hall exactly as PSS predicts, 20 syncs 6 s apart and then two
  // 12 s apart: no error at any pair, so the factor is the least there is (0.01)
  const auto world = test::box_room(220.0f, 6.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor gen(*world, planner);
  std::vector<SyncMessage> stream{sync_at(0.0, {2.0, 3.0, 0.0}, 0.3, 0.0)};
  double t = 0.0;
  for (int i = 1; i <= 22; ++i) {
    gen.sync(stream.back());
    t += i <= 20 ? 6.0 : 12.0;
    const PredictedState q = gen.predict(t);
    stream.push_back(sync_at(t, q.pose, q.v, q.omega));
  }
  PssPredictor p(*world, planner);
  p.enable_spread(true);
  for (const auto& m : stream) p.sync(m);
  ASSERT_EQ(p.calibration().size(), 22u);
  // 6 s after a sync, 20 pairs (more than the prior's 8) say so
  EXPECT_LT(p.spread_scale(6.0), 0.011);  // the least factor (the widening of 0 is 0)
  // 12 s after, two pairs (and the 6 s pairs, weighing exp(-0.5 (ln 2 / 0.25)^2) = 0.02 each)
  // count for about a third of the prior: the rest is the raw spread's 1, not the 6 s pairs' 0.01
  EXPECT_GT(p.spread_scale(12.0), 0.1);
}

// a predictor whose calibration holds `pairs`
std::unique_ptr<PssPredictor> calibrated(const World& world, const ValueIterationPlanner& planner,
                                         const std::vector<std::pair<double, double>>& pairs) {
  auto p = std::make_unique<PssPredictor>(world, planner);
  PssPredictor::CalibrationState state;
  for (const auto& [gap, factor] : pairs) state.pairs.push_back({gap, factor});
  p->restore_calibration(std::move(state));
  return p;
}

TEST(PssPredictor, BetweenTwoGapsTheCalibrationFollowsTheTrendOfTheirFactors) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  // 48 pairs 6 s apart whose factors run evenly from 0.5 to 1.5, and 48 pairs 12 s apart whose
  // factors are twice those
  std::vector<std::pair<double, double>> pairs;
  for (int i = 0; i < 48; ++i) {
    const double f = 0.5 + static_cast<double>(i) / 47.0;
    pairs.emplace_back(6.0, f);
    pairs.emplace_back(12.0, 2.0 * f);
  }
  const auto p = calibrated(*world, planner, pairs);
  const double middle = std::sqrt(6.0 * 12.0);
  // the factor doubles from 6 s to 12 s: d ln(factor) / d ln(gap) = ln 2 / ln 2 (both sides'
  // pairs weigh alike, so their weighted medians are the same rank of each; 1e-12: rounding)
  EXPECT_NEAR(p->factor_trend(middle), 1.0, 1e-12);
  // halfway in ln(gap) the factor is halfway between the two gaps' in ln (1%: the widening for
  // the effective number of pairs, 96 there against 50 at either gap, differs by 0.7%), where the
  // 94% quantile of their mix would be near the longer gap's (all the 6 s pairs and 43 of the
  // 48 12 s ones below it: 2.79 before halving and widening, against 2.06)
  const double between = std::sqrt(p->spread_scale(6.0) * p->spread_scale(12.0));
  EXPECT_NEAR(p->spread_scale(middle), between, 0.01 * between);
  // no trend at or beyond the shortest and longest gaps
  for (const double h : {4.0, 6.0, 12.0, 20.0}) EXPECT_EQ(p->factor_trend(h), 0.0) << h;
  // nor between the jittered pairs of one gap, nor where the shorter pairs' typical factor is 0
  std::vector<std::pair<double, double>> jittered, exact;
  for (int i = 0; i < 48; ++i) {
    jittered.emplace_back(i % 2 ? 5.9 : 6.1, i % 2 ? 1.0 : 2.0);
    exact.emplace_back(i % 2 ? 6.0 : 12.0, i % 2 ? 0.0 : 1.0);
  }
  EXPECT_EQ(calibrated(*world, planner, jittered)->factor_trend(6.0), 0.0);
  EXPECT_EQ(calibrated(*world, planner, exact)->factor_trend(middle), 0.0);
  // four 12 s pairs: half the prior's 8, so half the trend
  std::vector<std::pair<double, double>> few(48, {6.0, 1.0});
  few.insert(few.end(), 4, {12.0, 2.0});
  EXPECT_NEAR(calibrated(*world, planner, few)->factor_trend(middle), 0.5, 1e-12);
  // a factor eight times as large at twice the gap (a trend of 3) is held to 2
  std::vector<std::pair<double, double>> steep(48, {6.0, 1.0});
  steep.insert(steep.end(), 48, {12.0, 8.0});
  EXPECT_EQ(calibrated(*world, planner, steep)->factor_trend(middle), 2.0);
}

TEST(PssPredictor, TheSpreadIsTheSameWhenAskedForLateOrAfterCatchingUp) {
  const auto world = test::box_room(8.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  const auto stream = shuttle(200);
  PssPredictor early(*world, planner), late(*world, planner), caught_up(*world, planner);
  early.enable_spread(true);
  caught_up.enable_spread(true);
  for (std::size_t i = 0; i < stream.size(); ++i) {
    early.sync(stream[i]);
    if (i == 150) late.enable_spread(true);
    late.sync(stream[i]);
    // syncs 120 to 139 only learned, as a server catching up does
    if (i >= 120 && i < 140)
      caught_up.learn(stream[i]);
    else
      caught_up.sync(stream[i]);
  }
  ASSERT_FALSE(early.calibration().empty());
  for (double dt : {0.5, 3.0, 6.0, 20.0}) {
    const double t = stream.back().stamp + dt;
    const double a = *early.predict(t).spread;
    EXPECT_EQ(*late.predict(t).spread, a) << dt;
    EXPECT_EQ(*caught_up.predict(t).spread, a) << dt;
  }
}

}  // namespace
}  // namespace pss
