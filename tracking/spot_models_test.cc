#include "tracking/spot_models.h"

#include "tracking/small_lm.h"

#include <ceres/tiny_solver.h>
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace splash::tracking {
namespace {

// Central differences of the residuals against the analytic Jacobian, at every pixel and
// parameter; the image is arbitrary (the Jacobian does not depend on it).
template <typename Cost>
void ExpectJacobianMatchesDifferences(const Cost& cost, std::vector<double> p, double tol) {
  const int n = cost.NumResiduals(), np = static_cast<int>(p.size());
  std::vector<double> r(n), jac(static_cast<size_t>(n) * np), rp(n), rm(n);
  ASSERT_TRUE(cost(p.data(), r.data(), jac.data()));
  double worst = 0;
  for (int q = 0; q < np; ++q) {
    const double h = 1e-6 * std::max(1.0, std::fabs(p[q]));
    std::vector<double> a = p, b = p;
    a[q] += h;
    b[q] -= h;
    ASSERT_TRUE(cost(a.data(), rp.data(), nullptr));
    ASSERT_TRUE(cost(b.data(), rm.data(), nullptr));
    for (int i = 0; i < n; ++i) {
      const double fd = (rp[i] - rm[i]) / (2 * h);
      worst = std::max(worst, std::fabs(fd - jac[static_cast<size_t>(q) * n + i]));
    }
  }
  EXPECT_LT(worst, tol);
}

// Cody's erf against the C library's on a fine grid over [-8, 8] (every branch: |x| <= 0.46875,
// up to 4, beyond) and at the branch ends, and the Gaussian it returns against exp(-x^2) in long
// double; NaN stays NaN, +-inf give +-1 and a Gaussian of 0.
TEST(SpotModelsTest, ErfWithGaussianIsErfAndTheGaussian) {
  double worst = 0, worst_g = 0;
  auto check = [&](double x) {
    double g = -1;
    const double e = ErfWithGaussian(x, &g);
    worst = std::max(worst, std::fabs(e - std::erf(x)));
    const long double ref = std::exp(-static_cast<long double>(x) * x);
    if (ref > 1e-300L) worst_g = std::max(worst_g, static_cast<double>(std::fabs(g / ref - 1)));
  };
  for (int k = -80000; k <= 80000; ++k) check(k * 1e-4 + 1.234567e-6);
  for (double x :
       {0.0, 0.46875, std::nextafter(0.46875, 1.0), 4.0, std::nextafter(4.0, 5.0), 30.0}) {
    check(x);
    check(-x);
  }
  EXPECT_LT(worst, 5e-16);
  EXPECT_LT(worst_g, 1e-14);  // exp(-x^2) rounded from x^2: about x^2 ulp
  double g;
  EXPECT_EQ(ErfWithGaussian(40, &g), 1.0);
  EXPECT_EQ(ErfWithGaussian(-40, &g), -1.0);
  EXPECT_EQ(ErfWithGaussian(0, &g), 0.0);
  EXPECT_EQ(g, 1.0);
  EXPECT_EQ(ErfWithGaussian(INFINITY, &g), 1.0);
  EXPECT_EQ(g, 0.0);
  EXPECT_EQ(ErfWithGaussian(-INFINITY, &g), -1.0);
  EXPECT_TRUE(std::isnan(ErfWithGaussian(NAN, &g)));
}

TEST(SpotModelsTest, SpotJacobianIsTheDerivative) {
  cv::Mat img(15, 15, CV_32F, cv::Scalar(0.1));
  ExpectJacobianMatchesDifferences(GaussianSpotCost(&img, 0, 0, 15, 15), {7.3, 6.8, 0.6, 1.4, 0.02},
                                   1e-7);
}

std::vector<StreakPixel> Pixels(int w, int h, double value) {
  std::vector<StreakPixel> px;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c)
      px.push_back({static_cast<double>(c), static_cast<double>(r), value});
  }
  return px;
}

TEST(SpotModelsTest, StreakJacobianIsTheDerivative) {
  const std::vector<StreakPixel> px = Pixels(31, 31, 0.1);
  for (double theta : {0.0, 0.52, -1.3, 2.9}) {
    ExpectJacobianMatchesDifferences(GaussianStreakCost(&px),
                                     {15.4, 14.7, 0.5, 1.6, 11.0, theta, 0.01}, 1e-7);
  }
}

