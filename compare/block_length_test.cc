#include "compare/block_length.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace splash::compare {
namespace {

std::vector<double> Ar1(double phi, int n, uint64_t seed) {
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, seed);
  std::vector<double> x(n);
  double v = gsl_ran_ugaussian(r) / std::sqrt(1 - phi * phi);
  for (int i = 0; i < n; ++i) {
    v = phi * v + gsl_ran_ugaussian(r);
    x[i] = v;
  }
  gsl_rng_free(r);
  return x;
}

// For AR(1), R(k) = R(0) phi^|k|, so G/g(0) = 2 phi / (1 - phi^2) and
// b_CB = (3/2)^(1/3) (G/g(0))^(2/3) n^(1/3).
double Ar1Theory(double phi, int n) {
  return std::cbrt(1.5) * std::pow(2 * phi / (1 - phi * phi), 2.0 / 3.0) * std::cbrt(n);
}

TEST(BlockLengthTest, MatchesAr1TheoryOnAverage) {
  for (double phi : {0.5, 0.8}) {
    const int n = 20000;
    double mean = 0;
    const int reps = 10;
    for (int k = 0; k < reps; ++k) mean += PolitisWhiteBlockLength(Ar1(phi, n, 100 + k)).circular;
    mean /= reps;
    EXPECT_NEAR(mean / Ar1Theory(phi, n), 1.0, 0.25) << "phi = " << phi;
  }
}

TEST(BlockLengthTest, WhiteNoiseGivesShortBlocks) {
  EXPECT_LE(PolitisWhiteBlockLength(Ar1(0.0, 5000, 3)).circular, 4.0);
}

TEST(BlockLengthTest, DegenerateSeries) {
  std::vector<double> constant(100, 2.0);
  EXPECT_EQ(PolitisWhiteBlockLength(constant).circular, 1.0);
  std::vector<double> tiny = {1, 2, 3};
  EXPECT_EQ(PolitisWhiteBlockLength(tiny).circular, 1.0);
}

TEST(BlockLengthTest, CappedAtBMax) {
  auto x = Ar1(0.999, 400, 5);
  EXPECT_LE(PolitisWhiteBlockLength(x).circular, std::ceil(std::min(3 * 20.0, 400 / 3.0)));
}

}  // namespace
}  // namespace splash::compare
