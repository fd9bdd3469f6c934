#include "sim/bed_surface.h"

#include <gtest/gtest.h>

namespace splash::sim {
namespace {

constexpr double kGlueTop = 0.5;

// Cells of 0.5 d from 0 to 20 d; phi = phi_b below 10 d, falling linearly to 0 at 12 d: the
// surface phi = phi_b / 2 is at exactly 11 d.
struct Profile {
  std::vector<double> z, phi;
};
Profile Ramp(double phi_b) {
  Profile p;
  for (int k = 0; k < 40; ++k) {
    const double z = 0.25 + 0.5 * k;
    p.z.push_back(z);
    p.phi.push_back(z < 10 ? phi_b : z < 12 ? phi_b * (12 - z) / 2 : 0);
  }
  return p;
}

// The ramp's surface: z0 = 11 d, phi_b = 0.6 (to rounding).
void ExpectRampSurface(const Profile& p) {
  auto s = FindBedSurface(p.z, p.phi, kGlueTop);
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_NEAR(s->z0, 11, 1e-12);
  EXPECT_NEAR(s->phi_b, 0.6, 1e-15);
}

TEST(BedSurfaceTest, HalfTheBedValueOnALinearRamp) { ExpectRampSurface(Ramp(0.6)); }

// A dense layer over the glued row raises the first guess (from the maximum) above phi_b; the
// window 2 d above the glued row to 2 d below the surface leaves it out.
TEST(BedSurfaceTest, TheWindowLeavesADenseLayerAtTheGluedRowOut) {
  Profile p = Ramp(0.6);
  p.phi[1] = 0.9;  // z = 0.75
  ExpectRampSurface(p);
}

// The highest crossing counts: a second, lower dip in the bed does not move the surface.
TEST(BedSurfaceTest, TheHighestCrossingIsTheSurface) {
  Profile p = Ramp(0.6);
  p.phi[12] = 0.1;  // z = 6.25
  auto s = FindBedSurface(p.z, p.phi, kGlueTop);
  ASSERT_TRUE(s);
  EXPECT_GT(s->z0, 10.5);
  EXPECT_LT(s->z0, 11.5);
}

TEST(BedSurfaceTest, NoBedIsAnError) {
  const Profile p = Ramp(0.6);
  const std::vector<double> empty(p.z.size(), 0.0);
  auto s = FindBedSurface(p.z, empty, kGlueTop);
  ASSERT_FALSE(s);
  EXPECT_EQ(s.error().code, core::ErrorCode::kData);
  EXPECT_FALSE(FindBedSurface({0, 1}, {0.5, 0}, kGlueTop)) << "too few cells";
  EXPECT_FALSE(FindBedSurface(p.z, {0.5, 0.5, 0}, kGlueTop)) << "sizes differ";
}

}  // namespace
}  // namespace splash::sim
