#include "compare/ratio_bootstrap.h"

#include <gsl/gsl_rng.h>
#include <gsl/gsl_statistics_double.h>
#include <omp.h>

#include <cmath>

#include "core/check.h"

namespace splash::compare {
namespace {
constexpr int kChunk = 64;

// Uniform index in [0, n) from a generator with 32-bit output, exactly unbiased, without a
// division in the common case (Lemire 2019, "Fast random integer generation in an interval").
inline unsigned long UniformIndex(gsl_rng* r, uint32_t n) {
  uint64_t m = static_cast<uint64_t>(gsl_rng_get(r)) * n;
  uint32_t low = static_cast<uint32_t>(m);
  if (low < n) {
    const uint32_t threshold = static_cast<uint32_t>(-n) % n;
    while (low < threshold) {
      m = static_cast<uint64_t>(gsl_rng_get(r)) * n;
      low = static_cast<uint32_t>(m);
    }
  }
  return static_cast<unsigned long>(m >> 32);
}

uint64_t SplitMix(uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}
}  // namespace

uint64_t MixSeed(uint64_t a, uint64_t b, uint64_t c) {
  return SplitMix(SplitMix(SplitMix(a) ^ b) ^ c);
}

double DeltaSe(std::span<const ClusterTotal> clusters) {
  const size_t g = clusters.size();
  if (g < 2) return NAN;
  double sx = 0, sy = 0;
  for (const ClusterTotal& c : clusters) {
    sx += c.x;
    sy += c.y;
  }
  if (sx == 0) return NAN;
  const double r = sy / sx;
  double ss = 0;
  for (const ClusterTotal& c : clusters) {
    const double u = c.y - r * c.x;
    ss += u * u;
  }
  return std::sqrt(static_cast<double>(g) / (g - 1) * ss) / std::fabs(sx);
}

BootstrapDraws ResampleRatio(std::span<const ClusterTotal> clusters, int resamples, uint64_t seed,
                             uint64_t stream, int threads) {
  SPLASH_CHECK(resamples > 0);
  SPLASH_CHECK(clusters.size() >= 2, "need >= 2 clusters, got {}", clusters.size());
  BootstrapDraws out;
  out.ratio.resize(resamples);
  out.se.resize(resamples);
  SPLASH_CHECK(clusters.size() < (1ULL << 32), "too many clusters");
  const uint32_t g = static_cast<uint32_t>(clusters.size());
  const double gfac = static_cast<double>(g) / (g - 1);
  const int n_chunks = (resamples + kChunk - 1) / kChunk;
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
#pragma omp parallel num_threads(nthreads)
  {
    gsl_rng* rng = gsl_rng_alloc(gsl_rng_taus2);
    SPLASH_CHECK(gsl_rng_min(rng) == 0 && gsl_rng_max(rng) == 0xffffffffUL);
#pragma omp for schedule(static)
    for (int chunk = 0; chunk < n_chunks; ++chunk) {
      gsl_rng_set(rng, MixSeed(seed, stream, static_cast<uint64_t>(chunk)));
      const int b_end = std::min(resamples, (chunk + 1) * kChunk);
      for (int b = chunk * kChunk; b < b_end; ++b) {
        double sx = 0, sy = 0, sxx = 0, sxy = 0, syy = 0;
        for (uint32_t i = 0; i < g; ++i) {
          const ClusterTotal& c = clusters[UniformIndex(rng, g)];
          sx += c.x;
          sy += c.y;
          sxx += c.x * c.x;
          sxy += c.x * c.y;
          syy += c.y * c.y;
        }
        const double r = sy / sx;
        const double ss = std::max(0.0, syy - 2 * r * sxy + r * r * sxx);
        out.ratio[b] = r;
        out.se[b] = std::sqrt(gfac * ss) / std::fabs(sx);
      }
    }
    gsl_rng_free(rng);
  }
  return out;
}

double QuantileSorted(std::span<const double> sorted, double p) {
  SPLASH_CHECK(!sorted.empty());
  return gsl_stats_quantile_from_sorted_data(sorted.data(), 1, sorted.size(), p);
}

}  // namespace splash::compare
