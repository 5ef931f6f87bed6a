// From a robot's log to evaluation files: the dense truth through every corrected pose with the
// odometry's drift removed, the scan map, the goals (next stop or the path ahead) and the lossy
// sync streams; on the real logs, the truth never moves faster than the robots drive.
#include "pss/predictor/log_import.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "pss/predictor/carmen_log.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

// a robot driving along +x at 0.5 m/s for 10 s; its odometry reads 10% short, so the
// corrected poses every 2 s are ahead of it
struct Drive {
  std::vector<TimedPose> corrected;
  std::vector<OdometryPose> odometry;
  Drive() {
    for (int k = 0; k <= 5; ++k) corrected.push_back({2.0 * k, {1.0 * k, 0.0, 0.0}});
    for (int i = 0; i <= 100; ++i) odometry.push_back({0.1 * i, {0.045 * i, 0.0, 0.0}, false});
  }
};

TEST(DenseTrajectory, PassesThroughEveryCorrectedPoseWithTheDriftRemoved) {
  const Drive d;
  const DenseTrajectory truth(d.corrected, d.odometry);
  EXPECT_DOUBLE_EQ(truth.begin(), 0.0);
  EXPECT_DOUBLE_EQ(truth.end(), 10.0);
  for (const auto& c : d.corrected) {
    const Pose2 p = truth.at(c.t);
    EXPECT_DOUBLE_EQ(p.x, c.pose.x) << "at " << c.t;
    EXPECT_DOUBLE_EQ(p.y, c.pose.y);
  }
  // between them the odometry's shape, stretched onto the corrected poses: a steady 0.5 m/s
  // (rounding of the interpolation only)
  for (double t = 0.05; t < 10.0; t += 0.1) EXPECT_NEAR(truth.at(t).x, 0.5 * t, 1e-9) << t;
  // the drift removed over each interval: 0.1 m per 2 s
  EXPECT_NEAR(truth.stats().max_correction, 0.1, 1e-9);
  const auto samples = truth.sample(10.0);
  ASSERT_EQ(samples.size(), 101u);
  for (const auto& s : samples) EXPECT_NEAR(s.v, 0.5, 1e-9) << s.t;
}

TEST(DenseTrajectory, ARebasedOdometryShapesTheIntervalsAfterIt) {
  // the odometry restarts at every corrected pose (as the corrected logs write it) and turns
  // left by a quarter circle between them; the truth follows the turn
  std::vector<TimedPose> corrected = {{0.0, {0.0, 0.0, 0.0}},
                                      {4.0, {2.0, 2.0, 0.5 * std::numbers::pi}}};
  std::vector<OdometryPose> odometry;
  odometry.push_back({0.0, {0.0, 0.0, 0.0}, true});
  for (int i = 1; i <= 40; ++i) {
    const double a = 0.5 * std::numbers::pi * i / 40.0;
    odometry.push_back({0.1 * i, {2.0 * std::sin(a), 2.0 - 2.0 * std::cos(a), a}, false});
  }
  const DenseTrajectory truth(corrected, odometry);
  const Pose2 mid = truth.at(2.0);
  // on the arc of radius 2 about (0, 2), not on the chord
  EXPECT_NEAR(std::hypot(mid.x, mid.y - 2.0), 2.0, 1e-6);
  EXPECT_NEAR(mid.theta, 0.25 * std::numbers::pi, 1e-9);
}

TEST(DenseTrajectory, DropsStampsThatRunBackwardsAndBridgesMissingOdometry) {
  Drive d;
  // a corrected pose stamped back in time (0 2 4 1 6 8 10): the longest increasing run drops it
  d.corrected.insert(d.corrected.begin() + 3, {1.0, {9.0, 9.0, 0.0}});
  d.odometry.resize(30);  // odometry only for the first 3 s
  const DenseTrajectory truth(d.corrected, d.odometry);
  EXPECT_EQ(truth.stats().corrected_dropped, 1u);
  EXPECT_EQ(truth.corrected().size(), 6u);
  // from 2 s on the odometry does not cover an interval: straight between the corrected poses
  EXPECT_EQ(truth.stats().intervals_without_odometry, 4u);
  EXPECT_NEAR(truth.at(7.0).x, 3.5, 1e-12);
}

