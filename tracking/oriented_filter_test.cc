#include "tracking/oriented_filter.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <random>

#include "tracking/detector.h"

namespace splash::tracking {
namespace {

// Median and robust sd (1.4826 MAD) of every pixel, as the detector measures the smoothed image.
void RobustLevel(const cv::Mat& img, double* median, double* sd) {
  std::vector<float> v(img.begin<float>(), img.end<float>());
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  *median = *mid;
  for (float& x : v) x = std::fabs(x - static_cast<float>(*median));
  std::nth_element(v.begin(), mid, v.end());
  *sd = 1.4826 * *mid;
}

// White noise of sd 1 (n x n px, `seed`) smoothed by a Gaussian of `sigma` px.
cv::Mat SmoothedNoise(int n, double sigma, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, 1);
  cv::Mat img(n, n, CV_32F);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) img.at<float>(r, c) = noise(rng);
  }
  cv::Mat smooth;
  cv::GaussianBlur(img, smooth, cv::Size(0, 0), sigma);
  return smooth;
}

TEST(OrientedFilter, LengthsDoubleFromFourSpotSigmasToTheLongest) {
  std::vector<double> l = OrientedLengths(1.5, 30);
  ASSERT_EQ(l.size(), 3u);  // 6, 12, 24; 30 is within sqrt(2) of 24
  EXPECT_DOUBLE_EQ(l[0], 6);
  EXPECT_DOUBLE_EQ(l[2], 24);
  l = OrientedLengths(1.5, 40);
  ASSERT_EQ(l.size(), 4u);
  EXPECT_DOUBLE_EQ(l[3], 40);
  EXPECT_TRUE(OrientedLengths(1.5, 5).empty());  // shorter than 4 sigmas: no bank
}

// The segment mean's noise factor against a Monte-Carlo of smoothed white noise: the sd of the
// mean of a smoothed image along a horizontal segment, sampled one point per px.
TEST(OrientedFilter, SegmentNoiseFactorMatchesSmoothedWhiteNoise) {
  EXPECT_DOUBLE_EQ(SegmentNoiseFactor(1, 1, 1.2), 1);
  EXPECT_NEAR(SegmentNoiseFactor(16, 100, 1.2), 0.25, 1e-12);  // independent points: 1/sqrt(n)
  const double sigma = 1.5;
  const cv::Mat smooth = SmoothedNoise(512, sigma, 11);
  const cv::Mat& img = smooth;
  double v1 = 0, vm = 0;
  int n = 0;
  const int len = 12;
  for (int r = 8; r < img.rows - 8; r += 6) {
    for (int c = 8; c + len < img.cols - 8; c += 24) {
      double m = 0;
      for (int k = 0; k < len; ++k) m += smooth.at<float>(r, c + k);
      m /= len;
      vm += m * m;
      v1 += smooth.at<float>(r, c) * smooth.at<float>(r, c);
      ++n;
    }
  }
  EXPECT_NEAR(std::sqrt(vm / v1), SegmentNoiseFactor(len, 1, sigma), 0.05);
}

// A Gaussian streak (width sigma, length L, angle theta) of integrated matched-filter SNR `snr`
// against white noise of sd 1, drawn by sampling the segment finely.
cv::Mat StreakImage(int w, int h, double x0, double y0, double len, double angle_deg, double sigma,
                    double snr, unsigned seed) {
  cv::Mat img = cv::Mat::zeros(h, w, CV_32F);
  const double th = angle_deg * M_PI / 180;
  const int n = 400;
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      double v = 0;
      for (int i = 0; i < n; ++i) {
        const double s = -0.5 * len + len * (i + 0.5) / n;
        const double dx = c - (x0 + s * std::cos(th)), dy = r - (y0 + s * std::sin(th));
        v += std::exp(-(dx * dx + dy * dy) / (2 * sigma * sigma));
      }
      img.at<float>(r, c) = static_cast<float>(v / n);
    }
  }
  const double norm = std::sqrt(cv::sum(img.mul(img))[0]);
  img *= snr / norm;
  std::mt19937 rng(seed);
  std::normal_distribution<float> noise(0, 1);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) img.at<float>(r, c) += noise(rng);
  }
  return img;
}

