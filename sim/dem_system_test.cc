#include "sim/dem_system.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "sim/fluid_column.h"
#include "sim/fluid_coupling.h"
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
  s->set_record_contacts(true);
  const double e0 = s->KineticEnergy();
  for (int step = 0; step < 4000; ++step) {
    ASSERT_TRUE(s->Step());
    for (const double overlap : s->contact_slots().overlap) contacts += overlap > 0;
  }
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

namespace splash::sim {
namespace {

// model.md Appendix B.4: a bed under a sub-threshold flow (s = 2, Theta = Theta_t / 2) stays at
// rest, the fluid stops inside it, and fluid plus particle stress equals the imposed stress.
// The fluid is solved quasi-steadily every 10 steps from the short-time-averaged drag
// (an exponential average over ~50 updates, model.md 3.5), which keeps the stiff in-bed drag
// from driving the fixed point unstable.
// 16 glued spheres and four loose layers of 13 grains (0.8-1.2 d) over them, L_x = 16 d.
std::vector<Particle> LooseBed(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Particle> ps;
  for (int i = 0; i < 16; ++i) ps.push_back({i + 0.5, 0.0, 0, 0, 0, 1.0, true});
  for (int layer = 0; layer < 4; ++layer) {
    for (int i = 0; i < 13; ++i) {
      ps.push_back({(i + 0.5) * 16.0 / 13 + 0.1 * u(rng), 1.2 + 1.25 * layer, 0, 0, 0,
                    0.8 + 0.4 * u(rng), false});
    }
  }
  return ps;
}

TEST(DemSystemTest, BedUnderASubThresholdFlowStaysAtRest) {
  const FlowParameters flow{2.0, 10.0, 0.06};
  DemOptions o;
  o.length_x = 16;
  o.g_reduced = flow.g_reduced();
  o.contact = ContactOptions::Cited(flow.g());
  o.rho_f = flow.rho_f();
  o.nu = flow.nu();
  const std::vector<Particle> ps = LooseBed(5);
  auto s = DemSystem::Create(ps, o);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_TRUE(s->Run(static_cast<long>(40 / s->dt())));  // settle without flow
  double top = 0;
  for (const Particle& p : s->particles()) top = std::max(top, p.z + 0.5 * p.d);
  FluidOptions fo;
  fo.height = 60;
  FluidColumn column(fo);
  // Start from a fluid at rest inside the bed: all the stress carried below the bed top.
  std::vector<double> f_avg(column.num_cells(), 0.0);
  {
    double thick = 0;
    for (size_t k = 0; k < column.num_cells(); ++k) {
      if (column.z()[k + 1] <= top) thick += column.cell_height(k);
    }
    for (size_t k = 0; k < column.num_cells(); ++k) {
      if (column.z()[k + 1] <= top) f_avg[k] = flow.tau() / thick;
    }
  }
  ASSERT_TRUE(column.SolveQuasiSteady(flow, f_avg));
  auto fluid_u = [&](double z) { return column.VelocityAt(z); };
  DemOptions with_drag = o;
  with_drag.drag = true;
  auto coupled = DemSystem::Create(s->particles(), with_drag);
  ASSERT_TRUE(coupled) << coupled.error().message;
  std::vector<double> zs, rs, fx;
  const double alpha = 0.02;
  for (long step = 0; step < static_cast<long>(40 / coupled->dt()); ++step) {
    auto st = coupled->Step(fluid_u);
    ASSERT_TRUE(st) << st.error().message;
    if (step % 10 == 0) {
      zs.clear();
      rs.clear();
      fx.clear();
      for (size_t i = 0; i < coupled->particles().size(); ++i) {
        const Particle& p = coupled->particles()[i];
        if (p.fixed) continue;
        zs.push_back(p.z);
        rs.push_back(0.5 * p.d);
        fx.push_back(coupled->drag_force(i).x);
      }
      const auto f = DragPerVolume(column, zs, rs, fx, o.length_x, 1.0);
      for (size_t k = 0; k < f.size(); ++k) f_avg[k] += alpha * (f[k] - f_avg[k]);
      ASSERT_TRUE(column.SolveQuasiSteady(flow, f_avg));
    }
  }
  double vmax = 0;
  for (const Particle& p : coupled->particles()) vmax = std::max(vmax, std::hypot(p.vx, p.vz));
  std::printf("bed top %.2f d, vmax %.3g U, u(top-2) %.3g, u(top+10) %.3g U\n", top, vmax,
              column.VelocityAt(top - 2.0), column.VelocityAt(top + 10.0));
  EXPECT_LT(vmax, 0.02) << "the bed moved under a sub-threshold flow";
  EXPECT_LT(std::fabs(column.VelocityAt(top - 2.0)), 0.01 * column.VelocityAt(top + 10.0));
  EXPECT_GT(column.VelocityAt(top + 10.0), 1.0);
  // Fluid plus particle shear stress equals the imposed stress at every node.
  double tau_p = 0;
  for (size_t k = column.num_cells(); k-- > 0;) {
    tau_p += f_avg[k] * column.cell_height(k);
    EXPECT_NEAR(column.tau_f()[k] + tau_p, flow.tau(), 1e-12);
  }
}

}  // namespace
}  // namespace splash::sim

