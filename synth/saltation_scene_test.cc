#include "synth/saltation_scene.h"

#include <gtest/gtest.h>

#include <cmath>

#include "synth/preset_scenes.h"

namespace splash::synth {
namespace {

using testing::QuietScene;

TEST(SynthTest, LognormalDiametersHaveTheirMeanAndSpread) {
  SceneOptions o = QuietScene();
  o.sand.d_distribution = "lognormal";
  o.sand.d_sigma_log = 0.3;
  o.launch.grains_in_flight = 5000;
  o.spinup_s = 0;
  SaltationScene scene(o);
  double s = 0, sl = 0, sll = 0;
  const auto& gs = scene.grains();
  for (const Grain& g : gs) {
    s += g.d_p;
    sl += std::log(g.d_p);
    sll += std::log(g.d_p) * std::log(g.d_p);
  }
  const double n = gs.size();
  EXPECT_NEAR(s / n / o.sand.d_m, 1.0, 0.01);
  EXPECT_NEAR(std::sqrt(sll / n - (sl / n) * (sl / n)), 0.3, 0.01);
}

TEST(SynthTest, TurbulentGustsHaveTheirStationarySpread) {
  SceneOptions o = QuietScene();
  o.wind.turbulence = 2.0;
  o.launch.grains_in_flight = 1500;
  o.spinup_s = 0.05;  // many correlation times (kappa z / u* ~ 3 ms)
  SaltationScene scene(o);
  scene.AdvanceTo(0);
  double su = 0, suu = 0, sww = 0;
  for (const Grain& g : scene.grains()) {
    su += g.gust_u;
    suu += g.gust_u * g.gust_u;
    sww += g.gust_w * g.gust_w;
  }
  const double n = scene.grains().size();
  const double sd_u = std::sqrt(suu / n - (su / n) * (su / n));
  EXPECT_NEAR(sd_u / (2.0 * o.wind.u_star), 1.0, 0.05);
  EXPECT_NEAR(std::sqrt(sww / n) / (0.6 * 2.0 * o.wind.u_star), 1.0, 0.05);
  // No turbulence: no gusts and no random draws (the default scenes are unchanged).
  o.wind.turbulence = 0;
  SaltationScene calm(o);
  calm.AdvanceTo(0);
  for (const Grain& g : calm.grains()) ASSERT_EQ(g.gust_u, 0.0);
}

}  // namespace
}  // namespace splash::synth
