// The baselines: the paper's constant-arc extrapolation (3.1, 4), its accelerated variant, and
// the planner-pursuit predictor.
#include "pss/predictor/extrapolation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

SyncMessage moving_sync(double stamp, Pose2 pose, double v, double omega) {
  SyncMessage m;
  m.stamp = stamp;
  m.pose = pose;
  m.v = v;
  m.omega = omega;
  return m;
}

TEST(Extrapolator, FollowsTheConstantArcOfTheLastSync) {
  Extrapolator e;
  const double stamp = 1700000000.25;  // a Unix time
  e.sync(moving_sync(stamp, {1.0, 2.0, 0.5}, 0.4, 0.2));
  for (double dt : {0.0, 0.1, 2.0, 6.0, 12.5}) {
    const PredictedState p = e.predict(stamp + dt);
    const Pose2 expected = arc_step({1.0, 2.0, 0.5}, 0.4, 0.2, (stamp + dt) - stamp);
    // one closed-form arc from the sync: identical to arc_step over the same elapsed time
    EXPECT_EQ(p.pose.x, expected.x) << dt;
    EXPECT_EQ(p.pose.y, expected.y) << dt;
    EXPECT_EQ(p.pose.theta, expected.theta) << dt;
    EXPECT_EQ(p.v, 0.4);
    EXPECT_EQ(p.omega, 0.2);
    EXPECT_EQ(p.t, stamp + dt);
    EXPECT_EQ(p.since_sync, (stamp + dt) - stamp);
  }
  // a full circle of radius v / omega = 2 m comes back to the start
  const PredictedState round = e.predict(stamp + 2.0 * std::numbers::pi / 0.2);
  EXPECT_NEAR(round.pose.x, 1.0, 1e-6);  // 1.7e9 s stamps: the elapsed time is exact to ~1e-7 s
  EXPECT_NEAR(round.pose.y, 2.0, 1e-6);
}

TEST(Extrapolator, ATimeBeforeTheSyncAnswersTheSyncState) {
  Extrapolator e;
  e.sync(moving_sync(10.0, {1.0, 2.0, 7.0}, 0.4, 0.2));
  const PredictedState p = e.predict(9.0);
  EXPECT_EQ(p.pose.x, 1.0);
  EXPECT_EQ(p.pose.theta, wrap_angle(7.0));
  EXPECT_EQ(p.since_sync, -1.0);
}

TEST(Extrapolator, AcceleratedVariantIteratesTheSchemeWithinTheLimits) {
  ExtrapolationParams params;
  params.use_acceleration = true;
  Extrapolator e(params);
  SyncMessage m = moving_sync(5.0, {0.0, 0.0, 0.0}, 0.5, 0.0);
  m.acceleration = {0.2, 0.1};
  e.sync(m);
  // by hand: 20 steps of 50 ms from the sync
  RobotState s = m.state();
  for (int k = 0; k < 20; ++k) s = step_motion(s, m.acceleration, 0.05, params.limits);
  const PredictedState p = e.predict(6.0);
  EXPECT_NEAR(p.pose.x, s.pose.x, 1e-12);  // the same steps; only floor() of the count may differ
  EXPECT_NEAR(p.pose.y, s.pose.y, 1e-12);
  EXPECT_NEAR(p.v, 0.7, 1e-12);
  // v saturates at v_max
  EXPECT_DOUBLE_EQ(e.predict(30.0).v, params.limits.v_max);
}

class PursuitTest : public ::testing::Test {
 protected:
  void SetUp() override {
    world_ = test::box_room(10.0f, 6.0f);
    planner_ = std::make_unique<ValueIterationPlanner>(*world_);
  }
  std::unique_ptr<World> world_;
  std::unique_ptr<ValueIterationPlanner> planner_;
};

TEST_F(PursuitTest, FollowsThePathToTheGoalAndStops) {
  PursuitPredictor p(*world_, *planner_);
  SyncMessage m = moving_sync(0.0, {1.0, 1.0, 0.0}, 0.5, 0.0);
  m.goal = Eigen::Vector2d(8.0, 5.0);
  p.sync(m);
  ASSERT_FALSE(p.path().empty());
  // the straight distance is 8.06 m: at 0.5 m/s it is there well within 30 s
  const PredictedState end = p.predict(30.0);
  EXPECT_LT(std::hypot(end.pose.x - 8.0, end.pose.y - 5.0), 0.35);  // the stop tolerance, 0.3 m
  EXPECT_NEAR(end.v, 0.0, 1e-9);
  // at the speed seen in the sync on the way
  const PredictedState mid = p.predict(6.0);
  EXPECT_NEAR(mid.v, 0.5, 1e-9);
  EXPECT_GT(mid.pose.x, 2.5);
}

TEST_F(PursuitTest, ARobotsOwnPlanIsFollowedInsteadOfPlanningToItsGoal) {
  PursuitPredictor p(*world_, *planner_);
  SyncMessage m = moving_sync(0.0, {1.0, 1.0, 0.0}, 0.5, 0.0);
  m.goal = Eigen::Vector2d(8.0, 1.0);  // straight on; the plan goes up and round
  m.path = {{3.0, 1.0}, {3.0, 5.0}, {8.0, 5.0}, {8.0, 1.0}};
  p.sync(m);
  ASSERT_EQ(p.path().size(), 5u);  // the pose, then the plan as it is
  // up the plan's second leg by 10 s (2 m on, then 3 m up it: y near 4, pursuit's corner cut)
  EXPECT_GT(p.predict(10.0).pose.y, 3.0);
  // and at its end, the goal, by 40 s (17 m at 0.5 m/s), within the stop tolerance of 0.3 m
  const PredictedState end = p.predict(40.0);
  EXPECT_LT(std::hypot(end.pose.x - 8.0, end.pose.y - 1.0), 0.35);
}

TEST_F(PursuitTest, WithoutAGoalItExtrapolates) {
  PursuitPredictor p(*world_, *planner_);
  p.sync(moving_sync(0.0, {1.0, 1.0, 0.0}, 0.3, 0.1));
  Extrapolator e;
  e.sync(moving_sync(0.0, {1.0, 1.0, 0.0}, 0.3, 0.1));
  const PredictedState a = p.predict(4.0), b = e.predict(4.0);
  // 80 arc steps against one arc of the same constant motion: rounding only
  EXPECT_NEAR(a.pose.x, b.pose.x, 1e-9);
  EXPECT_NEAR(a.pose.y, b.pose.y, 1e-9);
}

TEST(MakePredictor, KnowsThreeNames) {
  const auto world = test::box_room(4.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  EXPECT_EQ(make_predictor("pss", *world, planner)->name(), "pss");
  EXPECT_EQ(make_predictor("extrapolation", *world, planner)->name(), "extrapolation");
  EXPECT_EQ(make_predictor("pursuit", *world, planner)->name(), "pursuit");
  EXPECT_THROW(make_predictor("kalman", *world, planner), Error);
}

}  // namespace
}  // namespace pss
