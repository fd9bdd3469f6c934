#include "tracking/detector.h"
#include "tracking/background.h"
#include "tracking/trackpy_locate.h"

#include <gtest/gtest.h>

#include <omp.h>
#include <algorithm>
#include <array>
#include <cstdio>

#include <cmath>
#include <random>

#include <opencv2/imgproc.hpp>

#include "synth/renderer.h"
#include "tracking/spot_test_util.h"

namespace splash::tracking {
namespace {

using testing::RunSpots;
using testing::SpotResult;
using testing::SpotScene;

constexpr double kPositionRmsTolPx = 0.03;  // isolated spots at SNR 20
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

TEST(DetectorTest, NoiseFreeSpotIsExact) {
  synth::SceneOptions o = SpotScene(20, false);
  synth::Renderer r(o);
  synth::FlightModel m(o);
  synth::Grain g;
  g.d_p = 230e-6;
  g.state.x = 100.37 * o.camera.pixel_size_m;
  g.state.z = (o.camera.bed_row_px - 50.81) * o.camera.pixel_size_m;
  auto dets = DetectGrains(r.RenderSignal({g}, m), r.background(), 0, DetectorOptions{});
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_NEAR(dets[0].x, 100.37, 1e-3);
  EXPECT_NEAR(dets[0].y, 50.81, 1e-3);
  EXPECT_NEAR(dets[0].sigma_fit, r.SpotSigmaPx(230e-6), 1e-3);
}

// Two touching spots (5.5 px apart, sigma 1.3 px, amplitudes 0.6 and 0.3, noise-free; their
// smoothed saddle is 0.86 of the dimmer peak, so split_saddle 0.9 splits them): with the split
// each grain uses only its own side of the pair and both are found, the dimmer within 0.1 px
// (the cut removes some of its light); without it the pair is one elongated detection between
// them.
TEST(DetectorTest, TouchingGrainsAreSplit) {
  cv::Mat img(100, 100, CV_32F, cv::Scalar(0)), bg(100, 100, CV_32F, cv::Scalar(0));
  const double sx[2] = {50.3, 55.8}, sy[2] = {50.6, 51.2}, amp[2] = {0.6, 0.3}, sig = 1.3;
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      double v = 0;
      for (int k = 0; k < 2; ++k) {
        v +=
            amp[k] * std::exp(-(std::pow(c - sx[k], 2) + std::pow(r - sy[k], 2)) / (2 * sig * sig));
      }
      img.at<float>(r, c) = static_cast<float>(v);
    }
  }
  auto error_of_dim_grain = [&](double split) {
    DetectorOptions o;
    o.spot_sigma_px = sig;
    o.split_saddle = split;
    o.split_evidence = split > 0 ? o.split_evidence : 0;  // no split of any kind
    double best = 1e9;
    for (const Detection& d : DetectGrains(img, bg, 0, o)) {
      best = std::min(best, std::hypot(d.x - sx[1], d.y - sy[1]));
    }
    return best;
  };
  const double split = error_of_dim_grain(0.9), merged = error_of_dim_grain(0);
  EXPECT_LT(split, 0.1);
  EXPECT_GT(merged, 2.0);
  RecordProperty("dim_grain_error_split_px", std::to_string(split));
  RecordProperty("dim_grain_error_unsplit_px", std::to_string(merged));
  std::printf("dim grain centre error: %.4f px split, %.4f px without\n", split, merged);
}

