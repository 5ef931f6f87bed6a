// Benchmarks of the off-screen renderer: whole frames (draw, readback, PNG) and each step apart.
// llvmpipe rasterises on every core it may use, so the times are wall-clock (UseRealTime) and
// the CPU column is the whole process (MeasureProcessCPUTime: llvmpipe threads included). Run:
//   taskset -c 0 build/tests/bench/pss_bench --benchmark_filter='Render|Draw|Readback|Png'
//     --benchmark_repetitions=5 --benchmark_report_aggregates_only=true   (one line)
#include <benchmark/benchmark.h>

#include <map>

#include "pss/predictor/world.hpp"
#include "pss/renderer/jpeg.hpp"
#include "pss/renderer/renderer.hpp"
#include "test_util.hpp"

namespace pss {
namespace {

using test::office;
using test::willow;

// one renderer per backend and sample count for the whole run (contexts are expensive to create)
Renderer* renderer(GlBackend backend, int samples = RendererOptions{}.samples) {
  static std::map<std::pair<GlBackend, int>, std::unique_ptr<Renderer>> renderers;
  auto& r = renderers[{backend, samples}];
  if (!r) r = std::make_unique<Renderer>(backend, RendererOptions{samples});
  return r.get();
}

// the office from the corridor camera with the robot at the start pose
Scene office_scene() {
  Scene scene;
  scene.robots.push_back({*office().start(), Eigen::Vector4f::Zero(), false, "robot"});
  return scene;
}

// a whole frame: draw, readback and PNG encoding
void render_frame(benchmark::State& state, GlBackend backend, const World& world,
                  const std::string& camera) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  Renderer* r = renderer(backend);
  Scene scene;
  scene.robots.push_back({focus_pose(world, {}), Eigen::Vector4f::Zero(), false, "robot"});
  const Camera cam = make_camera(world, camera, scene.robots[0].pose, double(w) / h);
  Image image;
  std::size_t bytes = 0;
  for (auto _ : state) {
    r->draw(world, scene, cam, w, h);
    r->read_back(image);
    bytes = encode_png(image).size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["png_bytes"] = static_cast<double>(bytes);
}

void BM_RenderOffice(benchmark::State& state) {
  render_frame(state, GlBackend::osmesa, office(), "corridor");
}
BENCHMARK(BM_RenderOffice)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_RenderOfficeEgl(benchmark::State& state) {
  try {
    renderer(GlBackend::egl);
  } catch (const Error& e) {
    state.SkipWithError(e.what());
    return;
  }
  render_frame(state, GlBackend::egl, office(), "corridor");
}
BENCHMARK(BM_RenderOfficeEgl)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// the extruded willow map, seen whole from the top camera
void BM_RenderWillow(benchmark::State& state) {
  if (willow() == nullptr) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  state.counters["triangles"] = static_cast<double>(willow()->mesh().triangle_count());
  render_frame(state, GlBackend::osmesa, *willow(), "top");
}
BENCHMARK(BM_RenderWillow)
    ->Args({640, 480})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

void BM_RenderWillowFollow(benchmark::State& state) {
  if (willow() == nullptr) {
    state.SkipWithError("../shared/data/willow is absent");
    return;
  }
  render_frame(state, GlBackend::osmesa, *willow(), "follow");
}
BENCHMARK(BM_RenderWillowFollow)
    ->Args({640, 480})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// drawing alone, up to glFinish, by backend and multisampling
void BM_DrawOffice(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const auto backend = static_cast<GlBackend>(state.range(2));
  Renderer* r = renderer(backend, static_cast<int>(state.range(3)));
  const Scene scene = office_scene();
  const Camera cam = make_camera(office(), "corridor", scene.robots[0].pose, double(w) / h);
  for (auto _ : state) {
    r->draw(office(), scene, cam, w, h);
    r->finish();
  }
}
BENCHMARK(BM_DrawOffice)
    ->ArgNames({"w", "h", "egl", "samples"})
    ->Args({640, 480, 0, 4})
    ->Args({640, 480, 0, 1})
    ->Args({1280, 720, 0, 4})
    ->Args({640, 480, 1, 4})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// reading a finished frame back (resolved target -> upright RGB image)
void BM_ReadbackOffice(benchmark::State& state) {
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  Renderer* r = renderer(GlBackend::osmesa);
  const Scene scene = office_scene();
  r->draw(office(), scene, make_camera(office(), "corridor", scene.robots[0].pose, double(w) / h),
          w, h);
  r->finish();
  Image image;
  for (auto _ : state) {
    r->read_back(image);
    benchmark::DoNotOptimize(image.pixels.data());
  }
}
BENCHMARK(BM_ReadbackOffice)
    ->Args({640, 480})
    ->Args({1280, 720})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// the 640 x 480 corridor frame of the office scene, drawn once, that the encoders encode
const Image& corridor_frame() {
  static const Image frame = [] {
    const Scene scene = office_scene();
    return renderer(GlBackend::osmesa)->render(office(), scene, "corridor", 640, 480);
  }();
  return frame;
}

// PNG encoding of a 640 x 480 office frame: zlib level (1..6) x filter (none, sub, up, paeth)
void BM_PngEncode(benchmark::State& state) {
  const Image& frame = corridor_frame();
  const PngOptions options{static_cast<int>(state.range(0)),
                           static_cast<PngFilter>(state.range(1))};
  std::size_t bytes = 0;
  for (auto _ : state) {
    bytes = encode_png(frame, options).size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["png_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_PngEncode)
    ->ArgNames({"level", "filter"})
    ->ArgsProduct({{1, 2, 3, 4, 5, 6}, {0, 1, 2, 3}})
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

// a 640 x 480 office frame as JPEG (the streams' format): quality 80 must take at most 2 ms
void BM_JpegEncode(benchmark::State& state) {
  const Image& frame = corridor_frame();
  const int quality = static_cast<int>(state.range(0));
  std::size_t bytes = 0;
  for (auto _ : state) {
    bytes = encode_jpeg(frame, quality).size();
    benchmark::DoNotOptimize(bytes);
  }
  state.counters["jpeg_bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_JpegEncode)
    ->ArgName("quality")
    ->Arg(50)
    ->Arg(80)
    ->Arg(95)
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime()
    ->UseRealTime();

}  // namespace
}  // namespace pss
