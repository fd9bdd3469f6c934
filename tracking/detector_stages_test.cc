#include "tracking/detector_stages.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include <cmath>
#include <random>
#include <tuple>
#include <vector>

#include "tracking/segment_geometry.h"

namespace splash::tracking::detector_internal {
namespace {

constexpr double kExactPx = 1e-3;  // noise-free images: the fits' positions to this

// Adds a Gaussian spot (peak `amp`, sigma `sig` px) centred at (x, y) to `img` (CV_32F).
void AddSpot(cv::Mat* img, double x, double y, double amp, double sig) {
  for (int r = 0; r < img->rows; ++r) {
    for (int c = 0; c < img->cols; ++c) {
      img->at<float>(r, c) += static_cast<float>(
          amp * std::exp(-((c - x) * (c - x) + (r - y) * (r - y)) / (2 * sig * sig)));
    }
  }
}

cv::Mat Blank(int rows = 80, int cols = 100) { return cv::Mat(rows, cols, CV_32F, cv::Scalar(0)); }

// One strong candidate at pixel (row, col), without hints or neighbours.
Candidates OneCandidate(int row, int col) {
  Candidates c;
  c.pos = {{row, col}};
  c.hint_len = c.hint_angle = {0};
  c.is_weak = {0};
  c.separate.assign(1, {});
  return c;
}

TEST(DetectorStagesTest, MadNoiseOfGaussianNoiseIsItsSigma) {
  cv::Mat img = Blank(256, 256);
  std::mt19937 rng(3);
  std::normal_distribution<float> n(0.2f, 0.01f);
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) img.at<float>(r, c) = n(rng);
  }
  std::vector<float> sample;
  double median = 0;
  const double sigma = MadNoise(img, 1, &sample, &median);
  EXPECT_NEAR(sigma, 0.01, 3e-4);  // the MAD's standard error at 65 536 values: ~0.3 %
  EXPECT_NEAR(median, 0.2, 1e-3);
  // A flat image has no noise: the floor.
  EXPECT_DOUBLE_EQ(MadNoise(Blank(), 1, &sample, nullptr), 1e-6);
}

TEST(DetectorStagesTest, MaximaAreTheSpotsPixelsInRasterOrder) {
  cv::Mat img = Blank();
  AddSpot(&img, 70.2, 20.4, 0.5, 1.5);   // nearest pixel (row 20, col 70)
  AddSpot(&img, 30.0, 60.0, 0.3, 1.5);   // (60, 30)
  AddSpot(&img, 10.0, 40.0, 0.01, 1.5);  // below the threshold
  std::vector<std::pair<int, int>> c;
  MaximaCandidates(img, 0.1f, 2, 0, &c);
  ASSERT_EQ(c.size(), 2u);
  EXPECT_EQ(c[0], std::make_pair(20, 70));
  EXPECT_EQ(c[1], std::make_pair(60, 30));
  // Spots within 3 px of the frame edge are cut by a margin of 3, kept by 0.
  cv::Mat edge = Blank();
  AddSpot(&edge, 1.0, 40.0, 0.5, 1.5);
  c.clear();
  MaximaCandidates(edge, 0.1f, 3, 0, &c);
  EXPECT_TRUE(c.empty());
  MaximaCandidates(edge, 0.1f, 0, 0, &c);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], std::make_pair(40, 1));
}

TEST(DetectorStagesTest, SeparationKeepsTheBrighterOfTwoMaxima) {
  cv::Mat img = Blank();
  AddSpot(&img, 40, 40, 0.3, 1.0);
  AddSpot(&img, 45, 40, 0.5, 1.0);  // 5 px apart, brighter
  std::vector<std::pair<int, int>> c;
  MaximaCandidates(img, 0.1f, 2, 0, &c);
  EXPECT_EQ(c.size(), 2u);
  c.clear();
  MaximaCandidates(img, 0.1f, 2, 6.0, &c);
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], std::make_pair(40, 45));
}