TEST(ScanMap, MarksWallsClearsFreeSpaceAndKeepsThePathFree) {
  // a laser at the centre of a 4 m square room seeing all four walls, 2 m away
  std::vector<RangeScan> scans;
  RangeScan s;
  s.laser = {0.0, 0.0, 0.0};
  s.start_angle = -std::numbers::pi;
  const int n = 720;
  s.angle_step = 2.0 * std::numbers::pi / n;
  for (int i = 0; i < n; ++i) {
    const double a = s.start_angle + i * s.angle_step;
    s.ranges.push_back(
        static_cast<float>(2.0 / std::max(std::abs(std::cos(a)), std::abs(std::sin(a)))));
  }
  scans.push_back(s);
  const std::vector<TruthSample> path = {{0.0, {0.0, 0.0, 0.0}, 0.0, 0.0}};
  const ScanMap map = build_scan_map(scans, path);
  const OccupancyGrid& g = map.grid;
  EXPECT_TRUE(g.occupied(g.cell_of({2.01, 0.0})));
  EXPECT_TRUE(g.occupied(g.cell_of({0.5, -2.01})));
  EXPECT_TRUE(g.occupied(g.cell_of({-2.01, 1.5})));
  EXPECT_FALSE(g.occupied(g.cell_of({1.0, 1.0})));
  EXPECT_TRUE(map.seen[g.index(g.cell_of({1.0, 1.0}))]);
  // beyond the walls nothing was seen (the margin)
  EXPECT_FALSE(map.seen[g.index(g.cell_of({2.6, 0.0}))]);
  // walls are closed: along the east wall every cell is occupied
  for (double y = -1.9; y <= 1.9; y += 0.05)
    EXPECT_TRUE(g.occupied(g.cell_of({2.01, y})) || g.occupied(g.cell_of({1.99, y}))) << y;
}

// 0..10 s drive along +x at 1 m/s to 10 m, stand 10..15 s, drive on to 25 m at 30 s
std::vector<TruthSample> stand_and_go() {
  std::vector<TruthSample> truth;
  double x = 0.0;
  for (int i = 0; i <= 300; ++i) {
    const double t = 0.1 * i;
    const double v = (t >= 10.0 && t < 15.0) ? 0.0 : 1.0;
    truth.push_back({t, {x, 0.0, 0.0}, v, 0.0});
    x += 0.1 * v;
  }
  return truth;
}

TEST(GoalOracle, TheNextStopOrThePathAheadMetresOn) {
  const std::vector<TruthSample> truth = stand_and_go();
  GoalParams p;
  p.ahead = 8.0;
  const GoalOracle goals(truth, p);
  EXPECT_EQ(goals.stops(), 2u);                      // the stand and the end
  EXPECT_NEAR(goals.goal_at(0.0).x(), 8.0, 1e-9);    // the stop at 10 m is farther than 8 m
  EXPECT_NEAR(goals.goal_at(5.0).x(), 10.0, 1e-9);   // now it is the next stop
  EXPECT_NEAR(goals.goal_at(12.0).x(), 10.0, 1e-9);  // standing at it
  EXPECT_NEAR(goals.goal_at(16.0).x(), 19.0, 1e-9);  // 8 m on from 11 m
  EXPECT_NEAR(goals.goal_at(29.0).x(), 25.0, 1e-9);  // the end of the log
}

