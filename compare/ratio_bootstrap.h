// Cluster bootstrap of a ratio of sums R = sum_c Y_c / sum_c X_c, working on per-cluster totals
// only, so one resample costs O(number of clusters) whatever the number of samples.
//
// For each resample the clusters are drawn with replacement (G draws out of G) and both R* and
// its clustered delta-method standard error se* are computed from the resampled sums of X, Y,
// X^2, XY, Y^2 (docs/statistics.md steps 3 and 5). Random numbers: GSL's taus2 (L'Ecuyer 1996,
// maximally equidistributed, and cheaper than MT19937; indices by Lemire's exact multiply-shift
// method), one generator per chunk of 64 resamples seeded from (seed, stream, chunk), so the result
// is bit-identical for any number of OpenMP threads. Thread-safe (no shared state).
#pragma once

#include <cstdint>
#include <span>
#include <vector>

namespace splash::compare {

struct ClusterTotal {
  double x = 0;  // sum of w v_z^2 over the cluster's samples
  double y = 0;  // sum of w v_z^3
};

// Delta-method SE of R = sum Y / sum X: sqrt(G/(G-1) sum (Y_c - R X_c)^2) / |sum X|.
// Returns NaN for fewer than 2 clusters or a zero denominator.
double DeltaSe(std::span<const ClusterTotal> clusters);

struct BootstrapDraws {
  std::vector<double> ratio;  // R*_b, b = 0..B-1
  std::vector<double> se;     // se*_b
};

// B resamples of `clusters`. `stream` separates the random streams of different methods.
BootstrapDraws ResampleRatio(std::span<const ClusterTotal> clusters, int resamples, uint64_t seed,
                             uint64_t stream, int threads);

// Type-7 quantile (linear interpolation; GSL gsl_stats_quantile_from_sorted_data) of sorted data.
double QuantileSorted(std::span<const double> sorted, double p);

// SplitMix64 finaliser, used to derive independent seeds.
uint64_t MixSeed(uint64_t a, uint64_t b, uint64_t c);

}  // namespace splash::compare
