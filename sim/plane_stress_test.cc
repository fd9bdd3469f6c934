#include "sim/plane_stress.h"

#include <gtest/gtest.h>

#include "sim/units.h"

namespace splash::sim {
namespace {

constexpr double kArea = 4;  // L_x W of the planes
constexpr double kG = 0.5;   // g~

// Planes at 0.5, 1.0, ..., 3.0 (d).
PlaneStress SixPlanes() { return PlaneStress(0.5, 0.5, 6, kArea); }

// A system of the given grains (no step taken: no drag, the options' dt).
DemSystem System(std::vector<Particle> p) {
  DemOptions o;
  o.length_x = 20;
  o.g_reduced = kG;
  o.contact = ContactOptions::Cited(1.0);
  auto sys = DemSystem::Create(std::move(p), o);
  EXPECT_TRUE(sys) << sys.error().message;
  return std::move(*sys);
}

std::vector<double> Heights(const DemSystem& sys) {
  std::vector<double> z;
  for (const Particle& q : sys.particles()) z.push_back(q.z);
  return z;
}

TEST(PlaneStressTest, ContactCountsAtThePlanesBetweenTheCentres) {
  const std::vector<Particle> p = {{5, 3.0, 0, 0, 0, 1, false}, {5, 1.0, 0, 0, 0, 1, false}};
  const DemSystem sys = System(p);
  PlaneStress ps = SixPlanes();
  ps.AddContact(0, 1, {2, -4}, sys.particles());  // force on the upper grain
  ps.AddStep(sys, Heights(sys), kG, true);
  const std::vector<double> cx = ps.contact(0), cz = ps.contact(1);
  // Planes strictly between z = 1 and z = 3: 1.5, 2, 2.5; force on the upper grain / area.
  const std::vector<double> want_x = {0, 0, 0.5, 0.5, 0.5, 0}, want_z = {0, 0, -1, -1, -1, 0};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(cx[k], want_x[k]) << "plane " << k;
    EXPECT_EQ(cz[k], want_z[k]) << "plane " << k;
  }
  // The same contact seen from the lower grain (force on it the opposite) adds the same.
  PlaneStress swapped = SixPlanes();
  swapped.AddContact(1, 0, {-2, 4}, sys.particles());
  swapped.AddStep(sys, Heights(sys), kG, true);
  EXPECT_EQ(swapped.contact(0), cx);
  EXPECT_EQ(swapped.contact(1), cz);
}

TEST(PlaneStressTest, ContactsWithAGluedGrainAreLeftOut) {
  const DemSystem sys = System({{5, 3.0, 0, 0, 0, 1, false}, {5, 1.0, 0, 0, 0, 1, true}});
  PlaneStress ps = SixPlanes();
  ps.AddContact(0, 1, {2, -4}, sys.particles());
  ps.AddStep(sys, Heights(sys), kG, true);
  for (double v : ps.contact(0)) EXPECT_EQ(v, 0);
}

// Threads that own disjoint plane ranges add up to the one-thread sums.
TEST(PlaneStressTest, OwnedRangesAddUpToTheWhole) {
  const DemSystem sys = System({{5, 3.0, 0, 0, 0, 1, false}, {5, 0.7, 0, 0, 0, 1, false}});
  PlaneStress whole = SixPlanes(), split = SixPlanes();
  whole.AddContact(0, 1, {1.5, 3}, sys.particles());
  split.AddContact(0, 1, {1.5, 3}, sys.particles(), 0, 3);
  split.AddContact(0, 1, {1.5, 3}, sys.particles(), 3, 6);
  EXPECT_EQ(split.Serialise(), whole.Serialise());
  EXPECT_EQ(split.PlaneAtOrAbove(1.2), 2);  // first plane at or above 1.2: 1.5
  EXPECT_EQ(split.PlaneAtOrAbove(1.5), 2);
}

// A grain crossing planes upward carries m v across each; the time average divides by the
// summed time steps.
TEST(PlaneStressTest, KineticPartCountsCentreCrossings) {
  const DemSystem sys = System({{5, 1.7, 3, 2, 0, 1, false}});
  PlaneStress ps = SixPlanes();
  ps.AddStep(sys, {0.9}, kG, false);  // from 0.9 to 1.7: crosses 1.0 and 1.5
  const double m = SphereMass(1);
  const std::vector<double> kx = ps.kinetic(0), kz = ps.kinetic(1);
  for (int k = 0; k < 6; ++k) {
    const bool crossed = k == 1 || k == 2;
    EXPECT_DOUBLE_EQ(kx[k], crossed ? m * 3 / (kArea * sys.dt()) : 0) << "plane " << k;
    EXPECT_DOUBLE_EQ(kz[k], crossed ? m * 2 / (kArea * sys.dt()) : 0) << "plane " << k;
  }
  // Downward: the opposite sign.
  PlaneStress down = SixPlanes();
  down.AddStep(sys, {2.2}, kG, false);  // from 2.2 to 1.7: crosses 2.0
  EXPECT_DOUBLE_EQ(down.kinetic(0)[3], -m * 3 / (kArea * sys.dt()));
}

// At rest, the external force above a plane is the weight of the grains above it: the T1
// identity P_zz = -external_z of a static column with P_zz its weight per area.
TEST(PlaneStressTest, ExternalForceIsTheWeightAbove) {
  const DemSystem sys = System({{5, 2.2, 0, 0, 0, 1, false}, {8, 1.2, 0, 0, 0, 0.8, false}});
  PlaneStress ps = SixPlanes();
  ps.AddStep(sys, Heights(sys), kG, true);
  ps.AddStep(sys, Heights(sys), kG, true);  // averages over steps
  const double w1 = SphereMass(1) * kG, w2 = SphereMass(0.8) * kG;
  const std::vector<double> ez = ps.external(1);
  const std::vector<double> want = {-(w1 + w2), -(w1 + w2), -w1, -w1, 0, 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(ez[k], want[k] / kArea, 1e-15) << "plane " << k;
  for (double v : ps.external(0)) EXPECT_EQ(v, 0);
  EXPECT_EQ(ps.steps(), 2);
}

TEST(PlaneStressTest, FluidStressIsAveragedOverSamples) {
  PlaneStress ps = SixPlanes();
  ps.AddFluidStress({1, 2, 3, 4, 5, 6});
  ps.AddFluidStress({3, 2, 1, 0, -1, -2});
  EXPECT_EQ(ps.tau_f(), (std::vector<double>{2, 2, 2, 2, 2, 2}));
  EXPECT_EQ(ps.heights(), (std::vector<double>{0.5, 1, 1.5, 2, 2.5, 3}));
}

TEST(PlaneStressTest, SerialiseRoundTripsAndRejectsAWrongLength) {
  const DemSystem sys = System({{5, 3.0, 1, -1, 0, 1, false}, {5, 1.0, 0, 0, 0, 1, false}});
  PlaneStress ps = SixPlanes();
  ps.AddContact(0, 1, {2, -4}, sys.particles());
  ps.AddStep(sys, {2.4, 1.0}, kG, true);
  ps.AddFluidStress({1, 2, 3, 4, 5, 6});
  PlaneStress back;
  ASSERT_TRUE(back.Deserialise(ps.Serialise()));
  EXPECT_EQ(back.Serialise(), ps.Serialise());
  EXPECT_EQ(back.P(0), ps.P(0));
  std::vector<double> v = ps.Serialise();
  v.pop_back();
  EXPECT_FALSE(back.Deserialise(v));
  EXPECT_FALSE(back.Deserialise({1, 2, 3}));
}

}  // namespace
}  // namespace splash::sim
