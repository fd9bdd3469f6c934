#include "sim/dem_system.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "sim/units.h"

namespace splash::sim {
namespace {

DemOptions Options(double g_reduced, double length_x = 20) {
  DemOptions o;
  o.length_x = length_x;
  o.g_reduced = g_reduced;
  o.contact = ContactOptions::Cited(1.0 / 1999.0);  // s = 2000 constants
  return o;
}

TEST(DemSystemTest, FreeFallIsExact) {
  // Velocity Verlet integrates a constant force exactly.
  auto s = DemSystem::Create({{5.0, 100.0, 0.3, 1.0, 0.0, 1.0, false}}, Options(0.5));
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_TRUE(s->Run(1000));
  const double t = s->time();
  const Particle& p = s->particles()[0];
  EXPECT_NEAR(p.z, 100.0 + 1.0 * t - 0.25 * t * t, 1e-9 * 100);
  EXPECT_NEAR(p.vz, 1.0 - 0.5 * t, 1e-12 * (1 + 0.5 * t));
  EXPECT_NEAR(p.x, std::fmod(5.0 + 0.3 * t, 20.0), 1e-9);
}

double HeadOnRestitution(double x1, double x2, double v, double length_x) {
  DemOptions o = Options(0.0, length_x);
  auto s = DemSystem::Create({{x1, 0, v, 0, 0, 1.0, false}, {x2, 0, -v, 0, 0, 1.0, false}}, o);
  EXPECT_TRUE(s) << s.error().message;
  const double p0 = s->particles()[0].vx + s->particles()[1].vx;
  EXPECT_TRUE(s->Run(static_cast<long>(20 / s->dt())));
  const auto& q = s->particles();
  EXPECT_NEAR(q[0].vx + q[1].vx, p0, 1e-14);  // momentum, equal masses
  return -(q[0].vx - q[1].vx) / (2 * v);
}

TEST(DemSystemTest, BinaryCollisionRestitutionThroughTheEngine) {
  // model.md 2.3, clamped law, mean-mean pair: e = 0.866.
  EXPECT_NEAR(HeadOnRestitution(8.0, 10.0, 0.2, 20) / 0.866, 1.0, 0.01);
}

TEST(DemSystemTest, CollisionAcrossThePeriodicBoundary) {
  // Particles at x = L - 0.8 (moving +x) and x = 0.8 (moving -x) meet across x = 0.
  EXPECT_NEAR(HeadOnRestitution(19.2, 0.8, 0.2, 20) / 0.866, 1.0, 0.01);
}

TEST(DemSystemTest, GasConservesMomentumExactly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Particle> ps;
  for (int i = 0; i < 10; ++i) {
    for (int k = 0; k < 8; ++k) {
      Particle p;
      p.x = 2.0 * i + 0.2 * u(rng);
      p.z = 2.0 * k + 0.2 * u(rng);
      p.vx = u(rng) - 0.5;
      p.vz = u(rng) - 0.5;
      p.d = 0.8 + 0.4 * u(rng);
      ps.push_back(p);
    }
  }
  auto s = DemSystem::Create(ps, Options(0.0));
  ASSERT_TRUE(s) << s.error().message;
  auto momentum = [&] {
    double px = 0, pz = 0;
    for (const Particle& p : s->particles()) {
      px += SphereMass(p.d) * p.vx;
      pz += SphereMass(p.d) * p.vz;
    }
    return std::pair{px, pz};
  };
  const auto [px0, pz0] = momentum();
  long contacts = 0;
  s->set_contact_observer([&](const ContactEvent&) { ++contacts; });
  const double e0 = s->KineticEnergy();
  ASSERT_TRUE(s->Run(4000));
  const auto [px1, pz1] = momentum();
  EXPECT_GT(contacts, 0);
  EXPECT_NEAR(px1, px0, 1e-12);
  EXPECT_NEAR(pz1, pz0, 1e-12);
  EXPECT_LT(s->KineticEnergy(), e0);  // inelastic
}

TEST(DemSystemTest, GrainSettlesOnTheGluedRow) {
  std::vector<Particle> ps;
  for (int i = 0; i < 10; ++i) ps.push_back({i + 0.5, 0.0, 0, 0, 0, 1.0, true});
  ps.push_back({3.7, 3.0, 0.0, 0.0, 0.0, 1.0, false});
  auto s = DemSystem::Create(ps, Options(1.0 / 2000, 10));
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_TRUE(s->Run(static_cast<long>(4000 / s->dt())));
  const Particle& p = s->particles().back();
  EXPECT_LT(std::hypot(p.vx, p.vz), 1e-4);
  // Resting in a hollow between two glued spheres (hollows at integer x): z = sqrt(3)/2 less the
  // static overlap.
  EXPECT_NEAR(p.x, std::round(p.x), 0.05);
  EXPECT_NEAR(p.z, std::sqrt(3.0) / 2, 0.01);
  for (size_t i = 0; i < 10; ++i) EXPECT_EQ(s->particles()[i].z, 0.0);  // glued stay put
}

TEST(DemSystemTest, ImpossibleParametersNameTheField) {
  DemOptions o = Options(0.5);
  o.dt = 10.0;
  auto s = DemSystem::Create({{1, 1, 0, 0, 0, 1, false}}, o);
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("time.dt"), std::string::npos);
  EXPECT_EQ(core::ExitCodeFor(s.error()), 2);
  auto small = DemSystem::Create({{1, 1, 0, 0, 0, 1, false}}, Options(0.5, 2.0));
  ASSERT_FALSE(small);
  EXPECT_NE(small.error().message.find("domain.length_x"), std::string::npos);
}

TEST(DemSystemTest, ImpossibleOverlapStopsTheRunNamingTheParticles) {
  auto s = DemSystem::Create({{5.0, 0, 0, 0, 0, 1.0, false}, {5.2, 0, 0, 0, 0, 1.0, false}},
                             Options(0.0));
  ASSERT_FALSE(s);
  EXPECT_NE(s.error().message.find("particles 0 at"), std::string::npos) << s.error().message;
}

}  // namespace
}  // namespace splash::sim
