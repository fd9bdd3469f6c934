// Benchmarks: detection on a 1 Mpx 8-bit frame with ~300 grains (one core), and
// linking throughput (detections per second) on synthetic ballistic grains.
#include <benchmark/benchmark.h>

#include <random>

#include "synth/renderer.h"
#include "synth/saltation_scene.h"
#include "tracking/detector.h"
#include "tracking/linker.h"

namespace splash::tracking {
namespace {

struct Frame {
  cv::Mat image, background;
  int visible = 0;
  Frame() {
    synth::SceneOptions o;
    o.camera.width_px = 1024;
    o.camera.height_px = 1024;
    o.camera.bed_row_px = 1000;
    o.camera.pixel_size_m = 60e-6;
    o.launch.grains_in_flight = 900;
    synth::SaltationScene scene(o);
    scene.AdvanceTo(0);
    synth::Renderer r(o);
    r.Finish(r.RenderSignal(scene.grains(), scene.model()), 0).convertTo(image, CV_32F, 1 / 255.0);
    background = r.background();
    for (const synth::GrainImage& g : r.Project(scene.grains()))
      visible += g.in_image && g.in_sheet;
  }
};

const Frame& F() {
  static Frame f;
  return f;
}

// Argument: 1 with the split of two grains' streaks (the default), 0 without.
void BM_DetectGrains1Mpx(benchmark::State& state) {
  DetectorOptions o;
  o.spot_sigma_px = 1.3;
  if (state.range(0) == 0) o.split_evidence = 0;
  size_t n = 0;
  for (auto _ : state) n = DetectGrains(F().image, F().background, 0, o).size();
  state.counters["detections"] = static_cast<double>(n);
  state.counters["grains_in_sheet"] = F().visible;
  state.counters["frames_per_s"] =
      benchmark::Counter(state.iterations(), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DetectGrains1Mpx)->Arg(1)->Arg(0)->Unit(benchmark::kMillisecond);

void BM_Link(benchmark::State& state) {
  // 300 ballistic grains per frame for 200 frames (60 000 detections), re-spawned when they
  // leave a 1024 x 1024 field.
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = 300, frames = 200;
  std::vector<std::vector<Detection>> all(frames);
  std::vector<std::array<double, 4>> g(n);
  for (auto& s : g) s = {1024 * u(rng), 1000 * u(rng), 5 + 20 * u(rng), -8 + 16 * u(rng)};
  for (int f = 0; f < frames; ++f) {
    for (auto& s : g) {
      s[0] += s[2];
      s[1] += s[3];
      s[3] += 0.05;
      if (s[0] > 1024 || s[1] > 1000 || s[1] < 0)
        s = {0, 1000 * u(rng), 5 + 20 * u(rng), -8 + 16 * u(rng)};
      Detection d;
      d.frame = f;
      d.x = s[0];
      d.y = s[1];
      all[f].push_back(d);
    }
  }
  for (auto _ : state) {
    LinkerOptions o;
    o.gravity_px = 0.05;
    o.prior_dx_px = 15;
    Linker linker(o);
    for (int f = 0; f < frames; ++f) linker.AddFrame(f, all[f]);
    linker.Finish();
    benchmark::DoNotOptimize(linker.TakeFinished());
  }
  state.counters["detections_per_s"] = benchmark::Counter(
      static_cast<double>(state.iterations()) * n * frames, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Link)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace splash::tracking

BENCHMARK_MAIN();
