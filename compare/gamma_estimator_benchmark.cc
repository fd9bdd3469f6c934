// Benchmark: EstimateGamma with B = 9999 on 100 000 samples in 10 000 tracks (the target:
// well under a second on 2 cores). Run: build-bench/bench/gamma_benchmark
// (-DSPLASH_BUILD_BENCHMARKS=ON)
#include <benchmark/benchmark.h>

#include "compare/gamma_estimator.h"
#include "compare/synthetic_samples.h"

namespace splash::compare {
namespace {

const core::SamplesFile& Data() {
  static const core::SamplesFile s = [] {
    SyntheticSamplesOptions o;
    o.tracks = 10000;
    o.frames = 20000;
    o.min_track = 9;  // mean 10 in-window samples per track: 100 000 samples
    o.max_track = 11;
    o.sigma_frame = 0.1;
    o.seed = 1;
    return *GenerateSyntheticSamples(o);
  }();
  return s;
}

void BM_EstimateGamma(benchmark::State& state) {
  GammaOptions o;
  o.resamples = 9999;
  o.threads = static_cast<int>(state.range(0));
  o.bca = state.range(1) != 0;
  size_t n = 0;
  for (auto _ : state) {
    auto r = EstimateGamma(Data(), o);
    benchmark::DoNotOptimize(r);
    n = r->n_samples;
  }
  state.counters["samples"] = static_cast<double>(n);
}
BENCHMARK(BM_EstimateGamma)
    ->ArgsProduct({{1, 2}, {0, 1}})
    ->ArgNames({"threads", "bca"})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

}  // namespace
}  // namespace splash::compare

BENCHMARK_MAIN();
