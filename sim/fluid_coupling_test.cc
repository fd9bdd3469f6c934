#include "sim/fluid_coupling.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace splash::sim {
namespace {

TEST(FluidCouplingTest, SliceWeightsSumToOneAndMatchTheSphereVolume) {
  FluidOptions o;
  o.height = 50;
  FluidColumn col(o);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0, 1);
  for (int t = 0; t < 200; ++t) {
    const double r = 0.4 + 0.2 * u(rng);
    const double z = -1 + 10 * u(rng);  // some below the bottom of the column
    double sum = 0;
    for (const auto& [k, w] : SliceWeights(col.z(), z, r)) {
      EXPECT_GE(w, 0);
      sum += w;
    }
    EXPECT_NEAR(sum, 1.0, 1e-12) << "z = " << z;
  }
  // A sphere centred on a cell boundary puts half its volume on each side.
  FluidOptions even;
  even.height = 10;
  even.dz0 = 1;
  even.stretch = 1;
  even.dz_max = 1;
  FluidColumn c2(even);
  auto w = SliceWeights(c2.z(), 5.0, 0.5);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NEAR(w[0].second, 0.5, 1e-12);
  // A sphere inside one cell: everything there.
  auto w1 = SliceWeights(c2.z(), 5.5, 0.4);
  ASSERT_EQ(w1.size(), 1u);
  EXPECT_NEAR(w1[0].second, 1.0, 1e-12);
}

TEST(FluidCouplingTest, DragFeedbackConservesMomentum) {
  FluidOptions o;
  o.height = 30;
  FluidColumn col(o);
  std::vector<double> z = {0.3, 2.7, 5.05, 11.0}, r = {0.5, 0.45, 0.6, 0.5},
                      fx = {1e-3, 2e-3, -5e-4, 4e-3};
  const double lx = 20, w = 1;
  auto f = DragPerVolume(col, z, r, fx, lx, w);
  double total = 0;
  for (size_t k = 0; k < f.size(); ++k) total += f[k] * col.cell_height(k) * lx * w;
  EXPECT_NEAR(total, 1e-3 + 2e-3 - 5e-4 + 4e-3, 1e-15);
  auto phi = SolidFraction(col, z, r, lx, w);
  double vol = 0;
  for (size_t k = 0; k < phi.size(); ++k) vol += phi[k] * col.cell_height(k) * lx * w;
  double expect = 0;
  for (double ri : r) expect += 4.0 / 3.0 * M_PI * ri * ri * ri;
  EXPECT_NEAR(vol, expect, 1e-12);
}

}  // namespace
}  // namespace splash::sim