// With edge_margin_px 0, spots cut by the frame edge (centres 1.4 px from the left and 2.2 px
// from the bottom edge, noise-free) are found and the fit on the clipped window recovers their
// centres; the default margin (the fit radius) leaves them out.
TEST(DetectorTest, SpotsAtTheFrameEdgeAreFitOnTheClippedWindow) {
  cv::Mat img(60, 80, CV_32F, cv::Scalar(0)), bg(60, 80, CV_32F, cv::Scalar(0));
  const double sx[2] = {1.4, 40.3}, sy[2] = {30.6, 57.8}, sig = 1.3;
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      double v = 0;
      for (int k = 0; k < 2; ++k) {
        v += 0.5 * std::exp(-(std::pow(c - sx[k], 2) + std::pow(r - sy[k], 2)) / (2 * sig * sig));
      }
      img.at<float>(r, c) = static_cast<float>(v);
    }
  }
  DetectorOptions o;
  o.spot_sigma_px = sig;
  EXPECT_TRUE(DetectGrains(img, bg, 0, o).empty());
  o.edge_margin_px = 0;
  auto dets = DetectGrains(img, bg, 0, o);
  ASSERT_EQ(dets.size(), 2u);
  std::sort(dets.begin(), dets.end(),
            [](const Detection& a, const Detection& b) { return a.x < b.x; });
  for (int k = 0; k < 2; ++k) {
    EXPECT_NEAR(dets[k].x, sx[k], 0.01) << k;
    EXPECT_NEAR(dets[k].y, sy[k], 0.01) << k;
  }
}

