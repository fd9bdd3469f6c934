#include "sim/fluid_column.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

namespace splash::sim {
namespace {

// model.md 3.3: particle-free profile in wall units: u+(5) = 4.95, u+(30) = 12.98,
// u+(100) = 16.48, log law B = 5.13 +- 0.05.
TEST(FluidColumnTest, CleanFluidReproducesTheSmoothWallLogLaw) {
  FlowParameters flow{2000, 10, 0.004};  // viscous length nu/u* = 1.58 d
  const double lv = flow.nu() / flow.u_star();
  FluidOptions o;
  o.height = 2000;
  o.dz0 = 0.01;
  o.stretch = 1.01;
  o.dz_max = 2.0;
  FluidColumn col(o);
  ASSERT_TRUE(col.SolveQuasiSteady(flow, {}));
  auto uplus = [&](double zplus) { return col.VelocityAt(zplus * lv) / flow.u_star(); };
  EXPECT_NEAR(uplus(5), 4.95, 0.02);
  EXPECT_NEAR(uplus(30), 12.98, 0.03);
  EXPECT_NEAR(uplus(100), 16.48, 0.04);
  for (double zplus : {300.0, 1000.0}) {
    const double b = uplus(zplus) - std::log(zplus) / 0.4;
    EXPECT_NEAR(b, 5.13, 0.05) << "z+ = " << zplus;
  }
  // Constant stress without particles.
  EXPECT_DOUBLE_EQ(col.tau_f().front(), flow.tau());
}

TEST(FluidColumnTest, ResultDoesNotDependOnTheMixingLengthSeed) {
  FlowParameters flow{2000, 10, 0.004};
  double prev = NAN;
  for (double seed : {1e-12, 1e-8, 1e-6}) {
    FluidOptions o;
    o.l_seed = seed;
    FluidColumn col(o);
    ASSERT_TRUE(col.SolveQuasiSteady(flow, {}));
    const double b = col.VelocityAt(500 * 1.58) / flow.u_star() - std::log(500.0) / 0.4;
    if (!std::isnan(prev)) {
      EXPECT_NEAR(b, prev, 0.01);
    }
    prev = b;
  }
}

TEST(FluidColumnTest, ParticleDragCarriesStressAndStopsTheFlowInTheBed) {
  // A "bed" of strong drag below z = 10: the fluid stress falls to ~0 there and u -> 0.
  FlowParameters flow{2, 10, 0.1};
  FluidOptions o;
  o.height = 100;
  FluidColumn col(o);
  std::vector<double> f(col.num_cells(), 0.0);
  double thickness = 0;
  for (size_t k = 0; k < col.num_cells(); ++k) {
    const double zm = 0.5 * (col.z()[k] + col.z()[k + 1]);
    if (zm > 8 && zm < 10) thickness += col.cell_height(k);
  }
  double carried = 0;
  for (size_t k = 0; k < col.num_cells(); ++k) {
    const double zm = 0.5 * (col.z()[k] + col.z()[k + 1]);
    if (zm > 8 && zm < 10) {
      f[k] = flow.tau() / thickness;  // the layer carries the whole stress
      carried += f[k] * col.cell_height(k);
    }
  }
  ASSERT_TRUE(col.SolveQuasiSteady(flow, f));
  // tau_f + tau_p = tau at every node (momentum balance across planes).
  double tau_p = 0;
  for (size_t k = col.num_cells(); k-- > 0;) {
    tau_p += f[k] * col.cell_height(k);
    EXPECT_NEAR(col.tau_f()[k] + tau_p, flow.tau(), 1e-15);
  }
  EXPECT_NEAR(carried, flow.tau(), 1e-12 * flow.tau());
  EXPECT_LT(std::fabs(col.VelocityAt(5.0)), 1e-2 * col.VelocityAt(50.0));
}

TEST(FluidColumnTest, TransientSolveRelaxesToTheQuasiSteadyProfile) {
  // The transient option's steady limit is the quasi-steady solution, with and without a drag
  // layer; the backward-Euler step is stable for time steps far above the viscous limit.
  FlowParameters flow{2, 10, 0.24};
  FluidOptions o;
  o.height = 60;
  for (bool with_bed : {false, true}) {
    FluidColumn steady(o), transient(o);
    std::vector<double> f(steady.num_cells(), 0.0);
    if (with_bed) {
      double thick = 0;
      for (size_t k = 0; k < f.size(); ++k) {
        if (steady.z()[k + 1] <= 5) thick += steady.cell_height(k);
      }
      for (size_t k = 0; k < f.size(); ++k) {
        if (steady.z()[k + 1] <= 5) f[k] = 0.9 * flow.tau() / thick;
      }
    }
    ASSERT_TRUE(steady.SolveQuasiSteady(flow, f));
    for (int it = 0; it < 3000; ++it) ASSERT_TRUE(transient.StepTransient(flow, f, 5.0));
    for (double z : {2.0, 6.0, 10.0, 30.0, 59.0}) {
      EXPECT_NEAR(transient.VelocityAt(z), steady.VelocityAt(z), 0.01 * steady.VelocityAt(59))
          << "z = " << z << " bed " << with_bed;
    }
    EXPECT_NEAR(transient.tau_f()[transient.num_cells() / 2],
                steady.tau_f()[steady.num_cells() / 2], 0.01 * flow.tau());
  }
}

// VelocityAt finds its cell from a bin table: it must give what a binary search over the nodes
// gives, bit for bit, at nodes, just beside them, between them and outside the column, on grids
// whose bins are narrower than, equal to and (with the 2^20 cap) wider than the smallest cell.
TEST(FluidColumnTest, VelocityAtEqualsBinarySearchInterpolation) {
  FlowParameters flow{2000, 10, 0.008};
  for (const auto& [dz0, height] : {std::pair{0.05, 2000.0}, {0.3, 37.7}, {1e-4, 300.0}}) {
    FluidOptions o;
    o.height = height;
    o.dz0 = dz0;
    o.z_bottom = 0.5;
    FluidColumn col(o);
    ASSERT_TRUE(col.SolveQuasiSteady(flow, {}));
    const std::vector<double>& z = col.z();
    const std::vector<double>& u = col.u();
    auto reference = [&](double q) {
      if (q <= z.front()) return 0.0;
      if (q >= z.back()) return u.back();
      const size_t k = static_cast<size_t>(std::upper_bound(z.begin(), z.end(), q) - z.begin()) - 1;
      const double t = (q - z[k]) / (z[k + 1] - z[k]);
      return u[k] + t * (u[k + 1] - u[k]);
    };
    std::vector<double> qs = {-1.0, z.front(), z.back(), z.back() + 1, 1e9};
    for (size_t k = 0; k < z.size(); ++k) {
      qs.push_back(z[k]);
      qs.push_back(std::nextafter(z[k], -1e300));
      qs.push_back(std::nextafter(z[k], 1e300));
      if (k + 1 < z.size()) qs.push_back(0.5 * (z[k] + z[k + 1]));
    }
    for (int i = 0; i <= 100000; ++i) qs.push_back(z.front() + (z.back() - z.front()) * i / 1e5);
    for (const double q : qs) ASSERT_EQ(col.VelocityAt(q), reference(q)) << "z = " << q;
    EXPECT_GT(u.back(), 1.0);  // a real profile
  }
}

TEST(FluidColumnTest, GridIsStretchedAndCoversTheColumn) {
  FluidOptions o;
  o.height = 100;
  FluidColumn col(o);
  EXPECT_DOUBLE_EQ(col.z().back(), 100.0);
  EXPECT_NEAR(col.cell_height(0), 0.05, 1e-12);
  EXPECT_GT(col.cell_height(col.num_cells() - 2), col.cell_height(0));
  FluidOptions bad;
  bad.dz0 = 0;
  EXPECT_FALSE(bad.Validate());
}

}  // namespace
}  // namespace splash::sim

