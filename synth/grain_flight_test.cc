#include "synth/grain_flight.h"

#include <gtest/gtest.h>

#include "synth/scene_options.h"

namespace splash::synth {
namespace {

constexpr double kParabolaRelTol = 1e-9;

TEST(SynthTest, BallisticFlightIsAParabola) {
  SceneOptions o;
  o.sand.drag = false;
  FlightModel m(o);
  GrainState s{0.01, 0, 1e-4, 1.3, 0.05, 0.8};
  const double dt = 1e-5;
  const int n = 20000;
  for (int i = 0; i < n; ++i) s = m.Step(s, 230e-6, dt);
  const double t = n * dt, g = o.g_reduced();
  EXPECT_NEAR(s.x / (0.01 + 1.3 * t), 1.0, kParabolaRelTol);
  EXPECT_NEAR(s.z / (1e-4 + 0.8 * t - 0.5 * g * t * t), 1.0, kParabolaRelTol);
  EXPECT_NEAR(s.vz / (0.8 - g * t), 1.0, kParabolaRelTol);
  EXPECT_NEAR(s.y / (0.05 * t), 1.0, kParabolaRelTol);
}

TEST(SynthTest, DragAcceleratesTowardsTheWind) {
  SceneOptions o;
  FlightModel m(o);
  GrainState s{0, 0, 50 * 230e-6, 0, 0, 0};
  Acceleration a = m.Accelerate(s, 230e-6);
  EXPECT_GT(m.WindSpeed(s.z), 0);
  EXPECT_GT(a.x, 0);
  EXPECT_EQ(m.WindSpeed(o.z0() / 2), 0);
}

}  // namespace
}  // namespace splash::synth
