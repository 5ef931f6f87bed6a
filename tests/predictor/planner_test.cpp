#include "pss/predictor/planner.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "test_util.hpp"

namespace pss {
namespace {

using Eigen::Vector2d;

// A room [0, sx] x [0, sy] with 0.1 m walls around it and extra wall boxes (x0, y0, x1, y1)
// inside. The grid is given cell for cell (a cell is occupied when its centre lies in a wall),
// so that the numbers below depend only on the planner.
std::unique_ptr<World> room(float sx, float sy, const std::vector<Eigen::Vector4f>& boxes) {
  const float t = 0.1f, h = 2.0f;
  std::vector<Eigen::Vector4f> walls = {
      {-t, -t, sx + t, 0}, {-t, sy, sx + t, sy + t}, {-t, 0, 0, sy}, {sx, 0, sx + t, sy}};
  walls.insert(walls.end(), boxes.begin(), boxes.end());
  TriangleMesh mesh;
  for (const auto& b : walls) mesh.add_box({b[0], b[1], 0}, {b[2], b[3], h}, 0);
  mesh.add_box({-t, -t, -0.05f}, {sx + t, sy + t, 0}, 1);
  constexpr double kCell = 0.05;
  OccupancyGrid grid({-t, -t}, kCell, static_cast<int>(std::lround((sx + 2 * t) / kCell)),
                     static_cast<int>(std::lround((sy + 2 * t) / kCell)));
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      const Vector2d c = grid.center_of({x, y});
      for (const auto& b : walls)
        if (c.x() > b[0] && c.x() < b[2] && c.y() > b[1] && c.y() < b[3]) grid.set_occupied({x, y});
    }
  }
  Material floor = plaster_material();
  floor.name = "floor";
  return std::make_unique<World>(
      "room", std::move(mesh), std::vector<Material>{plaster_material(), floor},
      load_robot(test::models_dir() / "b21" / "b21.json"), GridSpec{}, std::move(grid));
}

// 8 m x 4 m, split at x = 4 by a 0.2 m wall with a 1 m gap at y in [1.5, 2.5]
std::unique_ptr<World> wall_with_gap() {
  return room(8.0f, 4.0f, {{3.9f, 0.0f, 4.1f, 1.5f}, {3.9f, 2.5f, 4.1f, 4.0f}});
}

// the shortest path of a disc of radius r from (1, 3) to (7, 3) through that gap: tangent to the
// circle of radius r around the gap's upper corner (3.9, 2.5), along y = 2.5 - r past the wall's
// 0.2 m thickness, and symmetrically up to the goal
double gap_optimum(double r) {
  const Vector2d s(1.0, 3.0), c(3.9, 2.5);
  const double d = (c - s).norm();
  const double tangent = std::sqrt(d * d - r * r);
  const double turn = std::atan2(s.y() - c.y(), c.x() - s.x()) + std::asin(r / d);
  return 2.0 * (tangent + r * turn) + 0.2;
}

// distance from p to the nearest occupied cell centre of the un-inflated grid, by brute force
double wall_distance(const OccupancyGrid& grid, const Vector2d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int y = 0; y < grid.height(); ++y)
    for (int x = 0; x < grid.width(); ++x)
      if (grid.occupied({x, y})) best = std::min(best, (grid.center_of({x, y}) - p).norm());
  return best;
}

// every point of every segment (sampled each 1 cm) keeps radius - half a cell from the walls
void expect_clear(const World& world, const std::vector<Vector2d>& path, double radius) {
  const double limit = radius - 0.5 * world.grid().cell_size();
  for (std::size_t k = 1; k < path.size(); ++k) {
    const double len = (path[k] - path[k - 1]).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / 0.01)));
    for (int i = 0; i <= n; ++i) {
      const Vector2d p = path[k - 1] + (path[k] - path[k - 1]) * (double(i) / n);
      ASSERT_GE(wall_distance(world.grid(), p), limit)
          << "segment " << k << " at " << p.transpose();
    }
  }
}

TEST(PlannerTest, EmptyRoomIsAStraightLine) {
  const auto world = room(6.0f, 4.0f, {});
  const ValueIterationPlanner planner(*world);
  const auto plan = planner.plan({1.0, 1.0}, {5.0, 3.0});
  ASSERT_TRUE(plan.reachable);
  ASSERT_EQ(plan.path.size(), 2u);
  EXPECT_EQ(plan.path.front(), Vector2d(1.0, 1.0));
  EXPECT_EQ(plan.path.back(), Vector2d(5.0, 3.0));   // a free goal cell keeps the goal itself
  EXPECT_NEAR(plan.length, std::sqrt(20.0), 1e-12);  // rounding of the norm only
  expect_clear(*world, plan.path, world->robot().radius);
}

