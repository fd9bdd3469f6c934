#include "tracking/detector.h"

#include <gtest/gtest.h>

#include <omp.h>
#include <algorithm>

#include <cmath>
#include <random>

#include "tracking/renderer.h"
#include "tracking/spot_test_util.h"

namespace splash::tracking {
namespace {

using testing::RunSpots;
using testing::SpotResult;
using testing::SpotScene;

constexpr double kPositionRmsTolPx = 0.03;  // issue 4: isolated spots at SNR 20
constexpr double kLockingTol = 0.03;        // fraction of fractional parts in [0.25, 0.75)

// Cramer-Rao bound of a Gaussian spot's position (per coordinate) with white pixel noise sd
// `noise` and peak a: the Fisher information is pi a^2 / (2 noise^2) whatever the width.
double SpotCrb(double noise, double a) { return std::sqrt(2 / M_PI) * noise / a; }

TEST(DetectorTest, IsolatedSpotsReachTheCramerRaoBoundWithoutPixelLocking) {
  // SNR = peak / read-noise sd (renderer.h); shot and 8-bit quantisation noise come on top.
  SpotResult r = RunSpots(20, 3, 4);  // 1296 spots, 2592 coordinates
  EXPECT_EQ(r.found, r.placed);
  const double a = 0.6, read = a / 20;
  const double noise = std::sqrt(read * read + a / 4000 + 1.0 / (255.0 * 255 * 12));
  // r.rms is the rms of the 2D distance: sqrt(2) times the per-coordinate error.
  EXPECT_LE(r.rms / std::sqrt(2.0), 1.15 * SpotCrb(noise, a));
  EXPECT_NEAR(r.locking, 0.5, kLockingTol);
}

TEST(DetectorTest, IsolatedSpotsAtSnr50AreWithinThreeHundredthsOfAPixel) {
  SpotResult r = RunSpots(50, 4, 2);
  EXPECT_EQ(r.found, r.placed);
  EXPECT_LE(r.rms, kPositionRmsTolPx);  // 2D distance, so each coordinate is below 0.021 px
  EXPECT_NEAR(r.locking, 0.5, 0.04);
}

TEST(DetectorTest, StreakLengthAndAngleFromMoments) {
  SceneOptions o = SpotScene(20, false);
  o.sand.drag = false;
  o.sand.g = 1e-9;  // a straight streak
  o.camera.exposure_s = 400e-6;
  Renderer r(o);
  FlightModel m(o);
  const double speed = 3.0, angle = 30.0 * M_PI / 180;  // 20 px streak
  Grain g;
  g.d_p = 230e-6;
  g.state.x = 200.3 * o.camera.pixel_size_m;
  g.state.z = (o.camera.bed_row_px - 180.6) * o.camera.pixel_size_m;
  g.state.vx = speed * std::cos(angle);
  g.state.vz = speed * std::sin(angle);
  cv::Mat frame = r.RenderSignal({g}, m);
  DetectorOptions d;
  d.spot_sigma_px = 1.3;
  auto dets = DetectGrains(frame, r.background(), 0, d);
  ASSERT_EQ(dets.size(), 1u) << "one detection per streak";
  const double length = speed * o.camera.exposure_s / o.camera.pixel_size_m;
  EXPECT_NEAR(dets[0].streak_length / length, 1.0, 0.05);
  // Image angle from +x towards +y (down): -30 degrees.
  EXPECT_NEAR(dets[0].streak_angle, -30.0, 2.0);
  EXPECT_NEAR(dets[0].x, 200.3, 0.1);
  EXPECT_NEAR(dets[0].y, 180.6, 0.1);
}

TEST(DetectorTest, NoiseFreeSpotIsExact) {
  SceneOptions o = SpotScene(20, false);
  Renderer r(o);
  FlightModel m(o);
  Grain g;
  g.d_p = 230e-6;
  g.state.x = 100.37 * o.camera.pixel_size_m;
  g.state.z = (o.camera.bed_row_px - 50.81) * o.camera.pixel_size_m;
  auto dets = DetectGrains(r.RenderSignal({g}, m), r.background(), 0, DetectorOptions{});
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_NEAR(dets[0].x, 100.37, 1e-3);
  EXPECT_NEAR(dets[0].y, 50.81, 1e-3);
  EXPECT_NEAR(dets[0].sigma_fit, r.SpotSigmaPx(230e-6), 1e-3);
}

TEST(DetectorTest, IdenticalForOneAndTwoThreads) {
  SceneOptions o = SpotScene(20, true);
  Renderer r(o);
  FlightModel m(o);
  std::vector<Grain> grains;
  for (int k = 0; k < 100; ++k) {
    Grain g;
    g.d_p = 230e-6;
    g.state.x = (30 + 34 * (k % 10) + 0.1 * k / 10.0) * o.camera.pixel_size_m;
    g.state.z = (o.camera.bed_row_px - 30 - 34 * (k / 10)) * o.camera.pixel_size_m;
    grains.push_back(g);
  }
  cv::Mat frame;
  r.Finish(r.RenderSignal(grains, m), 0).convertTo(frame, CV_32F, 1.0 / 255);
  omp_set_num_threads(1);
  auto a = DetectGrains(frame, r.background(), 0, DetectorOptions{});
  omp_set_num_threads(2);
  auto b = DetectGrains(frame, r.background(), 0, DetectorOptions{});
  ASSERT_EQ(a.size(), b.size());
  ASSERT_EQ(a.size(), 100u);
  for (size_t k = 0; k < a.size(); ++k) {
    EXPECT_EQ(a[k].x, b[k].x);
    EXPECT_EQ(a[k].y, b[k].y);
    EXPECT_EQ(a[k].mass, b[k].mass);
  }
}

TEST(DetectorTest, EmptyFrameGivesNoDetections) {
  cv::Mat flat(100, 100, CV_32F, cv::Scalar(0.1));
  cv::Mat noise(100, 100, CV_32F);
  cv::randn(noise, 0, 0.01);
  auto dets = DetectGrains(flat + noise, flat, 0, DetectorOptions{});
  EXPECT_TRUE(dets.empty());
  EXPECT_EQ(DetectionsTable(dets).num_rows(), 0u);
}

TEST(DetectorTest, BackgroundModelIsTheTemporalMedian) {
  BackgroundModel bg(5, 1);
  for (float v : {0.1f, 0.9f, 0.2f, 0.3f, 0.8f}) bg.Add(cv::Mat(4, 4, CV_32F, cv::Scalar(v)));
  EXPECT_FLOAT_EQ(bg.Current().at<float>(2, 2), 0.3f);
  bg.Add(cv::Mat(4, 4, CV_32F, cv::Scalar(0.05f)));  // replaces the oldest (0.1)
  EXPECT_FLOAT_EQ(bg.Current().at<float>(0, 0), 0.3f);
}

// The sorting-network median equals std::nth_element's (upper) median pixel by pixel, for odd
// and even windows, while the window fills, and on a width that is not a multiple of the block.
TEST(DetectorTest, BackgroundMedianMatchesNthElementPerPixel) {
  for (int window : {15, 8}) {
    BackgroundModel bg(window, 1);
    std::vector<cv::Mat> frames;
    cv::RNG rng(window);
    for (int f = 0; f < window + 3; ++f) {
      cv::Mat m(7, 150, CV_32F);
      rng.fill(m, cv::RNG::UNIFORM, 0.0, 1.0);
      frames.push_back(m);
      bg.Add(m);
      const int first = std::max(0, static_cast<int>(frames.size()) - window);
      const cv::Mat& med = bg.Current();
      for (int r = 0; r < m.rows; ++r) {
        for (int c = 0; c < m.cols; ++c) {
          std::vector<float> v;
          for (size_t k = first; k < frames.size(); ++k) v.push_back(frames[k].at<float>(r, c));
          std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
          ASSERT_EQ(med.at<float>(r, c), v[v.size() / 2])
              << window << " " << f << " " << r << " " << c;
        }
      }
    }
  }
}

TEST(DetectorTest, OptionsValidateNamesField) {
  DetectorOptions d;
  d.spot_sigma_px = 0;
  auto st = d.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("detect.spot_sigma_px"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
