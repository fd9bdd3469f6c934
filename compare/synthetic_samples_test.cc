#include "compare/synthetic_samples.h"

#include <gtest/gtest.h>

#include "compare/gamma_estimator.h"

namespace splash::compare {
namespace {

TEST(SyntheticSamplesTest, LargeSampleGammaConvergesToTruth) {
  SyntheticSamplesOptions o;
  o.tracks = 60000;
  o.frames = 20000;
  o.sigma_frame = 0.1;
  o.seed = 17;
  auto s = GenerateSyntheticSamples(o);
  ASSERT_TRUE(s);
  GammaOptions g;
  g.resamples = 1999;
  auto r = EstimateGamma(*s, g);
  ASSERT_TRUE(r) << r.error().message;
  const double truth = SyntheticTrueGamma(o);
  EXPECT_LT(truth, 0);  // positive skewness of the exponential trajectory effect
  // Within 4 SE of the truth (a 1-in-15000 false alarm).
  EXPECT_NEAR(r->gamma, truth, 4 * r->se_time_block);
  EXPECT_LT(r->se_time_block, 0.1 * std::fabs(truth));  // precise enough to mean something
}

TEST(SyntheticSamplesTest, DeterministicForSeed) {
  SyntheticSamplesOptions o;
  o.seed = 3;
  auto a = GenerateSyntheticSamples(o);
  auto b = GenerateSyntheticSamples(o);
  o.seed = 4;
  auto c = GenerateSyntheticSamples(o);
  EXPECT_EQ(a->table.Get("vz").values, b->table.Get("vz").values);
  EXPECT_NE(a->table.Get("vz").values, c->table.Get("vz").values);
}

TEST(SyntheticSamplesTest, TrueGammaByHand) {
  SyntheticSamplesOptions o;
  o.mu = 0.1;
  o.sigma_track = 0.2;
  o.sigma_ar = 0.1;
  o.sigma_frame = 0;
  o.sigma_gust = 0;
  o.track_shape = 1;  // exponential: third central moment 2 sigma^3
  const double var = 0.04 + 0.01;
  const double g_red = 9.81 * (1 - 1.2 / 2650);
  EXPECT_NEAR(SyntheticTrueGamma(o),
              -g_red / 2 * (0.001 + 3 * 0.1 * var + 2 * 0.008) / (0.01 + var), 1e-12);
  o.track_shape = 16;  // Gamma(16): third central moment 2 sigma^3 / 4
  EXPECT_NEAR(SyntheticTrueGamma(o),
              -g_red / 2 * (0.001 + 3 * 0.1 * var + 0.5 * 0.008) / (0.01 + var), 1e-12);
}

}  // namespace
}  // namespace splash::compare
