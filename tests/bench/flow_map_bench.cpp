// Benchmarks of where robots drive (flow_map.hpp). Run on one core:
//   taskset -c 0 build/tests/bench/pss_bench --benchmark_filter='FlowMap'
#include <benchmark/benchmark.h>

#include <cmath>

#include "pss/predictor/flow_map.hpp"
#include "pss/predictor/planner.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::willow;

// A robot crossing the willow map between free cells, a sync every 3 s at 0.5 m/s.
std::vector<SyncMessage> willow_stream(const ValueIterationPlanner& planner, std::size_t count) {
  const OccupancyGrid& grid = planner.inflated_grid();
  std::vector<Eigen::Vector2d> free;
  for (std::size_t i = 0; i < grid.size(); i += 997) {
    const Cell c{static_cast<int>(i % grid.width()), static_cast<int>(i / grid.width())};
    if (!grid.occupied(c)) free.push_back(grid.center_of(c));
  }
  std::vector<SyncMessage> out;
  Eigen::Vector2d at = free.front();
  for (std::size_t k = 1; out.size() < count; ++k) {
    const Eigen::Vector2d to = free[(k * 7919) % free.size()];
    const Eigen::Vector2d d = to - at;
    const double theta = std::atan2(d.y(), d.x());
    for (double s = 0.0; s < d.norm() && out.size() < count; s += 1.5) {
      SyncMessage m;
      m.stamp = 3.0 * static_cast<double>(out.size());
      const Eigen::Vector2d p = at + s * d.normalized();
      m.pose = {p.x(), p.y(), theta};
      m.v = 0.5;
      out.push_back(m);
    }
    at = to;
  }
  return out;
}

// one sync learned with the window full (512 syncs): its direction, its chord, the oldest's
// taken away
void BM_FlowMapLearnWillow(benchmark::State& state) {
  if (willow() == nullptr) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  const ValueIterationPlanner planner(*willow());
  const auto stream = willow_stream(planner, 20000);
  FlowMap map(planner);
  std::size_t i = 0;
  for (; i < 512; ++i) map.learn(stream[i]);
  for (auto _ : state) {
    map.learn(stream[i]);
    i = i + 1 < stream.size() ? i + 1 : 512;
  }
  state.counters["bytes"] = static_cast<double>(map.bytes());
  state.counters["cells"] = static_cast<double>(map.cells());
}
BENCHMARK(BM_FlowMapLearnWillow)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace pss
