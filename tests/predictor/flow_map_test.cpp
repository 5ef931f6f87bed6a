// Where robots drive (flow_map.hpp): a driving sync counts its direction at its place and its free
// chord to the next in every cell it crosses, never through a wall; the window's oldest go again,
// exactly; and the direction asked for is the one robots drove nearest the heading.
#include "pss/predictor/flow_map.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>

#include "pss/predictor/planner.hpp"
#include "pss_worlds.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::sync_at;

// the counts of `direction` along y = 2 (a sample a cell apart: each cell of the row once)
std::uint32_t row_count(const FlowMap& map, double direction, double y = 2.0) {
  std::uint32_t total = 0;
  for (double x = 0.05; x < 20.0; x += map.params().cell) total += map.count({x, y}, direction);
  return total;
}

TEST(FlowMap, CountsEachSyncsDirectionAndItsFreeChordToTheNext) {
  const auto world = test::box_room(20.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  FlowMap map(planner);
  map.learn(sync_at(0.0, {2.0, 2.0, 0.0}, 0.5, 0.0));
  map.learn(sync_at(6.0, {5.0, 2.0, 0.0}, 0.5, 0.0));
  // each sync at its place, and the chord's points every 0.5 m between them (2.5 to 4.5 m)
  EXPECT_EQ(row_count(map, 0.0), 2u + 5u);
  EXPECT_GE(map.count({2.0, 2.0}, 0.0), 1u);
  EXPECT_EQ(row_count(map, std::numbers::pi), 0u);  // nobody drove west
  // a standing sync tells no direction (nor its chord of none); one reversing drives against
  // its heading, and its chord of 0.8 m from the standing one counts its point 0.5 m on
  map.learn(sync_at(12.0, {5.0, 2.0, 0.0}, 0.0, 0.0));
  EXPECT_EQ(row_count(map, 0.0), 7u);
  map.learn(sync_at(15.0, {4.2, 2.0, 0.0}, -0.3, 0.0));
  EXPECT_EQ(row_count(map, std::numbers::pi), 2u);
}

TEST(FlowMap, NeverThroughAWallNorAcrossAGapTooLongToTell) {
  // two rooms side by side: a wall at x = 5 between them
  std::vector<Eigen::AlignedBox2d> boxes;
  const auto world = test::corridor_with_door(0.0, boxes);
  const ValueIterationPlanner planner(*world);
  FlowMap map(planner);
  map.learn(sync_at(0.0, {3.0, 0.0, 0.0}, 0.5, 0.0));
  map.learn(sync_at(6.0, {7.0, 0.0, 0.0}, 0.5, 0.0));    // on the wall's other side
  EXPECT_EQ(row_count(map, 0.0, 0.0), 2u);               // the two syncs, no chord
  map.learn(sync_at(30.0, {10.0, 0.0, 0.0}, 0.5, 0.0));  // 24 s on: beyond the chord's gap
  EXPECT_EQ(row_count(map, 0.0, 0.0), 3u);
}

TEST(FlowMap, TheOldestSyncsGoExactlyAsTheyCame) {
  const auto world = test::box_room(20.0f, 4.0f);
  const ValueIterationPlanner planner(*world);
  FlowMapParams params;
  params.history = 4;
  FlowMap map(planner, params), fresh(planner, params);
  // a robot shuttling east and west; the fresh map learns only the last four syncs
  std::vector<SyncMessage> stream;
  for (int i = 0; i < 12; ++i) {
    const bool east = (i / 3) % 2 == 0;
    const double x = east ? 2.0 + 3.0 * (i % 3) : 8.0 - 3.0 * (i % 3);
    stream.push_back(sync_at(6.0 * i, {x, 2.0 + 0.1 * i, east ? 0.0 : std::numbers::pi}, 0.5, 0.0));
  }
  for (const auto& m : stream) map.learn(m);
  for (std::size_t i = stream.size() - 4; i < stream.size(); ++i) fresh.learn(stream[i]);
  EXPECT_EQ(map.cells(), fresh.cells());
  for (double x = 0.5; x < 20.0; x += 1.0)
    for (double y = 0.5; y < 4.0; y += 1.0)
      for (double d = 0.0; d < 6.28; d += std::numbers::pi / 8.0)
        ASSERT_EQ(map.count({x, y}, d), fresh.count({x, y}, d)) << x << " " << y << " " << d;
}

TEST(FlowMap, TheDirectionNearestTheHeadingThatRobotsDrove) {
  const auto world = test::box_room(20.0f, 20.0f);
  const ValueIterationPlanner planner(*world);
  FlowMap map(planner);
  // at (10, 10): three robots went north, one east (each 100 s apart: no chords)
  for (int i = 0; i < 3; ++i) map.learn(sync_at(100.0 * i, {10.3, 10.3, 1.6}, 0.5, 0.0));
  map.learn(sync_at(400.0, {10.3, 10.3, 0.1}, 0.5, 0.0));
  // heading north-east: north, the most driven within reach (within half a sector, 1/32 turn:
  // directions are kept by sector)
  const auto d = map.direction({10.3, 10.3}, 0.25 * std::numbers::pi, 0.6 * std::numbers::pi, 1);
  ASSERT_TRUE(d);
  EXPECT_NEAR(*d, 1.6, std::numbers::pi / 16.0);
  // heading south-east, north is beyond reach: east, once seen, when one count is enough
  const auto e = map.direction({10.3, 10.3}, -0.25 * std::numbers::pi, 0.6 * std::numbers::pi, 1);
  ASSERT_TRUE(e);
  EXPECT_NEAR(*e, 0.1, std::numbers::pi / 16.0);
  // but not at the default least of two counts; and none where nobody drove
  EXPECT_FALSE(map.direction({10.3, 10.3}, -0.25 * std::numbers::pi, 0.6 * std::numbers::pi));
  EXPECT_FALSE(map.direction({3.5, 3.5}, 0.0, std::numbers::pi));
  EXPECT_GT(map.bytes(), 0u);
}

}  // namespace
}  // namespace pss
