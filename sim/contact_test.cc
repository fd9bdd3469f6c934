#include "sim/contact.h"

#include <gtest/gtest.h>

#include <cmath>

#include "sim/units.h"

namespace splash::sim {
namespace {

constexpr double kRestitutionTol = 0.01;  // relative (model.md Appendix B.2)
constexpr double kContactTimeTol = 0.04;  // relative

struct Sphere {
  Vec2 x, v;
  double omega = 0, d = 1, m = 0, inertia = 0;
  bool fixed = false;
  Body body() const { return {v, omega, d / 2}; }
};

Sphere Make(double d, Vec2 x, Vec2 v, bool fixed = false) {
  Sphere s;
  s.d = d;
  s.x = x;
  s.v = v;
  s.m = SphereMass(d);
  s.inertia = SphereInertia(d);
  s.fixed = fixed;
  return s;
}

double Energy(const Sphere& s, double g) {
  if (s.fixed) return 0;
  return 0.5 * s.m * (s.v.x * s.v.x + s.v.z * s.v.z) + 0.5 * s.inertia * s.omega * s.omega +
         s.m * g * s.x.z;
}

// Velocity-Verlet step (kick-drift-kick) for two spheres, forces from positions at t+dt and the
// half-step velocities, as in the DEM. Gravity g acts on non-fixed spheres.
struct Stepper {
  ContactOptions o;
  double g = 0;
  ContactForce last;
  ContactHistory history;  // Cundall-Strack spring
  double dt = 0;           // the step the spring is integrated with
  void Kick(Sphere& s, Vec2 f, double torque, double h) const {
    if (s.fixed) return;
    s.v.x += h * f.x / s.m;
    s.v.z += h * (f.z / s.m - g);
    s.omega += h * torque / s.inertia;
  }
  ContactForce Force(const Sphere& a, const Sphere& b) {
    return ComputeContact(a.body(), b.body(), {a.x.x - b.x.x, a.x.z - b.x.z}, o, dt, &history);
  }
  double SpringEnergy() const {
    const Vec2 s = history.spring;
    return o.tangential == TangentialLaw::kCundallStrack ? 0.5 * o.k_t * (s.x * s.x + s.z * s.z)
                                                         : 0.0;
  }
  void Step(Sphere& a, Sphere& b, double dt) {
    this->dt = dt;
    Kick(a, last.on_m, last.torque_m, dt / 2);
    Kick(b, {-last.on_m.x, -last.on_m.z}, last.torque_n, dt / 2);
    for (Sphere* s : {&a, &b}) {
      if (!s->fixed) s->x = {s->x.x + dt * s->v.x, s->x.z + dt * s->v.z};
    }
    last = Force(a, b);
    Kick(a, last.on_m, last.torque_m, dt / 2);
    Kick(b, {-last.on_m.x, -last.on_m.z}, last.torque_n, dt / 2);
  }
};

struct CollisionResult {
  double e = 0, active_time = 0;
};

// Head-on collision along x, without gravity; returns restitution and force-active time.
CollisionResult HeadOn(double d1, double d2, bool fixed2, bool clamp) {
  ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
  o.clamp_normal = clamp;
  const double gap = 0.01;
  Sphere a = Make(d1, {-(d1 + d2) / 4 - gap, 0}, {0.2, 0});
  Sphere b = Make(d2, {(d1 + d2) / 4 + gap, 0}, {fixed2 ? 0.0 : -0.2, 0}, fixed2);
  const double m_eff = fixed2 ? a.m : a.m * b.m / (a.m + b.m);
  const double dt = o.ContactTime(m_eff) / 2000;
  Stepper st{o, 0.0, {}, {}, 0};
  const double v_in = a.v.x - b.v.x;
  double active = 0;
  bool touched = false;
  for (int i = 0; i < 10000000; ++i) {
    st.Step(a, b, dt);
    if (st.last.normal > 0) {
      active += dt;
      touched = true;
    } else if (touched && st.last.overlap <= 0) {
      break;
    }
  }
  return {-(a.v.x - b.v.x) / v_in, active};
}

TEST(ContactTest, RestitutionOfTheClampedLawMatchesModelMd) {
  // model.md 2.3: clamped law e = 0.866 (mean-mean), 0.820 (0.8 d pair), 0.903 (mean-fixed).
  EXPECT_NEAR(HeadOn(1.0, 1.0, false, true).e / 0.866, 1.0, kRestitutionTol);
  EXPECT_NEAR(HeadOn(0.8, 0.8, false, true).e / 0.820, 1.0, kRestitutionTol);
  EXPECT_NEAR(HeadOn(1.0, 1.0, true, true).e / 0.903, 1.0, kRestitutionTol);
}

TEST(ContactTest, UnclampedLawMatchesAnalyticRestitutionAndContactTime) {
  ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
  o.clamp_normal = false;
  for (auto [d1, fixed] : {std::pair{1.0, false}, std::pair{0.8, false}, std::pair{1.0, true}}) {
    const double m = SphereMass(d1);
    const double m_eff = fixed ? m : m / 2;
    CollisionResult r = HeadOn(d1, d1, fixed, false);
    EXPECT_NEAR(r.e / o.LinearRestitution(m_eff), 1.0, 0.002) << d1 << " " << fixed;
  }
  EXPECT_NEAR(o.LinearRestitution(SphereMass(1.0) / 2), 0.863, 0.001);
}

TEST(ContactTest, ClampedContactTimeWithinFourPercentOfLuding) {
  ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
  CollisionResult r = HeadOn(1.0, 1.0, false, true);
  const double tc = o.ContactTime(SphereMass(1.0) / 2);
  EXPECT_NEAR(r.active_time / tc, 1.0, kContactTimeTol);
  EXPECT_LT(r.active_time, tc);  // clamping ends the contact early (model.md 2.3: ~3 %)
  // model.md 2.6 table, s = 2000: t_c(mean pair) = 1.406.
  EXPECT_NEAR(tc, 1.406, 0.002);
}

TEST(ContactTest, StiffnessMultiplierKeepsRestitution) {
  ContactOptions a = ContactOptions::Cited(1.0 / 1999.0);
  ContactOptions b = ContactOptions::Cited(1.0 / 1999.0, 100.0);
  const double m_eff = SphereMass(1.0) / 2;
  EXPECT_NEAR(a.LinearRestitution(m_eff), b.LinearRestitution(m_eff), 1e-12);
  EXPECT_NEAR(a.ContactTime(m_eff) / b.ContactTime(m_eff), 10.0, 1e-9);
}

TEST(ContactTest, ObliqueImpactDissipatesAndReducesSlip) {
  for (TangentialLaw law : {TangentialLaw::kRegularisedCoulomb, TangentialLaw::kCundallStrack}) {
    ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
    o.tangential = law;
    // A sphere hits a fixed one at 45 degrees to the line of centres (impact parameter
    // sin(45 deg) d), starting clear of it.
    Sphere a = Make(1.0, {-1.2, std::sqrt(0.5)}, {0.2, 0.0});
    Sphere b = Make(1.0, {0.0, 0.0}, {0, 0}, true);
    const double dt = o.ContactTime(a.m) / 1000;
    ContactHistory hist;
    double e_prev = Energy(a, 0);
    bool touched = false, gained = false;
    ContactForce last;
    auto kick = [&](double h) {
      a.v.x += h * last.on_m.x / a.m;
      a.v.z += h * last.on_m.z / a.m;
      a.omega += h * last.torque_m / a.inertia;
    };
    for (int i = 0; i < 5000000; ++i) {
      kick(dt / 2);
      a.x = {a.x.x + dt * a.v.x, a.x.z + dt * a.v.z};
      last = ComputeContact(a.body(), b.body(), {a.x.x - b.x.x, a.x.z - b.x.z}, o, dt, &hist);
      kick(dt / 2);
      // Mechanical energy including the elastic energy of the springs.
      double e = Energy(a, 0) + 0.5 * o.k_n * std::pow(std::max(last.overlap, 0.0), 2) +
                 0.5 * o.k_t * (hist.spring.x * hist.spring.x + hist.spring.z * hist.spring.z);
      if (last.overlap <= 0) e = Energy(a, 0);
      if (e > e_prev * (1 + 1e-6)) gained = true;
      e_prev = e;
      if (last.overlap > 0) touched = true;
      if (touched && last.overlap <= 0) break;
    }
    EXPECT_TRUE(touched);
    EXPECT_FALSE(gained) << "friction added energy";
    EXPECT_LT(Energy(a, 0), 0.5 * a.m * 0.04);
    EXPECT_NE(a.omega, 0.0);
  }
}

TEST(ContactTest, SlidingSphereReachesRollingWithoutGainingEnergy) {
  // A sphere slides with v0 and no spin on a (nearly flat) fixed sphere of radius 1e6 d under
  // gravity; friction must bring it to rolling, v_x = omega r, at v = (5/7) v0 for a solid sphere.
  // Coulomb sliding decelerates at mu g: rolling after (2/7) v0 / (mu g) = 114 time units. Both
  // tangential laws; Cundall-Strack's energy includes its spring's.
  for (TangentialLaw law : {TangentialLaw::kRegularisedCoulomb, TangentialLaw::kCundallStrack}) {
    SCOPED_TRACE(law == TangentialLaw::kCundallStrack ? "Cundall-Strack" : "regularised Coulomb");
    const double g = 1.0 / 2000.0;  // g~ at s = 2000
    ContactOptions o = ContactOptions::Cited(1.0 / 1999.0);
    o.tangential = law;
    const double R = 1e6;
    Sphere a = Make(1.0, {0, 0}, {0.1, 0});
    Sphere floor = Make(2 * R, {0, 0}, {0, 0}, true);
    const double sag = a.m * g / o.k_n;  // static overlap
    floor.x = {0, -(R + 0.5) + sag};
    Stepper st{o, g, {}, {}, 0};
    const double dt = o.ContactTime(a.m) / 200;
    st.dt = dt;
    st.last = st.Force(a, floor);
    const double e0 = Energy(a, g) + 0.5 * o.k_n * sag * sag + st.SpringEnergy();
    double e_prev = e0, max_gain = 0, max_friction_power = -INFINITY;
    for (int i = 0; i < static_cast<int>(300 / dt); ++i) {
      st.Step(a, floor, dt);
      const double e =
          Energy(a, g) + 0.5 * o.k_n * st.last.overlap * st.last.overlap + st.SpringEnergy();
      max_gain = std::max(max_gain, e - e_prev);
      e_prev = e;
      if (law == TangentialLaw::kRegularisedCoulomb) {
        // Power of the tangential force on the contact-point slip (floor at rest): never
        // positive (with a spring it is positive while the spring unloads).
        const double slip = a.v.x - a.omega * 0.5;
        max_friction_power = std::max(max_friction_power, st.last.tangential.x * slip);
      }
    }
    if (law == TangentialLaw::kRegularisedCoulomb) {
      EXPECT_LE(max_friction_power, 0.0);
    }
    // Mechanical energy: the integrator's round-off only, far below the kinetic energy.
    EXPECT_LT(max_gain, 1e-9 * e0) << "energy gained in a step";
    EXPECT_LT(e_prev, e0);
    EXPECT_NEAR(a.v.x / (5.0 / 7.0 * 0.1), 1.0, 0.01);
    EXPECT_NEAR(a.omega * 0.5 / a.v.x, 1.0, 0.01);  // omega > 0 (clockwise) rolls to the right
  }
}

TEST(ContactTest, ValidateNamesField) {
  ContactOptions o;
  auto st = o.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("k_n"), std::string::npos);
  EXPECT_TRUE(ContactOptions::Cited(1.0).Validate());
}

}  // namespace
}  // namespace splash::sim