namespace splash::sim {
namespace {

TEST(FluidColumnTest, ImplicitDragSolveHasTheMarchingSolutionAsItsFixedPoint) {
  // With f(u) = f + beta (u - u_now), the profile of the marching quasi-steady solve for drag f
  // is a fixed point of the steady implicit solve, and the iteration converges to it from a
  // perturbed start (slowly inside the bed, where the eddy viscosity lags: one Picard step per
  // fluid update, thousands of updates per spin-up).
  FlowParameters flow{2000, 10, 0.008};
  FluidOptions o;
  o.height = 200;
  FluidColumn marching(o);
  std::vector<double> f(marching.num_cells(), 0.0), beta(f.size(), 0.0);
  double thick = 0;
  for (size_t k = 0; k < f.size(); ++k) {
    if (marching.z()[k + 1] <= 8) thick += marching.cell_height(k);
  }
  for (size_t k = 0; k < f.size(); ++k) {
    if (marching.z()[k + 1] <= 8) {
      f[k] = 0.95 * flow.tau() / thick;
      beta[k] = 0.01;  // a dense bed's drag sensitivity at s = 2000
    }
  }
  ASSERT_TRUE(marching.SolveQuasiSteady(flow, f));
  auto iterate = [&](FluidColumn& col, int n) {
    for (int it = 0; it < n; ++it) {
      std::vector<double> src(f.size());
      for (size_t k = 0; k < f.size(); ++k) {
        src[k] = beta[k] * 0.5 * (col.u()[k] + col.u()[k + 1]) - f[k];
      }
      ASSERT_TRUE(col.SolveImplicitDrag(flow, beta, src, 0.0));
    }
  };
  const double u_top = marching.VelocityAt(199);
  FluidColumn fixed = marching;
  iterate(fixed, 200);
  FluidColumn perturbed(o);
  std::vector<double> f_start = f;
  for (double& x : f_start) x *= 0.8;
  ASSERT_TRUE(perturbed.SolveQuasiSteady(flow, f_start));
  const double err0 = std::fabs(perturbed.VelocityAt(8.5) - marching.VelocityAt(8.5));
  iterate(perturbed, 30000);
  for (double z : {4.0, 8.5, 20.0, 100.0, 199.0}) {
    EXPECT_NEAR(fixed.VelocityAt(z), marching.VelocityAt(z), 2e-3 * u_top) << "z = " << z;
    EXPECT_NEAR(perturbed.VelocityAt(z), marching.VelocityAt(z), 0.01 * u_top) << "z = " << z;
  }
  EXPECT_LT(std::fabs(perturbed.VelocityAt(8.5) - marching.VelocityAt(8.5)), 0.2 * err0);
  for (size_t k = 0; k < f.size(); k += 50) {
    EXPECT_NEAR(fixed.tau_f()[k], marching.tau_f()[k], 1e-3 * flow.tau()) << k;
  }
}

}  // namespace
}  // namespace splash::sim
