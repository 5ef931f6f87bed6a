// PSS (paper section 3): resyncing mid-rollout, determinism of forward and restarted rollouts, a
// predictor rebuilt from the learning window, learning the cruise speed, the speed's persistence
// and the look-ahead from the sync stream, held-up and stuck robots, leaving a stop as the stream
// shows, and the spread: growing with the gap, calibrated by the stream's own errors, the same
// however it was asked for.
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
#include "pss_worlds.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::LCorridor;

using test::held_up;
using test::held_up_then_stuck;
using test::shuttle;
using test::stops_and_leaves;
using test::sync_at;
using test::through_goals;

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
    EXPECT_EQ(learner.goal_trust(), GoalTrust::full);  // the robot drives to its goals
    double others = 0.0;
    for (const auto& pair : learner.lookahead_pairs()) {
      // the candidates trusting the goal, and the one trusting it while headed and none
      ASSERT_EQ(pair.misses.size(), defaults.lookahead_candidates.size() + 2);
      EXPECT_EQ(pair.misses[truth], 0.0);  // the same computation as the robot's
      for (std::size_t k = 0; k < pair.misses.size(); ++k)
        if (k != truth) others += pair.misses[k];
    }
    EXPECT_GT(others, 0.1);  // metres: the corner told them apart
  }
}

TEST(PssPredictor, TrustInTheGoalFallsForARobotThatDoesNotDriveToIt) {
  // a robot shuttling along a hall 40 m long at 0.4 m/s, a sync every 6 s, each telling a goal
  // it never drives to: the hall's far corner behind it (a destination reached some other way)
  const auto world = test::box_room(40.0f, 8.0f);
  const ValueIterationPlanner planner(*world);
  PssPredictor p(*world, planner);
  double x = 4.0, dir = 1.0;
  for (int i = 0; i < 60; ++i) {
    const Eigen::Vector2d behind(dir > 0 ? 1.0 : 39.0, 7.0);
    p.sync(sync_at(6.0 * i, {x, 4.0, dir > 0 ? 0.0 : std::numbers::pi}, 0.4, 0.0, behind));
    // (before the look-ahead's pairs are enough to choose by, the goal is trusted while the
    // robot drives the planner's way there)
    if (i < static_cast<int>(PssParams{}.lookahead_min_pairs)) {
      EXPECT_NE(p.goal_trust(), GoalTrust::full) << i;
    }
    x += dir * 2.4;
    if (x > 36.0 || x < 4.0) dir = -dir;
  }
  // (it never drives the planner's way there: trusting the goal while headed is trusting none)
  EXPECT_NE(p.goal_trust(), GoalTrust::full);
  // so it drives on along the hall where heading for the goal would have turned it round: 6 s
  // on, 2.4 m on along its heading (0.1 m: the window's speed grid about 0.4 m/s)
  const SyncMessage& last = p.last_sync();
  const PredictedState q = p.predict(last.stamp + 6.0);
  const double along = std::cos(last.pose.theta) * (q.pose.x - last.pose.x);
  EXPECT_NEAR(along, 2.4, 0.1);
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

TEST(PssPredictor, TheSpreadOfARolloutAtItsGoalGrowsAsRobotsGoOnFromTheirs) {
  const auto world = test::box_room(140.0f, 6.0f);
  const ValueIterationPlanner planner(*world);
  // (trusting its goals: the trust would learn that this robot goes on from them)
  PssParams params;
  params.goal_trust = false;
  PssPredictor p(*world, planner, params);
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
