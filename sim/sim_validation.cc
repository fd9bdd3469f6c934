// Validation (ctest label `validation`): the closures of model.md 6.7-6.8 with the full
// tolerances on a bedload run long enough for them: T1 and T2 within 2 % of the peak
// stress, E1, E2 (the paper's pairing) and E2[c] (the fluctuation pairing) within 5 % of the peak
// flux beyond 3 block standard errors. Prints every figure. Saltation needs hours of averaging
// for the same tolerances (rare high hops dominate T1 and E1 on small boxes: 11.7 % and 10.9 %
// on L_x = 100 d with 8e3 d/U); its closures are checked on the bench sweeps
// (bench/results/*saltation*).
#include <gtest/gtest.h>

#include <cstdio>

#include "sim/dem_output.h"
#include "sim/test_cases.h"
#include "sim/transport_run.h"

namespace splash::sim {
namespace {

void ExpectClosed(const TransportOptions& o, const char* name) {
  auto run = TransportRun::Create(o);
  ASSERT_TRUE(run) << run.error().message;
  ASSERT_TRUE(run->Advance(run->total_steps(), nullptr));
  auto s = run->Summarise();
  ASSERT_TRUE(s) << s.error().message;
  std::printf("%s\n%s", name, FormatSummary(*s).c_str());
  std::printf(
      "%s: T1 %.4f T2 %.4f | E1 %.4f (%.4f beyond 3 se) E2 %.4f (%.4f) E2[c] %.4f (%.4f) | "
      "P^coll %.3f +- %.3f (whole column), %.3f +- %.3f (z - z0 >= -4 d)\n",
      name, s->t1_max_error, s->t2_max_error, s->e1_residual, s->e1_excess, s->e2_residual,
      s->e2_excess, s->e2c_residual, s->e2c_excess, s->p_coll_all, s->p_coll_all_se,
      s->p_coll_above_minus4, s->p_coll_above_minus4_se);
  EXPECT_TRUE(s->sustained) << name;
  EXPECT_LT(s->t1_max_error, 0.02) << name;
  EXPECT_LT(s->t2_max_error, 0.02) << name;
  EXPECT_LE(s->e1_excess, 0.05) << name;
  EXPECT_LE(s->e2_excess, 0.05) << name;
  EXPECT_LE(s->e2c_excess, 0.05) << name;
}

TEST(SimValidation, BedloadClosesWithTheFullTolerances) {
  // s = 2 at 2 Theta_t on a 24 d box (data_samples/dem/quick_bedload.toml, 10x its averaging).
  TransportOptions o = SmallBedload();
  o.averaging_time = 600;
  ExpectClosed(o, "bedload s=2, 2 Theta_t, L_x 24 d");
}

}  // namespace
}  // namespace splash::sim
