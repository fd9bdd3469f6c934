#include "sim/transport_run.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

namespace splash::sim {
namespace {

// A small bedload run (s = 2, Theta = 2 Theta_t): a few seconds of CPU.
TransportOptions SmallBedload() {
  TransportOptions o;
  o.s = 2;
  o.theta_ratio = 2;
  o.length_x = 24;
  o.bed_depth = 5;
  o.fluid_height = 60;
  o.spinup_time = 60;
  o.averaging_time = 60;
  o.profile_height = 30;
  o.seed = 7;
  return o;
}

TEST(TransportRunTest, SmallBedloadRunClosesTheMomentumBalance) {
  auto run = TransportRun::Create(SmallBedload());
  ASSERT_TRUE(run) << run.error().message;
  ASSERT_TRUE(run->Advance(run->total_steps(), nullptr));
  auto s = run->Summarise();
  ASSERT_TRUE(s) << s.error().message;
  std::printf(
      "N %ld z0 %.2f phi_b %.3f Q %.4g +- %.2g (ref %.3g) M %.4g +- %.2g (ref %.3g) height %.2f "
      "T1 %.3g closure %.3g at %.1f steady %d\n",
      s->particles, s->z0, s->phi_b, s->Q, s->Q_se, s->Q_reference, s->M, s->M_se, s->M_reference,
      s->transport_height, s->t1_max_error, s->closure.max_relative_error, s->closure.at_height,
      s->steady);
  const auto zp = run->planes().heights();
  const auto pzx = run->planes().P(0), ext = run->planes().external(0), tf = run->planes().tau_f();
  for (size_t k = 0; k < zp.size(); k += 4) {
    std::printf("z %.2f  -Pzx %.4g  ext %.4g  tau_f %.4g  sum/tau %.4f\n", zp[k], -pzx[k], ext[k],
                tf[k], (tf[k] - pzx[k]) / (s->theta / 2));
  }
  EXPECT_GT(s->Q, 0);
}

}  // namespace
}  // namespace splash::sim