TEST(PlannerTest, WallWithGapIsNearTheShortestPath) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  const auto vf = planner.value_function({7.0, 3.0});
  const auto plan = planner.plan(*vf, {1.0, 3.0}, {7.0, 3.0});
  ASSERT_TRUE(plan.reachable);
  const double optimum = gap_optimum(world->robot().radius);
  // the grid and its conservative inflation (up to 0.21 cell beyond the radius) cost a little
  EXPECT_GE(plan.length, optimum - 1e-9);
  EXPECT_LE(plan.length, 1.02 * optimum);
  expect_clear(*world, plan.path, world->robot().radius);
  // every descent cell is free in the inflated grid
  const auto cells = planner.descent(*vf, {1.0, 3.0});
  for (const Cell& c : cells) EXPECT_FALSE(planner.inflated_grid().occupied(c));
  // pinned regression numbers
  EXPECT_EQ(plan.path.size(), 5u);
  EXPECT_EQ(cells.size(), 121u);
  EXPECT_NEAR(plan.length, 6.19748, 1e-5);  // optimum 6.19734
  EXPECT_EQ(vf->reachable_count(), 9684u);
}

TEST(PlannerTest, BellmanEquationHoldsOnEveryFreeCell) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  const auto vf = planner.value_function({6.0, 1.0});
  const OccupancyGrid& grid = planner.inflated_grid();
  constexpr double kInf = std::numeric_limits<double>::infinity();
  std::size_t checked = 0;
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      const Cell c{x, y};
      if (grid.occupied(c)) {
        EXPECT_EQ(vf->value(c), kInf);
        continue;
      }
      double best = kInf;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx)
          if (dx != 0 || dy != 0)
            best = std::min(best,
                            vf->value({x + dx, y + dy}) + planner.step_cost(c, {x + dx, y + dy}));
      if (c == vf->goal_cell()) {
        EXPECT_EQ(vf->value(c), 0.0);
      } else {
        // the values are sums of the same integer move costs, scaled: only rounding of the scale
        EXPECT_NEAR(vf->value(c), best, 1e-12 * best) << x << "," << y;
      }
      ++checked;
    }
  }
  // every free cell of this map is connected to the goal
  EXPECT_EQ(checked, vf->reachable_count());
}

TEST(PlannerTest, DiagonalMovesDoNotCutBlockedCorners) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  const OccupancyGrid& grid = planner.inflated_grid();
  int corners = 0;
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      for (const auto& [dx, dy] : {std::pair{1, 1}, {1, -1}, {-1, 1}, {-1, -1}}) {
        const Cell a{x, y}, b{x + dx, y + dy};
        if (grid.blocked(a) || grid.blocked(b)) continue;
        const bool cut = grid.blocked({x + dx, y}) || grid.blocked({x, y + dy});
        if (cut) ++corners;
        EXPECT_EQ(std::isinf(planner.step_cost(a, b)), cut) << x << "," << y;
      }
    }
  }
  EXPECT_GT(corners, 0);  // the map has such corners, so the check did something
}

TEST(PlannerTest, GoalInsideAnObstacleSnapsToTheNearestFreeCell) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  const Vector2d goal(4.0, 3.2);  // inside the wall
  const auto vf = planner.value_function(goal);
  const OccupancyGrid& grid = planner.inflated_grid();
  ASSERT_FALSE(grid.occupied(vf->goal_cell()));
  EXPECT_EQ(vf->goal(), grid.center_of(vf->goal_cell()));
  const double snapped = (vf->goal() - goal).norm();
  for (int y = 0; y < grid.height(); ++y)
    for (int x = 0; x < grid.width(); ++x)
      if (!grid.occupied({x, y})) {
        ASSERT_GE((grid.center_of({x, y}) - goal).norm(), snapped);
      }
  // inflation 0.26 + 0.21 cell beyond the wall face 0.1 m away
  EXPECT_NEAR(snapped, 0.1 + 0.26, 0.05 + 1e-9);  // within a cell of the geometric answer
  const auto plan = planner.plan(*vf, {1.0, 3.0}, goal);
  ASSERT_TRUE(plan.reachable);
  EXPECT_EQ(plan.path.back(), vf->goal());
}

