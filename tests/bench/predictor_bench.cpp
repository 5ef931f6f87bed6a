// Benchmarks of the world model and the sensor simulation (paper 3.4). Run on one core:
//   taskset -c 0 build/tests/bench/pss_bench --benchmark_filter='Scan|SceneBuild|Grid'
#include <benchmark/benchmark.h>

#include "pss/predictor/ros_map.hpp"
#include "pss/predictor/sensors.hpp"
#include "pss/predictor/world.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::office;

// one full B21 scan: two 361-beam lasers and 24 sonar cones, with noise and reflections
void BM_ScanOffice(benchmark::State& state) {
  SensorSimulator sim(office());
  Rng rng(1);
  SensorReadings out;
  const Pose2 start = *office().start();
  int i = 0;
  for (auto _ : state) {
    // walk along the corridor so the rays see different geometry
    const Pose2 pose{start.x + 0.01 * (i++ % 2000), start.y, start.theta + 0.001 * (i % 500)};
    sim.scan(pose, &rng, out);
    benchmark::DoNotOptimize(out.sonars.data());
  }
}
BENCHMARK(BM_ScanOffice)->Unit(benchmark::kMicrosecond);

void BM_ScanOfficeIdeal(benchmark::State& state) {
  SensorSimulator sim(office());
  SensorReadings out;
  const Pose2 start = *office().start();
  for (auto _ : state) {
    sim.scan(start, nullptr, out);
    benchmark::DoNotOptimize(out.sonars.data());
  }
}
BENCHMARK(BM_ScanOfficeIdeal)->Unit(benchmark::kMicrosecond);

// the Embree scene of the extruded willow map (the mesh is built once outside the loop)
void BM_SceneBuildWillow(benchmark::State& state) {
  const auto yaml = test::willow_yaml();
  if (yaml.empty()) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  const TriangleMesh mesh = extrude_ros_map(load_ros_map(yaml));
  state.counters["triangles"] = static_cast<double>(mesh.triangle_count());
  for (auto _ : state) {
    RayScene scene(mesh);
    benchmark::DoNotOptimize(&scene);
  }
}
BENCHMARK(BM_SceneBuildWillow)->Unit(benchmark::kMillisecond);

void BM_ExtrudeWillow(benchmark::State& state) {
  const auto yaml = test::willow_yaml();
  if (yaml.empty()) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  const RosMap map = load_ros_map(yaml);
  for (auto _ : state) benchmark::DoNotOptimize(extrude_ros_map(map).triangles.data());
}
BENCHMARK(BM_ExtrudeWillow)->Unit(benchmark::kMillisecond);

// projection of the office to its 5 cm grid, and the distance map on top
void BM_GridProjectionOffice(benchmark::State& state) {
  const World& w = office();
  GridSpec spec = w.grid_spec();
  spec.cell_size = 0.05;
  for (auto _ : state)
    benchmark::DoNotOptimize(project_to_grid(w.mesh(), spec, w.area()).cells().data());
}
BENCHMARK(BM_GridProjectionOffice)->Unit(benchmark::kMillisecond);

void BM_DistanceMapOffice(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(DistanceMap(office().grid()).values().data());
}
BENCHMARK(BM_DistanceMapOffice)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace pss

BENCHMARK_MAIN();