TEST(DetectorTest, IdenticalForOneAndTwoThreads) {
  synth::SceneOptions o = SpotScene(20, true);
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::vector<synth::Grain> grains;
  for (int k = 0; k < 100; ++k) {
    synth::Grain g;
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

// Hysteresis: a spot whose smoothed peak lies between the weak and the main threshold is found
// only with the weak threshold, flagged weak; a bright spot comes out unflagged and measured the
// same with and without it. Spots of sigma 1.2 px smoothed at 1.2 px peak at about half their
// amplitude; the amplitudes are set from the frame's measured smoothed noise, and the noise is
// left out around the dim spot so that its smoothed peak is where it is meant to be (checked).
TEST(DetectorTest, WeakThresholdAddsFlaggedDimSpots) {
  cv::Mat bg(120, 160, CV_32F, cv::Scalar(0.1));
  cv::Mat noise(bg.size(), CV_32F);
  cv::theRNG().state = 7;
  cv::randn(noise, 0, 0.01);
  noise(cv::Rect(100, 40, 22, 22)).setTo(0);  // around the dim spot at (110.7, 50.2)
  FrameNoise fn;
  DetectGrains(bg + noise, bg, 0, DetectorOptions{}, &fn);
  ASSERT_GT(fn.sigma, 0);
  auto spot = [](cv::Mat& m, double x0, double y0, double a) {
    for (int r = 0; r < m.rows; ++r) {
      for (int c = 0; c < m.cols; ++c) {
        const double q = ((c - x0) * (c - x0) + (r - y0) * (r - y0)) / (2 * 1.2 * 1.2);
        m.at<float>(r, c) += static_cast<float>(a * std::exp(-q));
      }
    }
  };
  cv::Mat frame = bg + noise;
  spot(frame, 40.3, 60.6, 2 * (fn.median + 100 * fn.sigma));  // bright: 100 MADs
  spot(frame, 110.7, 50.2, 2 * (fn.median + 5 * fn.sigma));   // dim: 5 MADs
  // Precondition: the dim spot's smoothed peak lies between the weak (3.5) and the main (6)
  // threshold, in the detector's units (median + k MADs of the smoothed image).
  cv::Mat smooth;
  cv::GaussianBlur(frame - bg, smooth, cv::Size(0, 0), DetectorOptions{}.spot_sigma_px);
  double peak = 0;
  cv::minMaxLoc(smooth(cv::Rect(100, 40, 22, 22)), nullptr, &peak);
  const double k = (peak - fn.median) / fn.sigma;
  ASSERT_GT(k, 4.0);
  ASSERT_LT(k, 5.5);
  DetectorOptions strong, hysteresis;
  hysteresis.weak_threshold_sigma = 3.5;
  const auto a = DetectGrains(frame, bg, 0, strong);
  const auto b = DetectGrains(frame, bg, 0, hysteresis);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_FALSE(a[0].weak);
  EXPECT_NEAR(a[0].x, 40.3, 0.05);
  EXPECT_NEAR(a[0].y, 60.6, 0.05);
  // With the weak threshold: the same bright detection, the dim spot flagged weak, and any
  // other detection (a noise peak above 3.5 MADs) weak too.
  int bright = 0, dim = 0;
  for (const Detection& d : b) {
    if (std::hypot(d.x - 40.3, d.y - 60.6) < 1) {
      ++bright;
      EXPECT_FALSE(d.weak);
      EXPECT_EQ(d.x, a[0].x);
      EXPECT_EQ(d.y, a[0].y);
    } else {
      EXPECT_TRUE(d.weak) << "at " << d.x << ", " << d.y;
    }
    if (std::hypot(d.x - 110.7, d.y - 50.2) < 0.2) {
      ++dim;
      EXPECT_NEAR(d.sigma_fit, 1.2, 0.1);
    }
  }
  EXPECT_EQ(bright, 1);
  EXPECT_EQ(dim, 1);
  const core::Table t = DetectionsTable(b);
  const core::Column* w = t.Find("weak");
  ASSERT_NE(w, nullptr);
  double flagged = 0;
  for (double v : w->values) flagged += v;
  EXPECT_EQ(flagged, static_cast<double>(b.size() - 1));
}

TEST(DetectorTest, WeakThresholdMustLieBelowTheThreshold) {
  DetectorOptions d;
  d.weak_threshold_sigma = d.threshold_sigma;
  auto st = d.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("detect.weak_threshold_sigma"), std::string::npos);
  d.weak_threshold_sigma = -1;
  EXPECT_FALSE(d.Validate());
  d.weak_threshold_sigma = 4;
  EXPECT_TRUE(d.Validate());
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

namespace splash::tracking {
namespace {

// Noise-free Gaussian spots of sigma `s` and amplitude a at (x, y) on a zero background.
cv::Mat Spots(int w, int h, const std::vector<std::array<double, 4>>& spots, double s = 1.3) {
  cv::Mat m(h, w, CV_32F, cv::Scalar(0));
  for (const auto& [x, y, a, unused] : spots) {
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        m.at<float>(r, c) += static_cast<float>(
            a * std::exp(-((c - x) * (c - x) + (r - y) * (r - y)) / (2 * s * s)));
      }
    }
  }
  return m;
}

// trackpy's separation: of two spots 8 px apart only the brighter is kept at 12 px, both at 6.
TEST(DetectorTest, SeparationKeepsTheBrightest) {
  cv::RNG rng(3);
  cv::Mat f = Spots(80, 60, {{{30.2, 30.1, 0.5, 0}}, {{38.3, 30.4, 0.3, 0}}});
  cv::Mat nz(f.size(), CV_32F);
  rng.fill(nz, cv::RNG::NORMAL, 0.0, 0.005);
  f += nz;
  const cv::Mat bg(f.size(), CV_32F, cv::Scalar(0));
  DetectorOptions o;
  o.spot_sigma_px = 1.3;
  o.separation_px = 12;
  auto d = DetectGrains(f, bg, 0, o);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NEAR(d[0].x, 30.2, 0.05);
  o.separation_px = 6;
  EXPECT_EQ(DetectGrains(f, bg, 0, o).size(), 2u);
}

// Round noisy spots never become streaks with the elongation noise test at a low streak_ecc,
// where without it noise alone makes some of them "streaks"; a real streak stays a streak with
// it; with streaks off nothing is a streak.
TEST(DetectorTest, ElongationBeyondNoiseDecidesStreaks) {
  std::vector<std::array<double, 4>> spots;
  for (int k = 0; k < 100; ++k)
    spots.push_back({20.0 + 30 * (k % 10) + 0.1 * k, 20.0 + 30 * (k / 10), 0.25, 0});
  cv::Mat f = Spots(320, 320, spots);
  cv::RNG rng(9);
  cv::Mat nz(f.size(), CV_32F);
  rng.fill(nz, cv::RNG::NORMAL, 0.0, 0.025);  // SNR 10
  f += nz;
  const cv::Mat bg(f.size(), CV_32F, cv::Scalar(0));
  DetectorOptions o;
  o.spot_sigma_px = 1.3;
  o.streak_ecc = 0.05;
  o.min_streak_sigmas = 0.5;
  o.split_evidence = 0;
  auto count_streaks = [&](const DetectorOptions& opt) {
    int n = 0;
    for (const Detection& d : DetectGrains(f, bg, 0, opt)) n += d.streak_length > 0;
    return n;
  };
  const int plain = count_streaks(o);
  o.streak_noise_sigmas = 3;
  const int tested = count_streaks(o);
  std::printf("round spots called streaks: %d of 100 by the eccentricity rule, %d beyond noise\n",
              plain, tested);
  EXPECT_GE(plain, 10);
  EXPECT_LE(tested, 2);
  // Bright 16 px streaks at the same noise stay streaks with the test.
  std::vector<std::array<double, 4>> none;
  cv::Mat st = Spots(320, 320, none);
  for (int k = 0; k < 9; ++k) {
    const double cx = 40 + 100 * (k % 3), cy = 40 + 100 * (k / 3);
    for (int q = 0; q <= 64; ++q) {  // a segment of 65 spots 0.25 px apart, sigma 1.3
      const double x = cx - 8 + 0.25 * q, y = cy + 0.3 * (-8 + 0.25 * q);
      for (int r = static_cast<int>(y) - 6; r <= static_cast<int>(y) + 6; ++r) {
        for (int c = static_cast<int>(x) - 6; c <= static_cast<int>(x) + 6; ++c) {
          st.at<float>(r, c) += static_cast<float>(
              0.03 * std::exp(-((c - x) * (c - x) + (r - y) * (r - y)) / (2 * 1.69)));
        }
      }
    }
  }
  st += nz;
  int long_streaks = 0;
  for (const Detection& d : DetectGrains(st, bg, 0, o)) {
    long_streaks += d.streak_length > 12 && d.ecc_sigmas > 3;
  }
  EXPECT_EQ(long_streaks, 9);
  o.streaks = false;
  EXPECT_EQ(count_streaks(o), 0);
}

// trackpy's conventions in the detections table: mass, signal and raw_mass in the camera's
// counts (x full scale), size the radius of gyration (sqrt(2) x the width of a round spot,
// sqrt(2 s^2 + L^2 / 12) of a streak), ep = noise / mass x sqrt(sum of x^2 over the mask).
TEST(DetectorTest, TableUsesTrackpysConventions) {
  Detection d;
  d.mass = 0.5;
  d.signal = 0.1;
  d.raw_mass = 2;
  d.sigma_fit = 1.5;
  const core::Table t = DetectionsTable({d}, 255);
  EXPECT_DOUBLE_EQ(t.Get("mass").values[0], 127.5);
  EXPECT_DOUBLE_EQ(t.Get("signal").values[0], 25.5);
  EXPECT_DOUBLE_EQ(t.Get("raw_mass").values[0], 510);
  EXPECT_EQ(t.Get("mass").unit, "counts");
  EXPECT_DOUBLE_EQ(t.Get("size").values[0], 1.5 * std::sqrt(2.0));
  Detection s;
  s.streak_length = 12;
  s.sigma_fit = 1.2;
  EXPECT_DOUBLE_EQ(RadiusOfGyration(s), std::sqrt(2 * 1.44 + 144.0 / 12));
  // A spot at a peak SNR of 100: Rg within 1 % of sqrt(2) sigma; ep from the noise.
  const cv::Mat f = Spots(60, 60, {{{30.3, 29.8, 0.4, 0}}}, 1.5);
  cv::Mat nz(f.size(), CV_32F);
  cv::RNG(2).fill(nz, cv::RNG::NORMAL, 0.0, 0.004);
  const cv::Mat img = f + nz;
  DetectorOptions o;
  o.spot_sigma_px = 1.5;
  o.radius_px = 7;
  auto dets = DetectGrains(img, cv::Mat(img.size(), CV_32F, cv::Scalar(0)), 0, o);
  ASSERT_EQ(dets.size(), 1u);
  EXPECT_NEAR(RadiusOfGyration(dets[0]) / (std::sqrt(2.0) * 1.5), 1, 0.01);
  double sx2 = 0;
  for (int dy = -7; dy <= 7; ++dy) {
    for (int dx = -7; dx <= 7; ++dx) sx2 += dx * dx + dy * dy <= 49 ? dx * dx : 0;
  }
  EXPECT_GT(dets[0].ep, 0);
  EXPECT_NEAR(dets[0].ep * dets[0].mass / std::sqrt(sx2), 0.004, 0.0006);  // the noise
}

}  // namespace
}  // namespace splash::tracking