TEST(DetectorStagesTest, TwoSpotsWithAValleyAreSeparateAndARidgeIsNot) {
  Candidates c;
  cv::Mat spots = Blank();
  AddSpot(&spots, 40, 40, 0.5, 1.2);
  AddSpot(&spots, 46, 40, 0.5, 1.2);  // the image between them dips to ~0.04
  c.pos = {{40, 40}, {40, 46}};
  c.is_weak.assign(2, 0);
  FindSeparate(spots, 0.7, 4, &c);
  EXPECT_EQ(c.separate[0], std::vector<int>{1});
  EXPECT_EQ(c.separate[1], std::vector<int>{0});
  // Along one ridge (a line of spots 1 px apart) the image stays high between its ends.
  cv::Mat ridge = Blank();
  for (int k = 0; k <= 6; ++k) AddSpot(&ridge, 40 + k, 40, 0.5, 1.2);
  FindSeparate(ridge, 0.7, 4, &c);
  EXPECT_TRUE(c.separate[0].empty());
  EXPECT_TRUE(c.separate[1].empty());
  // A strong candidate takes no weak one as separate; the weak one takes it.
  c.is_weak = {0, 1};
  FindSeparate(spots, 0.7, 4, &c);
  EXPECT_TRUE(c.separate[0].empty());
  EXPECT_EQ(c.separate[1], std::vector<int>{0});
}

TEST(DetectorStagesTest, MarkWeakFlagsCandidatesBelowTheThreshold) {
  cv::Mat img = Blank();
  AddSpot(&img, 20, 20, 0.5, 1.2);
  AddSpot(&img, 60, 20, 0.2, 1.2);
  Candidates c;
  c.pos = {{20, 20}, {20, 60}};
  DetectorOptions o;
  MarkWeak(img, 0.3, o, &c);  // weak_threshold_sigma 0: none weak
  EXPECT_EQ(c.is_weak, (std::vector<char>{0, 0}));
  o.weak_threshold_sigma = 3;
  MarkWeak(img, 0.3, o, &c);
  EXPECT_EQ(c.is_weak, (std::vector<char>{0, 1}));
}

// The refiner on a noise-free spot off the pixel grid: the Gaussian fit's centre and width.
TEST(DetectorStagesTest, RefinerFitsANoiseFreeSpotExactly) {
  cv::Mat img = Blank(), smooth;
  AddSpot(&img, 50.37, 30.81, 0.4, 1.3);
  DetectorOptions o;
  o.spot_sigma_px = 1.3;
  cv::GaussianBlur(img, smooth, cv::Size(0, 0), o.spot_sigma_px);
  const Candidates c = OneCandidate(31, 50);
  FrameNoise noise{0, 1e-3, 1e-3};
  const int radius = FitRadius(o);
  EXPECT_EQ(radius, 4);  // round(2.5 x 1.3) + 1
  const CandidateRefiner refiner(img, img, smooth, noise, c, o, 7, radius, radius);
  Detection d[2];
  bool poor = true;
  ASSERT_EQ(refiner.Refine(0, d, true, false, &poor), 1);
  EXPECT_FALSE(poor);
  EXPECT_EQ(d[0].frame, 7);
  EXPECT_NEAR(d[0].x, 50.37, kExactPx);
  EXPECT_NEAR(d[0].y, 30.81, kExactPx);
  EXPECT_NEAR(d[0].sigma_fit, 1.3, kExactPx);
  EXPECT_NEAR(d[0].amplitude, 0.4, kExactPx);
  EXPECT_EQ(d[0].streak_length, 0);
}

// A noise-free streak (a row of closely spaced spots): measured as a streak, its length and
// angle from the streak fit.
TEST(DetectorStagesTest, RefinerMeasuresAStreaksLengthAndAngle) {
  cv::Mat img = Blank(), smooth;
  const double x0 = 50.2, y0 = 40.3, len = 12, th = 30 * M_PI / 180;
  for (int k = 0; k <= 120; ++k) {
    const double t = -0.5 * len + len * k / 120.0;
    AddSpot(&img, x0 + t * std::cos(th), y0 + t * std::sin(th), 0.4 / 12, 1.2);
  }
  DetectorOptions o;
  o.spot_sigma_px = 1.2;
  cv::GaussianBlur(img, smooth, cv::Size(0, 0), o.spot_sigma_px);
  const Candidates c = OneCandidate(40, 50);
  const int radius = FitRadius(o);
  const CandidateRefiner refiner(img, img, smooth, FrameNoise{0, 1e-4, 1e-4}, c, o, 0, radius,
                                 radius);
  Detection d[2];
  ASSERT_EQ(refiner.Refine(0, d, true, false, nullptr), 1);
  EXPECT_NEAR(d[0].x, x0, 0.05);
  EXPECT_NEAR(d[0].y, y0, 0.05);
  EXPECT_NEAR(d[0].streak_length, len, 0.3);
  EXPECT_NEAR(d[0].streak_angle, 30, 0.5);
}

