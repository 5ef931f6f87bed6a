// What PSS learns from the sync stream (speed_profile.hpp): how long a sync's speed persists for
// driving, held-up and stuck robots, how they leave their stops, how far they go on from the goals
// they reach.
#include "pss/predictor/speed_profile.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <numbers>
#include <vector>

#include "pss_worlds.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::held_up;
using test::held_up_then_stuck;
using test::stops_and_leaves;
using test::sync_at;
using test::through_goals;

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

}  // namespace
}  // namespace pss
