#include "tracking/velocity_fit.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

namespace splash::tracking {
namespace {

TEST(VelocityFitTest, RecoversAQuadraticExactly) {
  Track t;
  for (int f = 0; f < 12; ++f) {
    if (f == 6) continue;  // a gap: fits use the real frame numbers
    t.points.push_back({f, f, 3.0 + 2.0 * f + 0.1 * f * f, 50.0 - 1.5 * f + 0.025 * f * f});
  }
  auto fit = FitTrack(t, VelocityFitOptions{});
  ASSERT_EQ(fit.size(), t.points.size());
  for (const FittedPoint& p : fit) {
    EXPECT_NEAR(p.vx, 2.0 + 0.2 * p.frame, 1e-9);
    EXPECT_NEAR(p.vy, -1.5 + 0.05 * p.frame, 1e-9);
    EXPECT_NEAR(p.ay, 0.05, 1e-9);
    EXPECT_NEAR(p.residual_rms, 0, 1e-9);
  }
  EXPECT_TRUE(fit.front().at_end);
  EXPECT_FALSE(fit[5].at_end);
  EXPECT_TRUE(FitTrack(Track{0, {{0, 0, 1, 1}, {1, 1, 2, 2}}}, VelocityFitOptions{}).empty());
}

TEST(VelocityFitTest, UncertaintyFollowsTheResiduals) {
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0, 0.2);
  double mean_sigma = 0, err2 = 0;
  int n = 0;
  for (int trial = 0; trial < 400; ++trial) {
    Track t;
    for (int f = 0; f < 7; ++f) t.points.push_back({f, f, 1.0 * f + noise(rng), noise(rng)});
    auto fit = FitTrack(t, VelocityFitOptions{});
    mean_sigma += fit[3].sigma_vx;
    err2 += (fit[3].vx - 1.0) * (fit[3].vx - 1.0);
    ++n;
  }
  // The reported sigma matches the actual scatter of the velocity estimate within 10 %.
  EXPECT_NEAR((mean_sigma / n) / std::sqrt(err2 / n), 1.0, 0.1);
}

// Short tracks fitted whole with a known acceleration: a ballistic 3-point track (with a gap)
// gives its velocity exactly at every point, the known acceleration, and no residual; a 4-point
// one with noise gives the same velocity sd at its end points as in its middle, as the reported
// sigma says.
TEST(VelocityFitTest, ShortTracksUseTheKnownAcceleration) {
  VelocityFitOptions o;
  o.short_track_points = 5;
  o.known_ay_px = 0.3;
  Track t;
  for (int f : {4, 5, 7}) {
    const double tau = f - 4;
    t.points.push_back({f, f, 10.0 + 40.0 * tau, 200.0 - 20.0 * tau + 0.15 * tau * tau});
  }
  auto fit = FitTrack(t, o);
  ASSERT_EQ(fit.size(), 3u);
  for (const FittedPoint& p : fit) {
    const double tau = p.frame - 4;
    EXPECT_NEAR(p.vx, 40.0, 1e-9);
    EXPECT_NEAR(p.vy, -20.0 + 0.3 * tau, 1e-9);
    EXPECT_EQ(p.ax, 0);
    EXPECT_EQ(p.ay, 0.3);
    EXPECT_NEAR(p.residual_rms, 0, 1e-9);
  }
  EXPECT_TRUE(fit.front().at_end);
  EXPECT_FALSE(fit[1].at_end);
  EXPECT_TRUE(fit.back().at_end);
  // Two points: velocity from their difference (with the known acceleration).
  auto two = FitTrack(Track{0, {{0, 0, 1, 1}, {1, 1, 3, 1.15}}}, o);
  ASSERT_EQ(two.size(), 2u);
  EXPECT_NEAR(two[0].vx, 2, 1e-12);
  EXPECT_NEAR(two[0].vy, 0, 1e-12);
  // Five points: the quadratic windows as before.
  o.short_track_points = 5;
  Track five;
  for (int f = 0; f < 5; ++f) five.points.push_back({f, f, 1.0 * f, 0.5 * f * f});
  for (const FittedPoint& p : FitTrack(five, o)) EXPECT_NEAR(p.ay, 1.0, 1e-9);
  // Noise: end points scatter as much as the middle ones, and the sigma follows.
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0, 0.3);
  double e_end = 0, e_mid = 0, sig = 0;
  const int trials = 3000;
  for (int trial = 0; trial < trials; ++trial) {
    Track n4;
    for (int f = 0; f < 4; ++f) {
      n4.points.push_back({f, f, 5.0 * f + noise(rng), 0.15 * f * f + noise(rng)});
    }
    auto nf = FitTrack(n4, o);
    e_end += std::pow(nf[0].vx - 5, 2);
    e_mid += std::pow(nf[1].vx - 5, 2);
    sig += nf[0].sigma_vx;
  }
  // The linear fit's slope sd: 0.3 / sqrt(sum (tau - mean)^2) = 0.3 / sqrt(5).
  EXPECT_NEAR(std::sqrt(e_end / trials), 0.3 / std::sqrt(5.0), 0.01);
  EXPECT_NEAR(std::sqrt(e_mid / trials), std::sqrt(e_end / trials), 1e-9);
  EXPECT_NEAR((sig / trials) / (0.3 / std::sqrt(5.0)), 1.0, 0.1);
  VelocityFitOptions bad;
  bad.short_track_points = -1;
  EXPECT_FALSE(bad.Validate().has_value());
}

// At a track end the velocity is the fitted quadratic's slope off the window's centre; the
// longer end window (15 points) brings its scatter down to the analytic ratio of the two
// windows, sqrt(0.0511 / 0.4643) = 0.33 at the end point, and the reported sigma follows it.
TEST(VelocityFitTest, LongerEndWindowNarrowsTheEndPointVelocity) {
  auto end_scatter = [](int end_window, double* reported) {
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0, 0.2);
    VelocityFitOptions o;
    o.end_window = end_window;
    double err2 = 0, sigma = 0;
    const int trials = 2000;
    for (int trial = 0; trial < trials; ++trial) {
      Track t;
      for (int f = 0; f < 20; ++f) {
        t.points.push_back({f, f, 2.0 * f + 0.05 * f * f + noise(rng), noise(rng)});
      }
      const std::vector<FittedPoint> fit = FitTrack(t, o);
      err2 += std::pow(fit.front().vx - 2.0, 2);
      sigma += fit.front().sigma_vx;
      EXPECT_TRUE(fit.front().at_end);
    }
    *reported = sigma / trials;
    return std::sqrt(err2 / trials);
  };
  double sigma7 = 0, sigma15 = 0;
  const double rms7 = end_scatter(7, &sigma7), rms15 = end_scatter(15, &sigma15);
  EXPECT_NEAR(rms7, 0.2 * std::sqrt(0.4643), 0.05 * 0.2 * std::sqrt(0.4643));
  EXPECT_NEAR(rms15 / rms7, std::sqrt(0.0511 / 0.4643), 0.03);
  EXPECT_NEAR(sigma15 / rms15, 1.0, 0.1);
  VelocityFitOptions bad;
  bad.end_window = bad.window - 1;
  EXPECT_FALSE(bad.Validate().has_value());
}

// The detection grid covers the bounding box of each frame's detections: a single grain whose
// prediction lands off that box edge (negative coordinates, far from the others) still links,
// and a frame with one detection or none is handled.
}  // namespace
}  // namespace splash::tracking