Detection At(double x, double y, double len = 0, double angle_deg = 0, double signal = 1) {
  Detection d;
  std::tie(d.x, d.y, d.streak_length, d.streak_angle, d.signal) =
      std::make_tuple(x, y, len, angle_deg, signal);
  return d;
}

TEST(DetectorStagesTest, SuppressionKeepsOneDetectionPerStreak) {
  DetectorOptions o;
  // Candidate 0: a streak along x from 40 to 60; candidate 1 a maximum on it (dimmer); candidate
  // 2 a spot beside it (8 px off its axis); output sorted by y, then x.
  std::vector<std::array<Detection, 2>> refined(3);
  refined[0][0] = At(50, 30, 20, 0, 0.9);
  refined[1][0] = At(57, 30.5, 0, 0, 0.5);
  refined[2][0] = At(52, 22, 0, 0, 0.4);
  const std::vector<char> count = {1, 1, 1}, weak = {0, 0, 0};
  const std::vector<Detection> kept = SuppressDuplicates(refined, count, weak, o, 4);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_DOUBLE_EQ(kept[0].y, 22);
  EXPECT_DOUBLE_EQ(kept[1].x, 50);
  EXPECT_DOUBLE_EQ(kept[1].streak_length, 20);
}

TEST(DetectorStagesTest, SplitStreaksComeFirstAndNeverSuppressEachOther) {
  DetectorOptions o;
  std::vector<std::array<Detection, 2>> refined(2);
  // Candidate 0: one bright single streak over the image that candidate 1 split into two
  // crossing streaks (centres 1 px apart).
  refined[0][0] = At(50, 30, 16, 0, 0.9);
  refined[1][0] = At(50, 30, 14, 40, 0.6);
  refined[1][1] = At(51, 30, 14, -40, 0.5);
  const std::vector<char> count = {1, 2}, weak = {0, 0};
  const std::vector<Detection> kept = SuppressDuplicates(refined, count, weak, o, 4);
  ASSERT_EQ(kept.size(), 2u);
  EXPECT_DOUBLE_EQ(kept[0].streak_angle, 40);
  EXPECT_DOUBLE_EQ(kept[1].streak_angle, -40);
}

TEST(DetectorStagesTest, WeakDetectionsAreFlaggedAndComeAfterStrongOnes) {
  DetectorOptions o;
  std::vector<std::array<Detection, 2>> refined(2);
  refined[0][0] = At(50, 30, 0, 0, 0.9);  // weak, yet brighter
  refined[1][0] = At(51, 30, 0, 0, 0.2);  // strong: it is kept, the weak one suppressed
  const std::vector<char> count = {1, 1}, weak = {1, 0};
  const std::vector<Detection> kept = SuppressDuplicates(refined, count, weak, o, 4);
  ASSERT_EQ(kept.size(), 1u);
  EXPECT_DOUBLE_EQ(kept[0].x, 51);
  EXPECT_FALSE(kept[0].weak);
  EXPECT_TRUE(refined[0][0].weak);
}

TEST(DetectorStagesTest, StaticErrorIsTrackpys) {
  // Over the disc of radius 1 (5 pixels) sum x^2 = 2.
  EXPECT_DOUBLE_EQ(StaticError(0.1, 2.0, 1.0), 0.1 * std::sqrt(2.0) / 2.0);
  EXPECT_TRUE(std::isnan(StaticError(0.1, 0.0, 1.0)));
}

TEST(SegmentGeometryTest, DistanceAngleAndAxisDifference) {
  // Segment of half-length 5 along x: a point beside its middle, one beyond its end.
  EXPECT_DOUBLE_EQ(SegmentDistance2(2, 3, 1, 0, 5), 9);
  EXPECT_DOUBLE_EQ(SegmentDistance2(8, 4, 1, 0, 5), 25);
  EXPECT_NEAR(SegmentAngleDeg(M_PI * 0.75), -45, 1e-12);
  EXPECT_NEAR(SegmentAngleDeg(-M_PI / 2), 90, 1e-12);
  EXPECT_NEAR(AxisDifference(170, -5, 180), 5, 1e-12);
  EXPECT_NEAR(AxisDifference(10, 100, 180), 90, 1e-12);
  EXPECT_NEAR(AxisDifference(0.1, M_PI - 0.1, M_PI), 0.2, 1e-12);
}

}  // namespace
}  // namespace splash::tracking::detector_internal
