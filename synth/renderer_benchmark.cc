// Benchmark: rendering a 1 Mpx frame (1024 x 1024) with ~300 grains in view, one core
// (aim: >= 100 frames/s). Signal only, signal + noise/quantisation, and with PNG
// encoding to memory.
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include "synth/renderer.h"
#include "synth/saltation_scene.h"

namespace splash::synth {
namespace {

struct Fixture {
  SceneOptions o;
  std::unique_ptr<SaltationScene> scene;
  std::unique_ptr<Renderer> renderer;
  int visible = 0;
  Fixture() {
    o.camera.width_px = 1024;
    o.camera.height_px = 1024;
    o.camera.bed_row_px = 1000;
    o.camera.pixel_size_m = 60e-6;
    o.launch.grains_in_flight = 900;  // ~1/3 in view and in the sheet
    scene = std::make_unique<SaltationScene>(o);
    scene->AdvanceTo(0);
    renderer = std::make_unique<Renderer>(o);
    for (const GrainImage& g : renderer->Project(scene->grains())) {
      visible += g.in_image && g.in_sheet;
    }
  }
};

Fixture& F() {
  static Fixture f;
  return f;
}

void BM_RenderSignal(benchmark::State& state) {
  for (auto _ : state) {
    cv::Mat m = F().renderer->RenderSignal(F().scene->grains(), F().scene->model());
    benchmark::DoNotOptimize(m.data);
  }
  state.counters["grains_visible"] = F().visible;
  state.counters["frames_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderSignal)->Unit(benchmark::kMillisecond);

void BM_RenderFrame(benchmark::State& state) {
  int frame = 0;
  for (auto _ : state) {
    cv::Mat m = F().renderer->Finish(
        F().renderer->RenderSignal(F().scene->grains(), F().scene->model()), frame++);
    benchmark::DoNotOptimize(m.data);
  }
  state.counters["grains_visible"] = F().visible;
  state.counters["frames_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrame)->Unit(benchmark::kMillisecond);

void BM_RenderFrameAndPng(benchmark::State& state) {
  int frame = 0;
  std::vector<uchar> buf;
  for (auto _ : state) {
    cv::Mat m = F().renderer->Finish(
        F().renderer->RenderSignal(F().scene->grains(), F().scene->model()), frame++);
    cv::imencode(".png", m, buf);
    benchmark::DoNotOptimize(buf.data());
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_RenderFrameAndPng)->Unit(benchmark::kMillisecond);

void BM_AdvanceScene(benchmark::State& state) {
  static double t = 0;  // the scene only moves forward: keep time across repetitions
  for (auto _ : state) {
    t += 1.0 / F().o.camera.frame_rate_hz;
    F().scene->AdvanceTo(t);
  }
  state.counters["frames_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_AdvanceScene)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace splash::synth

BENCHMARK_MAIN();