namespace splash::sim {
namespace {

// A settled pile on a slope of 10 degrees (below atan(mu) = 26.6 degrees) under the tilted
// gravity's downslope part: the damped Cundall-Strack spring holds the shear load at rest, while
// regularised Coulomb friction (no static friction: F_t = -nu_t v_t below the cap) can only
// carry it by slipping, so the pile creeps (model.md 2.4 revision 2).
double PileCreep(TangentialLaw law, double* max_speed) {
  const FlowParameters flow{2.0, 10.0, 0.06};
  DemOptions o;
  o.length_x = 16;
  o.g_reduced = flow.g_reduced();
  o.contact = ContactOptions::Cited(flow.g());
  o.contact.tangential = law;
  const std::vector<Particle> ps = LooseBed(11);
  auto s = DemSystem::Create(ps, o);
  EXPECT_TRUE(s) << s.error().message;
  if (!s) return NAN;
  EXPECT_TRUE(s->Run(static_cast<long>(40 / s->dt())));  // settle on the level bed
  const double slope = std::tan(10.0 * M_PI / 180);
  const DemSystem* sys = &*s;
  s->set_body_force([&](size_t i, const Particle&, Vec2* f) {
    *f = {sys->mass(i) * o.g_reduced * slope, 0};
  });
  EXPECT_TRUE(s->Run(static_cast<long>(20 / s->dt())));  // load it (elastic response)
  auto mean_x = [&] {
    double sum = 0;
    int n = 0;
    for (const Particle& p : s->particles()) {
      if (!p.fixed) sum += p.x, ++n;  // x is wrapped: displacements here are far below L_x/2
    }
    return sum / n;
  };
  const double x0 = mean_x();
  *max_speed = 0;
  for (int k = 0; k < 20; ++k) {
    EXPECT_TRUE(s->Run(static_cast<long>(1 / s->dt())));
    for (const Particle& p : s->particles())
      *max_speed = std::max(*max_speed, std::hypot(p.vx, p.vz));
  }
  return mean_x() - x0;  // d moved in 20 d/U
}

TEST(DemSystemTest, DampedCundallStrackHoldsAPileOnASlopeWhereCoulombCreeps) {
  double v_cs = 0, v_rc = 0;
  const double creep_cs = PileCreep(TangentialLaw::kCundallStrack, &v_cs);
  const double creep_rc = PileCreep(TangentialLaw::kRegularisedCoulomb, &v_rc);
  EXPECT_LT(std::fabs(creep_cs), 1e-4) << "Cundall-Strack pile moved";
  EXPECT_LT(v_cs, 1e-3);  // contact vibration only (regularised Coulomb: 0.2 U)
  EXPECT_GT(creep_rc, 3e-3) << "regularised Coulomb pile did not creep";
  std::printf(
      "mean downslope displacement over 20 d/U: Cundall-Strack %.3g d (max speed %.3g U), "
      "regularised Coulomb %.3g d (max speed %.3g U)\n",
      creep_cs, v_cs, creep_rc, v_rc);
}

TEST(DemSystemTest, EscapedGrainStopsTheRunNamingItsPosition) {
  DemOptions o = Options(0.0);
  o.escape_height = 50;
  auto s = DemSystem::Create({{5.0, 49.0, 0.0, 1.0, 0.0, 1.0, false}}, o);
  ASSERT_TRUE(s) << s.error().message;
  auto st = s->Run(static_cast<long>(5 / s->dt()));
  ASSERT_FALSE(st);
  EXPECT_EQ(st.error().code, core::ErrorCode::kRuntime);
  EXPECT_NE(st.error().message.find("particle 0 at (5"), std::string::npos) << st.error().message;
  EXPECT_NE(st.error().message.find("escaped"), std::string::npos);
}

TEST(DemSystemTest, SavedStateContinuesBitForBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Particle> ps;
  for (int i = 0; i < 10; ++i) ps.push_back({i + 0.5, 0.0, 0, 0, 0, 1.0, true});
  for (int i = 0; i < 20; ++i) {
    ps.push_back(
        {0.5 + 0.45 * i, 1.3 + (i % 2) * 1.25, 0.2 * u(rng), 0, 0, 0.8 + 0.4 * u(rng), false});
  }
  DemOptions o = Options(1.0 / 2000, 10);
  o.contact.tangential = TangentialLaw::kCundallStrack;  // springs are part of the state
  auto a = DemSystem::Create(ps, o);
  ASSERT_TRUE(a) << a.error().message;
  auto st = a->Run(3000);
  ASSERT_TRUE(st) << st.error().message;
  auto b = DemSystem::Restore(a->SaveState(), o);
  ASSERT_TRUE(b) << b.error().message;
  ASSERT_TRUE(a->Run(3000));
  ASSERT_TRUE(b->Run(3000));
  for (size_t i = 0; i < ps.size(); ++i) {
    EXPECT_EQ(a->particles()[i].x, b->particles()[i].x);
    EXPECT_EQ(a->particles()[i].vz, b->particles()[i].vz);
    EXPECT_EQ(a->particles()[i].omega, b->particles()[i].omega);
  }
}

TEST(DemSystemTest, ThreadCountAndSkinDoNotChangeTheStateBitForBit) {
  // The serial path scatters each pair's force at once; the parallel one gathers per particle.
  // Both add in pair order: a dense sheared pile with springs, per-pair damping and drag, and
  // fast grains that fly into it, across the periodic boundary and into each other. The Verlet
  // skin changes which pairs out of contact are listed, and when the list is rebuilt; those
  // pairs add nothing, so the state is the same with skins 0.2 d and 0.6 d, and with the fast
  // grains' half-skins grown with their speed (skin_horizon; skin_max 0.8 d and 2 d, the
  // latter wider than a third of the domain, so the wide search wraps over every column).
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<Particle> ps;
  for (int i = 0; i < 30; ++i) ps.push_back({i + 0.5, 0.0, 0, 0, 0, 1.0, true});
  for (int i = 0; i < 240; ++i) {
    ps.push_back({std::fmod(0.5 + 1.05 * i, 30.0), 1.2 + 1.1 * (i / 28), 0.3 * u(rng), 0.1 * u(rng),
                  0, 0.8 + 0.4 * u(rng), false});
  }
  for (int i = 0; i < 12; ++i) {  // impacts at 2-4 U, some across x = 0
    ps.push_back({std::fmod(1.0 + 2.5 * i, 30.0), 14.0 + 0.7 * i,
                  (i % 2 ? 3.0 : -2.5) * (1 + u(rng)), -2.0 - u(rng), 0, 0.8 + 0.4 * u(rng),
                  false});
  }
  ps.push_back({5.0, 20.0, 3.0, 0, 0, 1.0, false});  // a head-on pair in flight
  ps.push_back({9.0, 20.0, -3.0, 0, 0, 1.1, false});
  DemOptions o = Options(1.0 / 2000, 30);
  o.contact.tangential = TangentialLaw::kCundallStrack;
  o.contact.damping_alpha = 0.067;
  o.drag = true;
  struct Case {
    int threads;
    double skin, horizon, skin_max;
  };
  auto run = [&](const Case& c) {
    o.threads = c.threads;
    o.skin = c.skin;
    o.skin_horizon = c.horizon;
    o.skin_max = c.skin_max;
    auto s = DemSystem::Create(ps, o);
    EXPECT_TRUE(s) << s.error().message;
    s->set_body_force([](size_t, const Particle& p, Vec2* f) { *f = {p.z > 8 ? 1e-4 : 0, 0}; });
    auto st = s->Run(4000, [](double z) { return 0.05 * z; });
    EXPECT_TRUE(st) << st.error().message;
    return s->SaveState();
  };
  const DemState a = run({1, 0.2, 0, 2});
  for (const Case& c : {Case{2, 0.2, 0, 2}, Case{1, 0.6, 0, 2}, Case{2, 0.6, 0, 2},
                        Case{1, 0.2, 1, 2}, Case{2, 0.2, 1, 2}, Case{1, 0.2, 1, 0.8}}) {
    SCOPED_TRACE(::testing::Message() << c.threads << " threads, skin " << c.skin << ", horizon "
                                      << c.horizon << ", skin_max " << c.skin_max);
    const DemState b = run(c);
    ASSERT_EQ(a.particles.size(), b.particles.size());
    double moved = 0;
    for (size_t i = 0; i < a.particles.size(); ++i) {
      EXPECT_EQ(a.particles[i].x, b.particles[i].x) << i;
      EXPECT_EQ(a.particles[i].z, b.particles[i].z) << i;
      EXPECT_EQ(a.particles[i].vx, b.particles[i].vx) << i;
      EXPECT_EQ(a.particles[i].omega, b.particles[i].omega) << i;
      EXPECT_EQ(a.force[i].x, b.force[i].x) << i;
      EXPECT_EQ(a.torque[i], b.torque[i]) << i;
      moved = std::max(moved, std::abs(a.particles[i].x - ps[i].x));
    }
    EXPECT_GT(moved, 0.01);  // the pile did move
    ASSERT_EQ(a.springs.size(), b.springs.size());
    EXPECT_GT(a.springs.size(), 100u);
    for (size_t k = 0; k < a.springs.size(); ++k)
      EXPECT_EQ(a.springs[k].spring.x, b.springs[k].spring.x);
  }
}

}  // namespace
TEST(DemSystemTest, GrownSkinsLetFastGrainsFlyWithoutRebuilds) {
  // Grains flying at 1-3 U over a glued row (a dilute saltation layer): with a uniform 0.2 d
  // skin each one forces a rebuild every ~0.1 d of flight; with half-skins grown by v x 1 d/U
  // (at most 2 d) the list lasts ~0.7-1 time units. The state is the same bit for bit.
  std::vector<Particle> ps;
  for (int i = 0; i < 40; ++i) ps.push_back({i + 0.5, 0.0, 0, 0, 0, 1.0, true});
  for (int i = 0; i < 10; ++i) {
    ps.push_back({4.0 * i + 0.5, 3.0 + 1.5 * i, 1.0 + 0.2 * i, 0.3, 0, 1.0, false});
  }
  DemOptions o = Options(1.0 / 2000, 40);
  auto run = [&](double horizon, long* rebuilds) {
    o.skin_horizon = horizon;
    auto s = DemSystem::Create(ps, o);
    EXPECT_TRUE(s) << s.error().message;
    o.dt = s->dt();
    const long steps = std::lround(20 / s->dt());  // 20 time units
    EXPECT_TRUE(s->Run(steps));
    *rebuilds = s->neighbour_rebuilds();
    return s->SaveState();
  };
  long uniform = 0, grown = 0;
  const DemState a = run(0, &uniform), b = run(1, &grown);
  std::printf("rebuilds in 20 time units: uniform skin %ld, grown %ld\n", uniform, grown);
  for (size_t i = 0; i < ps.size(); ++i) {
    EXPECT_EQ(a.particles[i].x, b.particles[i].x) << i;
    EXPECT_EQ(a.particles[i].z, b.particles[i].z) << i;
  }
  // Uniform: the fastest grain moves 0.2 d per step (dt 0.07), a rebuild every step; grown: one
  // per ~0.7-1 time units.
  EXPECT_GE(uniform, std::lround(20 / o.dt) - 1) << "steps " << 20 / o.dt;
  EXPECT_LT(grown, 40);
}

}  // namespace splash::sim
