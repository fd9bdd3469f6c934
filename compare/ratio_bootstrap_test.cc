#include "compare/ratio_bootstrap.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace splash::compare {
namespace {

TEST(RatioBootstrapTest, DeltaSeByHand) {
  // R = (1+2+6)/(1+1+2) = 2.25; residuals: -1.25, -0.25, 1.5; sum sq = 3.875.
  std::vector<ClusterTotal> c = {{1, 1}, {1, 2}, {2, 6}};
  EXPECT_NEAR(DeltaSe(c), std::sqrt(1.5 * 3.875) / 4, 1e-15);
  EXPECT_TRUE(std::isnan(DeltaSe(std::vector<ClusterTotal>{{1, 1}})));
}

TEST(RatioBootstrapTest, QuantileType7) {
  std::vector<double> v = {1, 2, 3, 4};
  EXPECT_DOUBLE_EQ(QuantileSorted(v, 0.25), 1.75);
  EXPECT_DOUBLE_EQ(QuantileSorted(v, 0.5), 2.5);
  EXPECT_DOUBLE_EQ(QuantileSorted(v, 1.0), 4);
}

// With x_c = 1 the ratio is the sample mean of y, whose sampling distribution for Gaussian y is
// exactly N(mu, sigma^2/G): the bootstrap spread, the percentile and the bootstrap-t intervals
// must reproduce the t interval.
TEST(RatioBootstrapTest, ReproducesKnownSamplingDistributionOfTheMean) {
  constexpr int kG = 400;
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 11);
  std::vector<ClusterTotal> c(kG);
  double mean = 0;
  for (auto& ct : c) {
    ct.x = 1;
    ct.y = 3 + 2 * gsl_ran_ugaussian(r);
    mean += ct.y;
  }
  gsl_rng_free(r);
  mean /= kG;
  double ss = 0;
  for (auto& ct : c) ss += (ct.y - mean) * (ct.y - mean);
  const double se = std::sqrt(ss / (kG - 1) / kG);
  EXPECT_NEAR(DeltaSe(c), se, 1e-12);

  BootstrapDraws d = ResampleRatio(c, 9999, 5, 1, 2);
  double m = 0, v = 0;
  for (double x : d.ratio) m += x;
  m /= d.ratio.size();
  for (double x : d.ratio) v += (x - m) * (x - m);
  const double boot_sd = std::sqrt(v / (d.ratio.size() - 1));
  EXPECT_NEAR(boot_sd / se, 1.0, 0.04);
  EXPECT_NEAR(m, mean, 0.05 * se);

  std::vector<double> sorted = d.ratio;
  std::sort(sorted.begin(), sorted.end());
  const double t975 = 1.9659;  // t quantile, 399 degrees of freedom
  EXPECT_NEAR((QuantileSorted(sorted, 0.975) - mean) / se, t975, 0.1);
  EXPECT_NEAR((mean - QuantileSorted(sorted, 0.025)) / se, t975, 0.1);

  std::vector<double> t;
  for (size_t b = 0; b < d.ratio.size(); ++b) t.push_back((d.ratio[b] - mean) / d.se[b]);
  std::sort(t.begin(), t.end());
  EXPECT_NEAR(QuantileSorted(t, 0.975), t975, 0.1);
  EXPECT_NEAR(QuantileSorted(t, 0.025), -t975, 0.1);
}

TEST(RatioBootstrapTest, IndependentOfThreadCountAndStreamsDiffer) {
  std::vector<ClusterTotal> c;
  for (int i = 0; i < 50; ++i) c.push_back({1.0 + i % 3, 0.5 * i - 3});
  BootstrapDraws a = ResampleRatio(c, 1000, 9, 1, 1);
  BootstrapDraws b = ResampleRatio(c, 1000, 9, 1, 2);
  BootstrapDraws s = ResampleRatio(c, 1000, 9, 2, 2);
  EXPECT_EQ(a.ratio, b.ratio);
  EXPECT_EQ(a.se, b.se);
  EXPECT_NE(a.ratio, s.ratio);
}

}  // namespace
}  // namespace splash::compare
