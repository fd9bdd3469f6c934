#include "sim/drag.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::sim {
namespace {

constexpr double kSettlingTol = 0.01;  // relative (docs/model.md Appendix B.1)

TEST(DragTest, SettlingVelocityAtRe10IsIndependentOfS) {
  // docs/model.md 4.2: v_s = 0.345 U at Re = 10 for C_inf = 0.5, whatever s.
  for (double s : {2.0, 2.65, 2000.0}) {
    FlowParameters flow{s, 10, 0.01};
    auto v = SettlingVelocity(1.0, flow, DragOptions{});
    ASSERT_TRUE(v) << v.error().message;
    EXPECT_NEAR(*v / 0.345, 1.0, kSettlingTol) << "s = " << s;
  }
}

TEST(DragTest, SettlingVelocityForOtherDragConstants) {
  FlowParameters flow{2000, 10, 0.01};
  EXPECT_NEAR(*SettlingVelocity(1.0, flow, DragOptions{0.4, 24}) / 0.359, 1.0, kSettlingTol);
  EXPECT_NEAR(*SettlingVelocity(1.0, flow, DragOptions{1.0, 24}) / 0.303, 1.0, kSettlingTol);
}

TEST(DragTest, StokesAndNewtonLimits) {
  DragOptions o;
  const double rho_f = 0.5, nu = 0.1, d = 1.0;
  // Stokes: F -> 3 pi rho_f nu d u for u -> 0.
  const double u_small = 1e-9;
  EXPECT_NEAR(DragMagnitude(u_small, d, rho_f, nu, o) / (3 * M_PI * rho_f * nu * d * u_small), 1.0,
              1e-3);
  // Newton: F -> (pi/8) rho_f d^2 C_inf u^2 for u -> infinity.
  const double u_big = 1e9;
  EXPECT_NEAR(
      DragMagnitude(u_big, d, rho_f, nu, o) / (M_PI / 8 * rho_f * d * d * 0.5 * u_big * u_big), 1.0,
      1e-3);
}

// The natural-grain law's settling velocity is Ferguson & Church's closed form
// w = R g D^2 / (C1 nu + sqrt(0.75 C2 R g D^3)), with R g = g~ / rho_f in the DEM's units.
TEST(DragTest, NaturalLawSettlesAtFergusonAndChurchsVelocity) {
  DragOptions o;
  o.law = DragLaw::kNatural;
  for (double s : {2.0, 2000.0}) {
    for (double re : {1.0, 10.0, 100.0}) {
      FlowParameters flow{s, re, 0.01};
      for (double d : {0.8, 1.0, 1.2}) {
        const double rg = flow.g_reduced() / flow.rho_f();
        const double w = rg * d * d / (o.c1 * flow.nu() + std::sqrt(0.75 * o.c2 * rg * d * d * d));
        auto v = SettlingVelocity(d, flow, o);
        ASSERT_TRUE(v) << v.error().message;
        EXPECT_NEAR(*v / w, 1.0, 1e-9) << "s " << s << " Re " << re << " d " << d;
      }
    }
  }
  // In the Newton regime natural grains settle slower than the sphere law's (C2 = 1 > C_inf =
  // 0.5); at Re = 10 faster (F&C's C_d is below (sqrt(0.5) + sqrt(24/Re_r))^2 at Re_r ~ 3).
  const FlowParameters newton{2000, 1000, 0.01}, viscous{2000, 10, 0.01};
  EXPECT_LT(*SettlingVelocity(1.0, newton, o), *SettlingVelocity(1.0, newton, DragOptions{}));
  EXPECT_GT(*SettlingVelocity(1.0, viscous, o), *SettlingVelocity(1.0, viscous, DragOptions{}));
}

TEST(DragTest, NaturalLawLimitsAndCoefficientForm) {
  DragOptions o;
  o.law = DragLaw::kNatural;
  const double rho_f = 0.5, nu = 0.1, d = 1.0;
  EXPECT_EQ(o.StokesA(), 24.0);
  const double u_small = 1e-9, u_big = 1e9;
  EXPECT_NEAR(DragMagnitude(u_small, d, rho_f, nu, o) / (3 * M_PI * rho_f * nu * d * u_small), 1.0,
              1e-3);
  EXPECT_NEAR(
      DragMagnitude(u_big, d, rho_f, nu, o) / (M_PI / 8 * rho_f * d * d * o.c2 * u_big * u_big),
      1.0, 1e-3);
  const DragCoefficients k = DragCoefficients::For(d, rho_f, nu, o);
  for (double u = 1e-9; u < 1e6; u *= 3.7) {
    const double re = u * d / nu;
    const double cd =
        std::pow(0.5 * std::sqrt(o.c2) + std::sqrt(o.c2 / 4 + 4 * o.c1 / (3 * re)), 2);
    const Vec2 f = k.Force({0.6 * u, -0.8 * u});
    EXPECT_NEAR(std::hypot(f.x, f.z) / (M_PI / 8 * rho_f * d * d * cd * u * u), 1.0, 1e-12) << u;
  }
  EXPECT_EQ(k.Force({0, 0}).x, 0);
}

TEST(DragTest, ForceIsAlongRelativeVelocity) {
  DragOptions o;
  Vec2 f = DragForce({3.0, -4.0}, 1.0, 0.5, 0.1, o);
  EXPECT_NEAR(f.x / f.z, -0.75, 1e-14);
  EXPECT_GT(f.x, 0);
  EXPECT_NEAR(std::hypot(f.x, f.z), DragMagnitude(5.0, 1.0, 0.5, 0.1, o), 1e-12);
  Vec2 zero = DragForce({0, 0}, 1.0, 0.5, 0.1, o);
  EXPECT_EQ(zero.x, 0);
}

TEST(DragTest, CoefficientFormIsTheLawToRounding) {
  // DragCoefficients (the DEM's form) against the magnitude of core/drag_law.h, from the Stokes
  // to the Newton regime, and exactly zero at rest.
  DragOptions o;
  o.c_inf = 0.7;
  o.a = 20;
  for (const double d : {0.8, 1.0, 1.2}) {
    const DragCoefficients k = DragCoefficients::For(d, 0.5, 0.1, o);
    for (double u = 1e-9; u < 1e6; u *= 3.7) {
      const Vec2 f = k.Force({0.6 * u, -0.8 * u});
      EXPECT_NEAR(std::hypot(f.x, f.z) / DragMagnitude(u, d, 0.5, 0.1, o), 1.0, 1e-13) << u;
      EXPECT_NEAR(f.x / f.z, -0.75, 1e-14);
    }
    const Vec2 zero = k.Force({0, 0});
    EXPECT_EQ(zero.x, 0);
    EXPECT_EQ(zero.z, 0);
  }
}

TEST(DragTest, ImpossibleParametersAreRejected) {
  auto v = SettlingVelocity(1.0, FlowParameters{1.0, 10, 0.01}, DragOptions{});
  ASSERT_FALSE(v);
  EXPECT_NE(v.error().message.find("s must be > 1"), std::string::npos);
  EXPECT_FALSE(SettlingVelocity(1.0, FlowParameters{2, 10, -1}, DragOptions{}));
}

}  // namespace
}  // namespace splash::sim