TEST(PlannerTest, EnclosedGoalIsReportedUnreachable) {
  // a closed 1.6 m box in the middle of the room
  const auto world = room(6.0f, 6.0f,
                          {{2.0f, 2.0f, 4.0f, 2.2f},
                           {2.0f, 3.8f, 4.0f, 4.0f},
                           {2.0f, 2.2f, 2.2f, 3.8f},
                           {3.8f, 2.2f, 4.0f, 3.8f}});
  const ValueIterationPlanner planner(*world);
  const auto vf = planner.value_function({3.0, 3.0});
  // the computation only visited the enclosure: the centres 2.475 .. 3.525 free of the
  // inflation (0.26 m + 0.21 cell from the wall's inner cell centres at 2.175 and 3.825)
  EXPECT_EQ(vf->reachable_count(), 22u * 22u);
  EXPECT_FALSE(vf->reachable({1.0, 1.0}));
  const auto plan = planner.plan(*vf, {1.0, 1.0}, {3.0, 3.0});
  EXPECT_FALSE(plan.reachable);
  EXPECT_TRUE(plan.path.empty());
  EXPECT_EQ(plan.length, 0.0);
  EXPECT_FALSE(planner.target(*vf, {1.0, 1.0}).has_value());
  EXPECT_TRUE(vf->reachable({3.0, 3.0}));
}

TEST(PlannerTest, StartInAnObstacleOrOutsideCannotReach) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  const auto vf = planner.value_function({7.0, 3.0});
  for (const Vector2d& from : {Vector2d(4.0, 3.0), Vector2d(-5.0, 1.0), Vector2d(20.0, 1.0),
                               Vector2d(std::nan(""), 1.0)}) {
    EXPECT_FALSE(vf->reachable(from)) << from.transpose();
    EXPECT_FALSE(planner.plan(*vf, from, {7.0, 3.0}).reachable) << from.transpose();
    EXPECT_FALSE(planner.target(*vf, from).has_value()) << from.transpose();
  }
}

TEST(PlannerTest, StartInsideTheInflationLeavesItFirst) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  const Vector2d from(0.1, 2.0);  // 0.1 m from the west wall: free, but inside the inflation
  ASSERT_TRUE(planner.inflated_grid().occupied(planner.inflated_grid().cell_of(from)));
  const auto vf = planner.value_function({2.0, 2.0});
  EXPECT_TRUE(vf->reachable(from));
  const auto plan = planner.plan(*vf, from, {2.0, 2.0});
  ASSERT_TRUE(plan.reachable);
  ASSERT_GE(plan.path.size(), 3u);
  EXPECT_EQ(plan.path[0], from);
  // the first leg reaches the nearest free cell: about inflation - 0.1 m away
  EXPECT_NEAR((plan.path[1] - from).norm(), 0.26 + 0.01 - 0.1, 0.05);  // within a cell
  const auto target = planner.target(*vf, from);
  ASSERT_TRUE(target.has_value());
  EXPECT_EQ(*target, plan.path[1]);
}

TEST(PlannerTest, TargetIsTheFarthestVisiblePathPointWithinTheLookahead) {
  const auto world = room(8.0f, 4.0f, {});
  const ValueIterationPlanner planner(*world);
  const auto vf = planner.value_function({7.0, 2.0});
  const auto target = planner.target(*vf, {1.0, 2.0});
  ASSERT_TRUE(target.has_value());
  // straight along y = 2 up to the look-ahead of 3 m, to within a cell
  EXPECT_NEAR(target->x(), 4.0, 0.05);
  EXPECT_NEAR(target->y(), 2.0, 0.05);
  EXPECT_LE((*target - Vector2d(1.0, 2.0)).norm(), planner.params().lookahead);
  // close to the goal the target is the goal
  EXPECT_EQ(*planner.target(*vf, {5.5, 2.5}), vf->goal());

  // behind the gap the target stays in sight: on the near side of the wall or in the gap
  const auto gap = wall_with_gap();
  const ValueIterationPlanner gap_planner(*gap);
  const auto gap_vf = gap_planner.value_function({7.0, 3.0});
  const auto t = gap_planner.target(*gap_vf, {2.0, 3.5});
  ASSERT_TRUE(t.has_value());
  EXPECT_TRUE(gap_planner.line_of_sight({2.0, 3.5}, *t));
  EXPECT_LE((*t - Vector2d(2.0, 3.5)).norm(), 3.0);
  EXPECT_GT((*t - Vector2d(2.0, 3.5)).norm(), 1.5);  // well ahead, not the robot's own cell
}

