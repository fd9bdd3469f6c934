#include "sim/steady_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace splash::sim {
namespace {

TEST(SteadyStateTest, FluctuationFindsAnOscillationAtHalfItsPeriod) {
  std::vector<double> y;
  for (int i = 0; i < 2000; ++i) y.push_back(0.3 + 0.1 * std::sin(2 * M_PI * i / 8.0));
  const SeriesFluctuation f = MeasureFluctuation(y, 50);
  EXPECT_NEAR(f.sd, 0.1 / std::sqrt(2.0), 1e-4);
  EXPECT_EQ(f.acf_min_lag, 4);
  EXPECT_NEAR(f.acf_min, -1.0, 0.01);  // biased estimator: (n - lag)/n
}

TEST(SteadyStateTest, FluctuationOfWhiteNoiseHasNoStrongNegativeCorrelation) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(1.0, 0.2);
  std::vector<double> y;
  for (int i = 0; i < 2000; ++i) y.push_back(g(rng));
  const SeriesFluctuation f = MeasureFluctuation(y, 50);
  EXPECT_NEAR(f.sd, 0.2, 0.01);
  EXPECT_GT(f.acf_min, -0.1);  // 50 lags of sd 1/sqrt(2000) = 0.022 each
  EXPECT_LT(f.acf_min, 0.0);
}

TEST(SteadyStateTest, FluctuationOfTooShortOrConstantSeriesIsUndefined) {
  EXPECT_TRUE(std::isnan(MeasureFluctuation({1, 2, 3}, 5).acf_min));
  const SeriesFluctuation c = MeasureFluctuation(std::vector<double>(100, 2.0), 5);
  EXPECT_EQ(c.sd, 0.0);
  EXPECT_TRUE(std::isnan(c.acf_min));
  EXPECT_TRUE(std::isnan(MeasureFluctuation({1, 2, 3, 4, 5}, 0).acf_min));
}

// The trend test (model.md 5.2) on series whose answer is known exactly.
std::vector<double> Times(int n) {
  std::vector<double> t;
  for (int i = 0; i < n; ++i) t.push_back(i);
  return t;
}

TEST(SteadyStateTest, TrendOfAConstantSeriesIsNone) {
  const std::vector<double> t = Times(200), y(200, 5.0);
  const TrendTest r = TestTrend(t, y);
  EXPECT_EQ(r.blocks, 20);
  EXPECT_EQ(r.mean, 5.0);
  EXPECT_NEAR(r.slope, 0, 1e-15);
  EXPECT_NEAR(r.mean_se, 0, 1e-15);
  EXPECT_TRUE(r.no_trend);
}

// A straight line: the block means lie on it, so the slope is the line's and its error ~0.
TEST(SteadyStateTest, TrendOfARampIsItsSlope) {
  const std::vector<double> t = Times(200);
  std::vector<double> y;
  for (double ti : t) y.push_back(2 + 0.5 * ti);
  const TrendTest r = TestTrend(t, y);
  EXPECT_NEAR(r.mean, 2 + 0.5 * 99.5, 1e-12);
  EXPECT_NEAR(r.slope, 0.5, 1e-12);
  EXPECT_LT(r.slope_se, 1e-10);
  EXPECT_NEAR(r.change, 0.5 * 199 / r.mean, 1e-9);
  EXPECT_FALSE(r.no_trend);
}

// Noise that averages to zero inside every block: no trend, whatever its amplitude.
TEST(SteadyStateTest, TrendOfBlockBalancedNoiseIsNone) {
  const std::vector<double> t = Times(200);
  std::vector<double> y;
  for (size_t i = 0; i < t.size(); ++i) y.push_back(i % 2 ? 3.0 : -3.0);
  const TrendTest r = TestTrend(t, y);
  EXPECT_NEAR(r.mean, 0, 1e-15);
  EXPECT_NEAR(r.slope, 0, 1e-15);
  EXPECT_TRUE(r.no_trend);
}

TEST(SteadyStateTest, TrendNeedsEnoughSamplesAndBlocks) {
  EXPECT_EQ(TestTrend({0, 1}, {1, 2}).blocks, 0);
  EXPECT_FALSE(TestTrend({0, 1}, {1, 2}).no_trend);
  EXPECT_FALSE(TestTrend(Times(10), std::vector<double>(10, 1.0), 2).no_trend);
  EXPECT_FALSE(TestTrend(std::vector<double>(10, 3.0), std::vector<double>(10, 1.0)).no_trend)
      << "no time span";
  // 10 samples in 20 blocks: empty blocks, no verdict.
  EXPECT_EQ(TestTrend(Times(10), std::vector<double>(10, 1.0)).blocks, 0);
}

TEST(SteadyStateTest, StressClosureIsTheWorstPlane) {
  const std::vector<double> z = {1, 2, 3}, tau_f = {0.2, 0.5, 0.9}, tau_p = {0.8, 0.5, 0.1};
  const StressClosure exact = TestStressClosure(z, tau_f, tau_p, 1.0);
  EXPECT_TRUE(exact.closed);
  EXPECT_NEAR(exact.max_relative_error, 0, 1e-15);
  const StressClosure off = TestStressClosure(z, tau_f, {0.8, 0.53, 0.1}, 1.0);
  EXPECT_FALSE(off.closed);
  EXPECT_NEAR(off.max_relative_error, 0.03, 1e-12);
  EXPECT_EQ(off.at_height, 2);
  EXPECT_TRUE(TestStressClosure(z, tau_f, {0.8, 0.53, 0.1}, 1.0, 0.05).closed);
}

}  // namespace
}  // namespace splash::sim