// The pair model is the sum of two single streaks of the same width over one background, and
// its Jacobian is the derivative.
TEST(SpotModelsTest, StreakPairIsTwoStreaksAndItsJacobianIsTheDerivative) {
  const std::vector<StreakPixel> px = Pixels(31, 31, 0.1);
  const std::vector<double> p = {12.2, 14.1, 0.5, 9.0, -0.1, 19.6, 17.3, 0.8, 6.5, 0.3, 1.4, 0.02};
  ExpectJacobianMatchesDifferences(GaussianStreakPairCost(&px), p, 1e-7);
  std::vector<double> r(px.size()), r1(px.size()), r2(px.size());
  const double one[7] = {p[0], p[1], p[2], p[10], p[3], p[4], p[11]};
  const double two[7] = {p[5], p[6], p[7], p[10], p[8], p[9], 0.0};
  ASSERT_TRUE(GaussianStreakPairCost(&px)(p.data(), r.data(), nullptr));
  ASSERT_TRUE(GaussianStreakCost(&px)(one, r1.data(), nullptr));
  ASSERT_TRUE(GaussianStreakCost(&px)(two, r2.data(), nullptr));
  double worst = 0;
  for (size_t i = 0; i < px.size(); ++i) {  // (m1 + b - v) + (m2 - v) + v = m1 + m2 + b - v
    worst = std::max(worst, std::fabs(r[i] - (r1[i] + r2[i] + px[i].v)));
  }
  EXPECT_LT(worst, 1e-12);
}

// The flat streak is the pair of half-amplitude streaks at +-a = +-s (1 - cos t)/2 across its
// axis, a = 0 is the Gaussian streak, it never dips between its halves, and its Jacobian is the
// derivative.
TEST(SpotModelsTest, FlatStreakIsTwoHalfStreaksWithoutAValley) {
  const std::vector<StreakPixel> px = Pixels(31, 31, 0.1);
  for (double theta : {0.0, 0.52, -1.3, 2.9}) {
    for (double t : {0.4, 1.6, 2.8}) {
      ExpectJacobianMatchesDifferences(FlatStreakCost(&px),
                                       {15.4, 14.7, 0.5, 1.6, 11.0, theta, 0.01, t}, 1e-7);
    }
  }
  const double s = 1.6, theta = 0.52, t = 1.9, a = FlatStreakCost::Offset(s, t);
  EXPECT_NEAR(a, 0.5 * s * (1 - std::cos(t)), 1e-15);
  const double flat[8] = {15.4, 14.7, 0.5, s, 11.0, theta, 0.01, t};
  const double pair[12] = {15.4 - a * std::sin(theta),
                           14.7 + a * std::cos(theta),
                           0.25,
                           11.0,
                           theta,
                           15.4 + a * std::sin(theta),
                           14.7 - a * std::cos(theta),
                           0.25,
                           11.0,
                           theta,
                           s,
                           0.01};
  std::vector<double> r(px.size()), r2(px.size());
  ASSERT_TRUE(FlatStreakCost(&px)(flat, r.data(), nullptr));
  ASSERT_TRUE(GaussianStreakPairCost(&px)(pair, r2.data(), nullptr));
  double worst = 0;
  for (size_t i = 0; i < px.size(); ++i) worst = std::max(worst, std::fabs(r[i] - r2[i]));
  EXPECT_LT(worst, 1e-12);
  // t = 0: the Gaussian streak of peak A.
  const double zero[8] = {15.4, 14.7, 0.5, s, 11.0, theta, 0.01, 0.0};
  const double single[7] = {15.4, 14.7, 0.5, s, 11.0, theta, 0.01};
  ASSERT_TRUE(FlatStreakCost(&px)(zero, r.data(), nullptr));
  ASSERT_TRUE(GaussianStreakCost(&px)(single, r2.data(), nullptr));
  worst = 0;
  for (size_t i = 0; i < px.size(); ++i) worst = std::max(worst, std::fabs(r[i] - r2[i]));
  EXPECT_LT(worst, 1e-12);
  // No valley across the middle of the streak, even at the widest offset (t = pi: a = s): the
  // profile falls monotonically from the axis.
  const double widest[8] = {15.0, 15.0, 1.0, s, 11.0, 0.0, 0.0, M_PI};
  std::vector<StreakPixel> across;
  for (int k = 0; k <= 60; ++k) across.push_back({15.0, 15.0 + 0.1 * k, 0.0});
  std::vector<double> v(across.size());
  ASSERT_TRUE(FlatStreakCost(&across)(widest, v.data(), nullptr));
  for (size_t k = 1; k < v.size(); ++k) EXPECT_LE(v[k], v[k - 1] + 1e-15) << k;
}

