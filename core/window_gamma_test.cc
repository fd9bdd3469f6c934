#include "core/window_gamma.h"

#include <gtest/gtest.h>

namespace splash::core {
namespace {

TEST(WindowGamma, TheWindowIsOpenAtBothEnds) {
  EXPECT_FALSE(InGammaWindow(8));
  EXPECT_TRUE(InGammaWindow(8.000001));
  EXPECT_TRUE(InGammaWindow(13));
  EXPECT_FALSE(InGammaWindow(18));
  EXPECT_FALSE(InGammaWindow(NAN));
}

TEST(WindowGamma, EstimateFromMoments) {
  GammaMoments m;
  EXPECT_TRUE(std::isnan(m.Gamma(9.81)));
  for (double v : {1.0, -2.0, 0.5}) m.Add(v);
  // sum v^2 = 5.25, sum v^3 = 1 - 8 + 0.125 = -6.875: gamma = -(g/2) (-6.875 / 5.25).
  EXPECT_EQ(m.n, 3u);
  EXPECT_DOUBLE_EQ(m.Gamma(2), 6.875 / 5.25);
  GammaMoments w;
  w.AddMoments(5.25, -6.875);
  EXPECT_DOUBLE_EQ(w.Gamma(2), m.Gamma(2));
  EXPECT_EQ(w.n, 0u);
}

}  // namespace
}  // namespace splash::core