namespace splash::tracking {
namespace {

// detect.candidates = "trackpy": the detections are trackpy's features (its minmass applied, in
// counts), refined by the detector's own fit: Gaussian spots at sub-pixel positions are found
// there, a dim one below the minmass is not, and the threshold in MADs plays no part.
TEST(DetectorTest, TheSizeCapIsAtLeastThreeSpotSigmas) {
  DetectorOptions d;
  EXPECT_DOUBLE_EQ(d.MaxSize(), 6);  // spot sigma 1.2: 6 px
  d.spot_sigma_px = 4.2;
  EXPECT_DOUBLE_EQ(d.MaxSize(), 3 * 4.2);
  d.max_size_px = 5;
  EXPECT_DOUBLE_EQ(d.MaxSize(), 5);  // a given cap stands
  d.max_size_px = -1;
  EXPECT_FALSE(d.Validate().has_value());
}

TEST(DetectorTest, TrackpyCandidatesAreRefinedByTheFit) {
  cv::Mat f(80, 100, CV_32F, cv::Scalar(20 / 255.0));
  struct Spot {
    double x, y, peak;
  };
  const std::vector<Spot> spots = {{20.3, 25.6, 150}, {60.75, 30.2, 120}, {45.5, 60.1, 40}};
  for (const Spot& s : spots) {
    for (int r = 0; r < f.rows; ++r) {
      for (int c = 0; c < f.cols; ++c) {
        const double d2 = (c - s.x) * (c - s.x) + (r - s.y) * (r - s.y);
        f.at<float>(r, c) += static_cast<float>(s.peak / 255.0 * std::exp(-d2 / (2 * 1.5 * 1.5)));
      }
    }
  }
  // As 8-bit frames are read: whole counts.
  for (int r = 0; r < f.rows; ++r) {
    for (int c = 0; c < f.cols; ++c) f.at<float>(r, c) = std::round(f.at<float>(r, c) * 255) / 255;
  }
  cv::Mat bg;
  BandpassBackground(f, 11, &bg);
  DetectorOptions o;
  o.spot_sigma_px = 1.5;
  o.streaks = false;
  o.candidates = "trackpy";
  o.trackpy_diameter = 11;
  o.full_scale = 255;
  o.threshold_sigma = 1e6;  // no part in it
  ASSERT_TRUE(o.Validate());
  TrackpyLocateOptions t;
  t.diameter = 11;
  const auto features = TrackpyLocate(f, t);
  ASSERT_EQ(features.size(), 3u);
  std::vector<double> masses;
  for (const auto& tf : features) masses.push_back(tf.mass);
  std::sort(masses.begin(), masses.end());
  EXPECT_EQ(DetectGrains(f, bg, 0, o).size(), 3u);
  o.trackpy_minmass = 0.5 * (masses[0] + masses[1]);  // counts: the dim spot's mass is below it
  const auto dets = DetectGrains(f, bg, 0, o);
  ASSERT_EQ(dets.size(), 2u);
  for (const Detection& d : dets) {
    const Spot& s = d.x < 40 ? spots[0] : spots[1];
    EXPECT_NEAR(d.x, s.x, 0.05);
    EXPECT_NEAR(d.y, s.y, 0.05);
  }
  o.candidates = "peaks";
  EXPECT_FALSE(o.Validate());
  o.candidates = "trackpy";
  o.trackpy_diameter = 10;
  EXPECT_FALSE(o.Validate());
}

}  // namespace
}  // namespace splash::tracking