// The flat pair is the sum of two flat streaks of one width over one background, and its
// Jacobian is the derivative.
TEST(SpotModelsTest, FlatStreakPairIsTwoFlatStreaks) {
  const std::vector<StreakPixel> px = Pixels(31, 31, 0.1);
  const std::vector<double> p = {12.2, 14.1, 0.5, 9.0, -0.1, 1.1, 19.6,
                                 17.3, 0.8,  6.5, 0.3, 2.2,  1.4, 0.02};
  ExpectJacobianMatchesDifferences(FlatStreakPairCost(&px), p, 1e-7);
  std::vector<double> r(px.size()), r1(px.size()), r2(px.size());
  const double one[8] = {p[0], p[1], p[2], p[12], p[3], p[4], p[13], p[5]};
  const double two[8] = {p[6], p[7], p[8], p[12], p[9], p[10], 0.0, p[11]};
  ASSERT_TRUE(FlatStreakPairCost(&px)(p.data(), r.data(), nullptr));
  ASSERT_TRUE(FlatStreakCost(&px)(one, r1.data(), nullptr));
  ASSERT_TRUE(FlatStreakCost(&px)(two, r2.data(), nullptr));
  double worst = 0;
  for (size_t i = 0; i < px.size(); ++i) {
    worst = std::max(worst, std::fabs(r[i] - (r1[i] + r2[i] + px[i].v)));
  }
  EXPECT_LT(worst, 1e-12);
}

// The streak model against its definition: a spot integrated along the segment (numerically,
// 4000 points), and its long-streak peak A + b at the centre.
TEST(SpotModelsTest, StreakIsTheIntegratedSpot) {
  const double x0 = 20.3, y0 = 18.9, a = 0.7, s = 1.3, len = 14.0, th = 0.4, b = 0.05;
  const std::vector<StreakPixel> px = Pixels(40, 40, 0.0);
  GaussianStreakCost cost(&px);
  const double p[7] = {x0, y0, a, s, len, th, b};
  std::vector<double> r(px.size());
  ASSERT_TRUE(cost(p, r.data(), nullptr));
  double worst = 0;
  for (size_t i = 0; i < px.size(); ++i) {
    double sum = 0;
    const int k = 4000;
    for (int j = 0; j < k; ++j) {
      const double t = len * ((j + 0.5) / k - 0.5);
      const double dx = px[i].x - (x0 + t * std::cos(th)), dy = px[i].y - (y0 + t * std::sin(th));
      sum += std::exp(-(dx * dx + dy * dy) / (2 * s * s));
    }
    // A spot of unit peak integrated along L, per unit length, has peak 1 / (sqrt(2 pi) s).
    const double expect = a * sum * (len / k) / (std::sqrt(2 * M_PI) * s) + b;
    worst = std::max(worst, std::fabs(r[i] - expect));
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_NEAR(r[std::lround(y0) * 40 + std::lround(x0)], a + b, 0.05);  // near the centre pixel
}

}  // namespace
}  // namespace splash::tracking

namespace splash::tracking {
namespace {

// SolveSmallLm (the normal equations summed pixel by pixel) finds TinySolver's minimum of the
// same spot cost: a noisy spot, from the same start, with and without a mask.
TEST(SpotModelsTest, SmallLmFindsTinySolversMinimum) {
  cv::Mat img(13, 13, CV_32F);
  cv::RNG rng(5);
  rng.fill(img, cv::RNG::NORMAL, 0.0, 0.02);
  for (int r = 0; r < 13; ++r) {
    for (int c = 0; c < 13; ++c) {
      img.at<float>(r, c) += static_cast<float>(
          0.02 + 0.5 * std::exp(-((c - 6.3) * (c - 6.3) + (r - 5.8) * (r - 5.8)) / (2 * 1.69)));
    }
  }
  std::vector<unsigned char> mask(13 * 13, 1);
  for (int k = 0; k < 13; ++k) mask[k] = 0;  // the top row is a neighbour's
  const std::vector<unsigned char>* none = nullptr;
  const std::vector<unsigned char>* some = &mask;
  for (const std::vector<unsigned char>* m : {none, some}) {
    const GaussianSpotCost cost(&img, 0, 0, 13, 13, m);
    double a[5] = {6, 6, 0.4, 1.2, 0}, b[5] = {6, 6, 0.4, 1.2, 0};
    ceres::TinySolver<GaussianSpotCost> tiny;
    tiny.options.function_tolerance = 1e-14;
    tiny.options.max_num_iterations = 100;
    Eigen::Matrix<double, 5, 1> pv(a);
    tiny.Solve(cost, &pv);
    SmallLmOptions o;
    o.function_tolerance = 1e-14;
    o.max_num_iterations = 100;
    const double c = SolveSmallLm(cost, o, b);
    for (int i = 0; i < 5; ++i) EXPECT_NEAR(b[i], pv[i], 1e-7) << i;
    EXPECT_NEAR(c, tiny.summary.final_cost, 1e-12);
    EXPECT_NEAR(b[0], 6.3, 0.05);
  }
}

}  // namespace
}  // namespace splash::tracking
