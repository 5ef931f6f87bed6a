// Benchmarks of the path planner (paper 3.3). Run on one core:
//   taskset -c 0 build/tests/bench/pss_bench --benchmark_filter='Planner'
#include <benchmark/benchmark.h>

#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::office;
using test::willow;

// free cells of the inflated grid, spread over the map: goals and starts of the benchmarks
std::vector<Eigen::Vector2d> free_points(const ValueIterationPlanner& planner, int count) {
  const OccupancyGrid& grid = planner.inflated_grid();
  std::vector<Eigen::Vector2d> points;
  const std::size_t stride = grid.size() / (4 * count) + 1;
  for (std::size_t i = 0; i < grid.size() && static_cast<int>(points.size()) < count; i += stride) {
    const Cell c{static_cast<int>(i % grid.width()), static_cast<int>(i / grid.width())};
    if (!grid.occupied(c)) points.push_back(grid.center_of(c));
  }
  return points;
}

// the whole value function of the willow map for one goal (no cache)
void BM_PlannerValueFunctionWillow(benchmark::State& state) {
  if (willow() == nullptr) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  const ValueIterationPlanner planner(*willow());
  const auto goals = free_points(planner, 16);
  std::size_t i = 0, reached = 0;
  for (auto _ : state) {
    const auto vf = planner.compute_value_function(goals[i++ % goals.size()]);
    reached = vf->reachable_count();
    benchmark::DoNotOptimize(vf.get());
  }
  state.counters["cells"] = static_cast<double>(planner.inflated_grid().size());
  state.counters["reached"] = static_cast<double>(reached);
}
BENCHMARK(BM_PlannerValueFunctionWillow)->Unit(benchmark::kMillisecond);

// what a sync costs the planner: the values for a goal a few metres from the robot (bounded by
// the robot's value and the margin), no cache, on the willow map
void BM_PlannerBoundedValueFunctionWillow(benchmark::State& state) {
  if (willow() == nullptr) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  const ValueIterationPlanner planner(*willow());
  // pairs of free points 4-8 m apart that reach each other
  const auto points = free_points(planner, 400);
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> pairs;
  for (std::size_t a = 0; a < points.size() && pairs.size() < 16; ++a) {
    for (std::size_t b = a + 1; b < points.size(); ++b) {
      const double d = (points[a] - points[b]).norm();
      if (d < 4.0 || d > 8.0 || !planner.value_function(points[b])->reachable(points[a])) continue;
      pairs.emplace_back(points[a], points[b]);
      break;
    }
  }
  if (pairs.empty()) {
    state.SkipWithError("no pair of points 4-8 m apart");
    return;
  }
  std::size_t i = 0, settled = 0;
  for (auto _ : state) {
    const auto& [from, goal] = pairs[i++ % pairs.size()];
    const auto vf = planner.compute_value_function(goal, from);
    settled = vf->reachable_count();
    benchmark::DoNotOptimize(vf.get());
  }
  state.counters["settled"] = static_cast<double>(settled);
  state.counters["cells"] = static_cast<double>(planner.inflated_grid().size());
}
BENCHMARK(BM_PlannerBoundedValueFunctionWillow)->Unit(benchmark::kMillisecond);

// building the planner (inflation, move costs) for the willow map
void BM_PlannerSetupWillow(benchmark::State& state) {
  if (willow() == nullptr) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  for (auto _ : state) {
    const ValueIterationPlanner planner(*willow());
    benchmark::DoNotOptimize(&planner);
  }
}
BENCHMARK(BM_PlannerSetupWillow)->Unit(benchmark::kMillisecond);

// plan() on the office with the value function cached: descent and string pulling
void BM_PlannerPlanOffice(benchmark::State& state) {
  const ValueIterationPlanner planner(office());
  const auto points = free_points(planner, 32);
  const Eigen::Vector2d goal = points.back();
  const auto vf = planner.value_function(goal);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto plan = planner.plan(*vf, points[i++ % (points.size() - 1)], goal);
    benchmark::DoNotOptimize(plan.length);
  }
}
BENCHMARK(BM_PlannerPlanOffice)->Unit(benchmark::kMicrosecond);

// the intermediate target for the collision avoidance, from spread-out starts (willow when
// present, else the office)
void BM_PlannerTarget(benchmark::State& state) {
  const World& world = willow() != nullptr ? *willow() : office();
  const ValueIterationPlanner planner(world);
  const auto points = free_points(planner, 64);
  const auto vf = planner.value_function(points.front());
  std::size_t i = 0;
  for (auto _ : state) {
    const auto target = planner.target(*vf, points[i++ % points.size()]);
    benchmark::DoNotOptimize(target);
  }
}
BENCHMARK(BM_PlannerTarget)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pss
