#include "core/drag_law.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::core {
namespace {

// Stokes (3 pi rho_f nu d u) as Re_r -> 0 and Newton ((pi/8) rho_f d^2 C_inf u^2) as Re_r -> inf,
// for both laws (the natural law's C_inf is C2).
TEST(DragLaw, StokesAndNewtonLimits) {
  const double d = 2.0, rho_f = 0.5, nu = 0.1;
  for (DragLaw law : {DragLaw::kSphere, DragLaw::kNatural}) {
    DragConstants o;
    o.law = law;
    const double c_inf = law == DragLaw::kSphere ? o.c_inf : o.c2;
    const double u_small = 1e-9, u_big = 1e9;
    EXPECT_NEAR(
        DragForceMagnitude(u_small, d, rho_f, nu, o) / (3 * M_PI * rho_f * nu * d * u_small), 1.0,
        1e-3);
    EXPECT_NEAR(DragForceMagnitude(u_big, d, rho_f, nu, o) /
                    (M_PI / 8 * rho_f * d * d * c_inf * u_big * u_big),
                1.0, 1e-3);
    EXPECT_EQ(DragForceMagnitude(0, d, rho_f, nu, o), 0.0);
    EXPECT_EQ(DragForceMagnitude(-1, d, rho_f, nu, o), 0.0);
  }
}

// The two evaluations are the same law: |F_d| from DragCoefficients (|F_d|/|u_r| times |u_r|)
// equals DragForceMagnitude to rounding, from Re_r = 1e-6 to 1e6, for both laws and any C_inf, A.
TEST(DragLaw, BothEvaluationsAgree) {
  DragConstants sphere, natural, other;
  natural.law = DragLaw::kNatural;
  other.c_inf = 1.1;
  other.a = 31;
  for (const DragConstants& o : {sphere, natural, other}) {
    for (double d : {0.5, 1.0, 3.0}) {
      const DragCoefficients k = DragCoefficients::For(d, 0.5, 0.1, o);
      for (double re = 1e-6; re < 1e6; re *= 3.7) {
        const double u = re * 0.1 / d;
        EXPECT_NEAR(k.PerSpeed(u * u) * u / DragForceMagnitude(u, d, 0.5, 0.1, o), 1.0, 1e-13)
            << "Re_r " << re;
      }
    }
  }
  EXPECT_EQ(sphere.StokesA(), 24.0);
  EXPECT_EQ(natural.StokesA(), 24.0);
}

}  // namespace
}  // namespace splash::core