TEST(GoalOracle, EachRuleTellsItsGoalAndThePlanRunsToTheNextStop) {
  const std::vector<TruthSample> truth = stand_and_go();
  GoalParams p;
  parse_goal_rule("stop", p);
  p.plan = 3.0;
  const GoalOracle stop(truth, p);
  EXPECT_NEAR(stop.goal_for(0.0)->x(), 10.0, 1e-9);  // the next stop however far
  EXPECT_NEAR(stop.goal_for(16.0)->x(), 25.0, 1e-9);
  // the plan: every 0.5 m of the route and its end, at most 3 m (1e-9: the odometer's sums)
  const auto route = stop.route_at(0.0);
  ASSERT_EQ(route.size(), 6u);
  EXPECT_NEAR(route.front().x(), 0.5, 1e-9);
  EXPECT_NEAR(route.back().x(), 3.0, 1e-9);
  // 1.2 m before the stop the plan ends there; standing at it, there is none
  const auto last = stop.route_at(8.8);
  ASSERT_FALSE(last.empty());
  EXPECT_NEAR(last.back().x(), 10.0, 1e-9);
  EXPECT_TRUE(stop.route_at(12.0).empty());
  parse_goal_rule("none", p);
  EXPECT_FALSE(GoalOracle(truth, p).goal_for(0.0));
  parse_goal_rule("waypoint:4", p);
  EXPECT_NEAR(GoalOracle(truth, p).goal_for(0.0)->x(), 4.0, 1e-9);
  EXPECT_EQ(goal_rule_name(p), "waypoint:4");
  for (const char* bad : {"waypoint:", "waypoint:0", "waypoint:-3", "waypoint:4m", "stops", ""})
    EXPECT_THROW(parse_goal_rule(bad, p), Error) << bad;
}

TEST(SyncStreams, PacketsEveryPeriodPhaseShiftedWithSeededLoss) {
  const Drive d;
  const DenseTrajectory trajectory(d.corrected, d.odometry);
  const auto truth = trajectory.sample(10.0);
  SyncStreamParams p;
  p.runs = 4;
  p.period = 2.0;
  p.loss = 0.25;
  p.robot = "r1";
  const auto runs = make_sync_streams(trajectory, truth, p);
  ASSERT_EQ(runs.size(), 4u);
  std::size_t arrived = 0, sent = 0;
  for (int k = 0; k < 4; ++k) {
    for (const auto& m : runs[k]) {
      // phase k * period / runs, packets every period; seq counts the packets sent
      EXPECT_NEAR(m.stamp, 0.5 * k + 2.0 * static_cast<double>(*m.seq), 1e-9);
      EXPECT_EQ(m.robot, "r1");
      EXPECT_NEAR(m.pose.x, 0.5 * m.stamp, 1e-9);
      EXPECT_TRUE(m.goal.has_value());
    }
    arrived += runs[k].size();
    sent += k == 0 ? 6 : 5;  // 0, 2, .., 10 for run 0; 4.5 is the last one of run 1 .. 3
  }
  EXPECT_LT(arrived, sent);  // some were lost
  EXPECT_GT(arrived, sent / 2);
  // the same seed, the same streams
  const auto again = make_sync_streams(trajectory, truth, p);
  for (int k = 0; k < 4; ++k) EXPECT_EQ(again[k].size(), runs[k].size());
  // a log shorter than one period makes no stream
  p.period = 20.0;
  EXPECT_THROW(make_sync_streams(trajectory, truth, p), Error);
}

TEST(RealLogs, TheTruthPassesThroughTheCorrectedPosesAndDrivesNoFasterThanARobot) {
  const auto dir = test::shared_dir() / "data" / "carmen";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  for (const char* name : {"aces", "intel"}) {
    CarmenLog log = read_carmen_log(dir / (std::string(name) + "-corrected.log.gz"));
    spread_odometry_stamps(log);
    std::vector<TimedPose> corrected;
    for (const auto& s : log.scans) corrected.push_back({s.t, s.pose});
    std::vector<OdometryPose> odometry;
    for (const auto& o : log.odometry) odometry.push_back({o.t, o.pose, o.reset});
    const DenseTrajectory truth(corrected, odometry);
    for (const auto& c : truth.corrected()) {
      const Pose2 p = truth.at(c.t);
      ASSERT_NEAR(p.x, c.pose.x, 1e-9) << name << " at " << c.t;
      ASSERT_NEAR(p.y, c.pose.y, 1e-9);
    }
    // no jump: between 10 Hz samples no faster than the Pioneer-class robots of these logs
    // drive (their top speed is about 1.5 m/s; the corrections add a little)
    const auto samples = truth.sample(10.0);
    double top = 0.0;
    for (std::size_t i = 1; i < samples.size(); ++i)
      top = std::max(top, std::hypot(samples[i].pose.x - samples[i - 1].pose.x,
                                     samples[i].pose.y - samples[i - 1].pose.y) /
                              0.1);
    EXPECT_LT(top, 2.0) << name;
  }
}

}  // namespace
}  // namespace pss
