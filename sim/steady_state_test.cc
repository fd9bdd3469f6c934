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

}  // namespace
}  // namespace splash::sim