TEST(OrientedFilter, FindsALongFaintStreakAtItsCentreLengthAndAngle) {
  // SNR 11 over a 24 px streak of width 1.2: the spot-smoothed peak stays near 4 noise sd, below
  // a threshold of 6; the oriented bank's best response lies near 9.
  const double sigma = 1.2;
  int found = 0, spot_found = 0, bank_found = 0;
  for (unsigned seed = 1; seed <= 10; ++seed) {
    const cv::Mat img = StreakImage(96, 64, 47.3, 31.6, 24, 30, sigma, 11, seed);
    cv::Mat smooth;
    cv::GaussianBlur(img, smooth, cv::Size(0, 0), sigma);
    OrientedBank bank{OrientedLengths(sigma, 24), 12, sigma};
    double med = 0, sd = 0;
    RobustLevel(smooth, &med, &sd);
    const std::vector<OrientedCandidate> c = OrientedCandidates(smooth, med, sd, bank, 6, 2);
    bool here = false;
    for (const OrientedCandidate& o : c) {
      if (std::hypot(o.col - 47.3, o.row - 31.6) < 3) {
        here = true;
        EXPECT_NEAR(o.angle_deg, 30, 15.1);
        EXPECT_GE(o.length_px, 9.6);
        EXPECT_GT(o.snr, 6);
      } else {
        // Other maxima along the streak may pass too (the detector's suppression merges them);
        // none off it.
        const double dx = o.col - 47.3, dy = o.row - 31.6, th = 30 * M_PI / 180;
        const double along = std::clamp(dx * std::cos(th) + dy * std::sin(th), -12.0, 12.0);
        EXPECT_LT(std::hypot(dx - along * std::cos(th), dy - along * std::sin(th)), 5)
            << "a candidate off the streak at " << o.col << ", " << o.row;
      }
    }
    found += here;
    // The detector's own spot threshold (median + 6 robust sd of the smoothed image).
    DetectorOptions d;
    d.spot_sigma_px = sigma;
    d.streaks = true;
    const cv::Mat zero = cv::Mat::zeros(img.size(), CV_32F);
    bool spot_here = false;
    for (const Detection& e : DetectGrains(img, zero, 0, d)) {
      spot_here = spot_here || (std::hypot(e.x - 47.3, e.y - 31.6) < 3 && e.streak_length > 12);
    }
    spot_found += spot_here;
    d.oriented_max_length_px = 24;
    for (const Detection& e : DetectGrains(img, zero, 0, d)) {
      if (std::hypot(e.x - 47.3, e.y - 31.6) < 3 && e.streak_length > 12) {
        ++bank_found;
        EXPECT_NEAR(e.streak_length, 24, 6) << seed;
        EXPECT_NEAR(e.streak_angle, 30, 10) << seed;
        break;
      }
    }
  }
  EXPECT_GE(found, 9);
  // With the bank the detector reports 6 of the 10 as streaks of about their length (the others
  // as shorter or round images, or not at all: the fit from the filter's start at SNR 11 is not
  // always sane); without it at most 2 are.
  EXPECT_GE(bank_found, 6);
  EXPECT_LE(spot_found, 2) << "the spot threshold alone";
}

TEST(OrientedFilter, NoiseAloneGivesNoCandidates) {
  const cv::Mat smooth = SmoothedNoise(256, 1.2, 7);
  OrientedBank bank{OrientedLengths(1.2, 30), 12, 1.2};
  double med = 0, sd = 0;
  RobustLevel(smooth, &med, &sd);
  EXPECT_TRUE(OrientedCandidates(smooth, med, sd, bank, 6, 2).empty());
}

TEST(OrientedFilter, OptionsAreValidated) {
  DetectorOptions d;
  d.oriented_max_length_px = -1;
  EXPECT_FALSE(d.Validate());
  d.oriented_max_length_px = 20;
  d.oriented_angles = 0;
  EXPECT_FALSE(d.Validate());
  d.oriented_angles = 12;
  EXPECT_TRUE(d.Validate());
}

}  // namespace
}  // namespace splash::tracking
