#include "sim/transport_summary.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::sim {
namespace {

// A summary that passes every check: steady, closed, Q at the reference rate.
TransportSummary Healthy() {
  TransportSummary s;
  s.theta = 0.24;
  s.theta_t = 0.12;
  s.Q = s.Q_reference = 1;
  s.Q_se = 0.01;
  s.Q_trend.no_trend = s.M_trend.no_trend = s.closure.closed = true;
  s.Q_acf_min = s.t1_max_error = s.t2_max_error = 0;
  s.e1_excess = s.e2_excess = s.e2c_excess = 0;
  s.n_fly_expected = 100;
  return s;
}

bool Mentions(const TransportSummary& s, const std::string& part) {
  for (const std::string& h : s.health) {
    if (h.find(part) != std::string::npos) return true;
  }
  return false;
}

TEST(TransportSummaryTest, ReferenceLawOfModelMd73) {
  TransportSummary s;
  s.theta = 0.24;
  s.theta_t = 0.12;
  ApplyReferenceLaw(100, 0.5, &s);
  const double excess = 0.12;
  EXPECT_DOUBLE_EQ(s.M_reference, excess / 0.63);
  EXPECT_DOUBLE_EQ(s.Q_reference,
                   2 * std::sqrt(0.12) / (0.4 * 0.63) * excess * (1 + 1.7 / 0.63 * excess));
  EXPECT_DOUBLE_EQ(s.n_fly_expected, excess / 0.63 * 100 / 0.5);
  // Below the threshold the load is negative, the grains expected in flight none.
  s.theta = 0.06;
  ApplyReferenceLaw(100, 0.5, &s);
  EXPECT_LT(s.M_reference, 0);
  EXPECT_EQ(s.n_fly_expected, 0);
  // No threshold known: no reference.
  TransportSummary none;
  none.theta = 0.2;
  ApplyReferenceLaw(100, 0.5, &none);
  EXPECT_EQ(none.M_reference, 0);
  EXPECT_EQ(none.Q_reference, 0);
}

TEST(TransportSummaryTest, AHealthyRunPassesEveryCheck) {
  TransportSummary s = Healthy();
  ApplyHealthChecks(100, &s);
  EXPECT_TRUE(s.health.empty()) << s.health.front();
  EXPECT_TRUE(s.steady);
  EXPECT_TRUE(s.sustained);
}

TEST(TransportSummaryTest, EachFailedCheckIsNamedOnce) {
  struct Case {
    void (*spoil)(TransportSummary*);
    const char* says;
  };
  const Case cases[] = {
      {[](TransportSummary* s) { s->Q_trend.no_trend = false; }, "Q has a trend"},
      {[](TransportSummary* s) { s->M_trend.no_trend = false; }, "M has a trend"},
      {[](TransportSummary* s) { s->Q_acf_min = -0.9; }, "Q oscillates"},
      {[](TransportSummary* s) {
         s->closure.closed = false;
         s->closure.max_relative_error = 0.031;
       },
       "T3 stress closure off by 3.1 % (> 2 %)"},
      {[](TransportSummary* s) { s->t1_max_error = 0.025; }, "T1 method of planes off by 2.5 %"},
      {[](TransportSummary* s) { s->t2_max_error = NAN; }, "T2 method of planes"},
      {[](TransportSummary* s) { s->e1_excess = 0.06; }, "E1 residual 6.0 % beyond 3 se (> 5 %"},
      {[](TransportSummary* s) { s->e2_excess = 0.06; }, "E2 residual 6.0 %"},
      {[](TransportSummary* s) { s->e2c_excess = NAN; }, "E2[c] residual"},
  };
  for (const Case& c : cases) {
    TransportSummary s = Healthy();
    c.spoil(&s);
    ApplyHealthChecks(100, &s);
    ASSERT_EQ(s.health.size(), 1u) << c.says;
    EXPECT_TRUE(Mentions(s, c.says)) << s.health.front();
  }
  // A trend or an open closure is not steady.
  TransportSummary s = Healthy();
  s.closure.closed = false;
  ApplyHealthChecks(100, &s);
  EXPECT_FALSE(s.steady);
}

TEST(TransportSummaryTest, DyingTransportOnASmallBoxSaysSo) {
  TransportSummary s = Healthy();
  s.Q = 0.001;  // 0.1 % of the reference, not 5 se above zero
  s.n_fly_expected = 2;
  ApplyHealthChecks(100, &s);
  EXPECT_FALSE(s.sustained);
  EXPECT_TRUE(Mentions(s, "transport not sustained"));
  // 10 grains in flight need 5x the box: L_x >= 500 d.
  EXPECT_TRUE(Mentions(s, "L_x >= 500 d would hold 10")) << s.health.back();
  EXPECT_EQ(LengthXForFlying(100, 2, kMinFlying), 500);
  EXPECT_TRUE(std::isinf(LengthXForFlying(100, 0, kMinFlying)));
}

// Far above threshold: below 5 % of the reference but many se above zero and not falling.
TEST(TransportSummaryTest, SustainedBelowTheReferenceIsReported) {
  TransportSummary s = Healthy();
  s.Q = 0.04;
  s.Q_se = 0.001;
  ApplyHealthChecks(100, &s);
  EXPECT_TRUE(s.sustained);
  ASSERT_EQ(s.health.size(), 1u);
  EXPECT_TRUE(Mentions(s, "Q is only 4.0 % of the reference flux"));
}

}  // namespace
}  // namespace splash::sim