TEST(PlannerTest, BoundedValueFunctionsAgreeWithTheFullOneWhereTheyReach) {
  // a long hall: a goal near the start settles a small part of it
  const auto world = room(40.0f, 4.0f, {});
  PlannerParams params;
  params.bounded_margin = 3.0;
  const ValueIterationPlanner planner(*world, params);
  const Vector2d goal(5.0, 2.0), from(2.0, 2.0);
  const auto full = planner.compute_value_function(goal);
  const auto bounded = planner.compute_value_function(goal, from);
  EXPECT_TRUE(full->complete());
  ASSERT_FALSE(bounded->complete());
  // the start's value is 3 m (straight, no clearance cost in the middle of the hall) plus the
  // margin of 3 m: the bound is 6 m, up to one move's cost of rounding
  EXPECT_NEAR(bounded->bound(), full->value_at(from) + 3.0, 0.08);
  EXPECT_LT(bounded->reachable_count(), full->reachable_count() / 3);
  // it keeps the values of the region it settled only (the hall is 10 times as long as that)
  EXPECT_LT(bounded->bytes(), full->bytes() / 3);
  const OccupancyGrid& g = planner.inflated_grid();
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const double b = bounded->value({x, y}), f = full->value({x, y});
      if (f <= bounded->bound()) {
        ASSERT_EQ(b, f) << x << "," << y;  // settled values are final: the same integer sums
      } else {
        ASSERT_TRUE(std::isinf(b)) << x << "," << y;
      }
    }
  }
  // the same target and plan as with the full values
  EXPECT_EQ(planner.target(*bounded, from).value(), planner.target(*full, from).value());
  EXPECT_EQ(planner.plan(*bounded, from, goal).path, planner.plan(*full, from, goal).path);
}

TEST(PlannerTest, EachComputationGivesWhatAFreshPlannerGives) {
  // the computations share scratch grids: those stopped at their bound (cells still queued
  // beyond it) and complete ones, on either side of a wall's gap, leave nothing for the next
  const auto world = room(12.0f, 6.0f, {{5.9f, 0.0f, 6.1f, 2.5f}, {5.9f, 3.5f, 6.1f, 6.0f}});
  PlannerParams params;
  params.bounded_margin = 1.0;
  const ValueIterationPlanner shared(*world, params);
  const Vector2d goals[] = {{2.0, 3.0}, {10.0, 1.0}, {3.0, 1.0}, {9.0, 4.0}};
  const Vector2d starts[] = {{3.0, 3.0}, {1.0, 5.0}, {11.0, 5.0}, {8.0, 4.0}};
  const OccupancyGrid& g = shared.inflated_grid();
  for (int k = 0; k < 4; ++k) {
    for (const bool bounded : {true, false}) {
      const auto a = bounded ? shared.compute_value_function(goals[k], starts[k])
                             : shared.compute_value_function(goals[k]);
      const ValueIterationPlanner fresh(*world, params);
      const auto b = bounded ? fresh.compute_value_function(goals[k], starts[k])
                             : fresh.compute_value_function(goals[k]);
      ASSERT_EQ(a->bound(), b->bound());
      ASSERT_EQ(a->reachable_count(), b->reachable_count());
      for (int y = -1; y <= g.height(); ++y)
        for (int x = -1; x <= g.width(); ++x)
          ASSERT_EQ(a->value({x, y}), b->value({x, y})) << k << " " << x << "," << y;
    }
  }
}

TEST(PlannerTest, BadInputIsAnError) {
  const auto world = wall_with_gap();
  const ValueIterationPlanner planner(*world);
  EXPECT_THROW(planner.value_function({std::nan(""), 1.0}), Error);
  EXPECT_THROW(planner.value_function({50.0, 1.0}), Error);
  EXPECT_THROW(planner.plan({1.0, 1.0}, {1.0, -9.0}), Error);
  for (auto set :
       {+[](PlannerParams& p) { p.lookahead = 0.0; },
        +[](PlannerParams& p) { p.clearance_range = -1.0; },
        +[](PlannerParams& p) { p.clearance_weight = 1e6; },
        +[](PlannerParams& p) { p.cache_budget_mib = std::nan(""); },
        +[](PlannerParams& p) { p.inflation = std::numeric_limits<double>::infinity(); }}) {
    PlannerParams p;
    set(p);
    EXPECT_THROW(ValueIterationPlanner(*world, p), Error);
  }
  try {
    planner.value_function({50.0, 1.0});
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "planner: the goal (50, 1) is outside the grid");
  }
}

TEST(PlannerTest, OfficeCorridorPlan) {
  const auto world = World::load(test::office_manifest());
  const ValueIterationPlanner planner(*world);
  ASSERT_TRUE(world->start().has_value());
  const Vector2d from(world->start()->x, world->start()->y);
  // a goal 4 m along the corridor (+x)
  const auto plan = planner.plan(from, from + Vector2d(4.0, 0.0));
  ASSERT_TRUE(plan.reachable);
  EXPECT_NEAR(plan.length, 4.0, 0.08);  // straight down the corridor, within the goal's snap
  expect_clear(*world, plan.path, world->robot().radius);
}

}  // namespace
}  // namespace pss
