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

// A straight streak (drag and gravity off) of `length_px` at `angle_deg` (image angle from +x
// towards +y, down) centred on (x, y) px.
synth::Grain StreakGrain(const synth::SceneOptions& o, double x, double y, double length_px,
                         double angle_deg) {
  const double speed = length_px * o.camera.pixel_size_m / o.camera.exposure_s;
  synth::Grain g;
  g.d_p = 230e-6;
  g.state.x = x * o.camera.pixel_size_m;
  g.state.z = (o.camera.bed_row_px - y) * o.camera.pixel_size_m;
  g.state.vx = speed * std::cos(angle_deg * M_PI / 180);
  g.state.vz = -speed * std::sin(angle_deg * M_PI / 180);  // z up, image y down
  return g;
}

synth::SceneOptions StreakScene(bool noise) {
  synth::SceneOptions o = SpotScene(20, noise);
  o.sand.drag = false;
  o.sand.g = 1e-9;  // straight streaks
  o.camera.exposure_s = 400e-6;
  return o;
}

// Noise-free: the Gaussian-streak fit gives the centre, length, angle and width exactly (the
// renderer sums point spots 0.25 sigma apart along the path, close to the model's integral).
// Detections (spot sigma 1.3 px) on the noise-free rendering of `grains` in scene `o`.
std::vector<Detection> DetectNoiseFree(const synth::SceneOptions& o,
                                       const std::vector<synth::Grain>& grains) {
  synth::Renderer r(o);
  synth::FlightModel m(o);
  DetectorOptions d;
  d.spot_sigma_px = 1.3;
  return DetectGrains(r.RenderSignal(grains, m), r.background(), 0, d);
}

TEST(DetectorTest, StreakFitIsExactOnANoiseFreeStreak) {
  const synth::SceneOptions o = StreakScene(false);
  const synth::Renderer r(o);
  const auto dets = DetectNoiseFree(o, {StreakGrain(o, 200.3, 180.6, 20.0, -30.0)});
  ASSERT_EQ(dets.size(), 1u) << "one detection per streak";
  EXPECT_NEAR(dets[0].x, 200.3, 0.005);
  EXPECT_NEAR(dets[0].y, 180.6, 0.005);
  EXPECT_NEAR(dets[0].streak_length / 20.0, 1.0, 0.002);
  EXPECT_NEAR(dets[0].streak_angle, -30.0, 0.05);
  EXPECT_NEAR(dets[0].sigma_fit, r.SpotSigmaPx(230e-6), 0.01);
}

// Streaks at SNR 20 of their own peak: 8-24 px at random angles and sub-pixel centres (a
// streak's peak is ~3 sigma_spot / L of the round spot's, so the noise is set for SNR 160 of a
// round spot: 20-60 for these streaks). Length within 5 % and angle within 2 degrees (issue 4)
// for each streak, and the centre's rms error below the moments' (which weigh the noisy tails),
// 0.1 px at most.
TEST(DetectorTest, StreakFitAtSnr20GivesLengthAngleAndCentre) {
  synth::SceneOptions o = StreakScene(true);
  o.noise.snr = 160;
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  DetectorOptions fit, moments;
  fit.spot_sigma_px = moments.spot_sigma_px = 1.3;
  moments.gaussian_fit = false;
  double se_fit = 0, se_mom = 0, worst_len = 0, worst_angle = 0;
  int n = 0;
  for (int f = 0; f < 6; ++f) {
    std::vector<synth::Grain> grains;
    std::vector<std::array<double, 4>> truth;
    for (int k = 0; k < 36; ++k) {
      const double x = 40 + 60 * (k % 6) + u(rng), y = 40 + 60 * (k / 6) + u(rng);
      const double len = 8 + 16 * u(rng), ang = -90 + 180 * u(rng);
      grains.push_back(StreakGrain(o, x, y, len, ang));
      truth.push_back({x, y, len, ang});
    }
    cv::Mat frame;
    r.Finish(r.RenderSignal(grains, m), f).convertTo(frame, CV_32F, 1.0 / 255);
    const auto a = DetectGrains(frame, r.background(), f, fit);
    const auto b = DetectGrains(frame, r.background(), f, moments);
    auto nearest = [](const std::vector<Detection>& ds, double x, double y) {
      const Detection* best = nullptr;
      for (const Detection& d : ds) {
        if (std::hypot(d.x - x, d.y - y) < 3 &&
            (!best || std::hypot(d.x - x, d.y - y) < std::hypot(best->x - x, best->y - y)))
          best = &d;
      }
      return best;
    };
    for (const auto& [x, y, len, ang] : truth) {
      const Detection* da = nearest(a, x, y);
      const Detection* db = nearest(b, x, y);
      ASSERT_TRUE(da && db) << "streak at " << x << ", " << y << " not found (fit " << !!da
                            << ", moments " << !!db << ")";
      se_fit += std::pow(da->x - x, 2) + std::pow(da->y - y, 2);
      se_mom += std::pow(db->x - x, 2) + std::pow(db->y - y, 2);
      worst_len = std::max(worst_len, std::fabs(da->streak_length / len - 1));
      double dang = std::fmod(std::fabs(da->streak_angle - ang), 180.0);
      worst_angle = std::max(worst_angle, std::min(dang, 180 - dang));
      ++n;
    }
  }
  const double rms_fit = std::sqrt(se_fit / n), rms_mom = std::sqrt(se_mom / n);
  std::printf(
      "%d streaks (peak SNR 20-60): centre rms %.4f px (moments %.4f px), worst length error %.2f "
      "%%, "
      "worst angle error %.2f deg\n",
      n, rms_fit, rms_mom, 100 * worst_len, worst_angle);
  EXPECT_LT(worst_len, 0.05);
  EXPECT_LT(worst_angle, 2.0);
  EXPECT_LT(rms_fit, std::min(0.1, rms_mom));
}

// Two streaks side by side, 7 px apart across their length (grains flying together): both are
// reported. (A suppression radius of the two half-lengths plus the window dropped the dimmer one.)
TEST(DetectorTest, ParallelStreaksSideBySideAreBothDetected) {
  const synth::SceneOptions o = StreakScene(false);
  const auto dets =
      DetectNoiseFree(o, {StreakGrain(o, 200.2, 180.4, 20.0, 10.0),
                          StreakGrain(o, 200.2 - 7 * std::sin(10 * M_PI / 180),
                                      180.4 + 7 * std::cos(10 * M_PI / 180), 18.0, 10.0)});
  ASSERT_EQ(dets.size(), 2u);
  for (const Detection& det : dets) {
    EXPECT_GT(det.streak_length, 15.0);
    EXPECT_NEAR(det.streak_angle, 10.0, 1.0);
  }
}

// Pairs of grains flying side by side, their streaks `gap_px` apart across their length (closer
// than the window, so the smoothed image has one maximum) or crossing at `cross_deg`, at SNR 20-60
// of the streak's peak (as above): how many of the 2 x `pairs` streaks are found within 0.5 px,
// and the worst length (relative) and angle (degrees) error among those found. `split` off: the
// fit of one streak over both.
struct PairResult {
  int streaks = 0, found = 0, detections = 0;
  double worst_len = 0, worst_angle = 0;
};
PairResult RunStreakPairs(double gap_px, double cross_deg, bool split, uint64_t seed) {
  synth::SceneOptions o = StreakScene(true);
  o.noise.snr = 160;
  o.seed = seed;
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  DetectorOptions d;
  d.spot_sigma_px = 1.3;
  if (!split) d.split_evidence = 0;
  PairResult res;
  for (int f = 0; f < 4; ++f) {
    std::vector<synth::Grain> grains;
    std::vector<std::array<double, 4>> truth;
    for (int k = 0; k < 25; ++k) {
      const double x = 40 + 75 * (k % 5) + u(rng), y = 40 + 75 * (k / 5) + u(rng);
      const double ang = -60 + 120 * u(rng), len1 = 14 + 8 * u(rng), len2 = 14 + 8 * u(rng);
      const double a = ang * M_PI / 180;
      // Centres offset by half the gap either side across the axis, and a little along it.
      const double along = 2 * (u(rng) - 0.5);
      const double x2 = x - gap_px * std::sin(a) + along * std::cos(a);
      const double y2 = y + gap_px * std::cos(a) + along * std::sin(a);
      grains.push_back(StreakGrain(o, x, y, len1, ang));
      grains.push_back(StreakGrain(o, x2, y2, len2, ang + cross_deg));
      truth.push_back({x, y, len1, ang});
      truth.push_back({x2, y2, len2, ang + cross_deg});
    }
    cv::Mat frame;
    r.Finish(r.RenderSignal(grains, m), f).convertTo(frame, CV_32F, 1.0 / 255);
    const auto dets = DetectGrains(frame, r.background(), f, d);
    res.detections += static_cast<int>(dets.size());
    for (const auto& [x, y, len, ang] : truth) {
      ++res.streaks;
      const Detection* best = nullptr;
      for (const Detection& det : dets) {
        if (std::hypot(det.x - x, det.y - y) < 0.5 &&
            (!best || std::hypot(det.x - x, det.y - y) < std::hypot(best->x - x, best->y - y))) {
          best = &det;
        }
      }
      if (!best) continue;
      ++res.found;
      res.worst_len = std::max(res.worst_len, std::fabs(best->streak_length / len - 1));
      double dang = std::fmod(std::fabs(best->streak_angle - ang), 180.0);
      res.worst_angle = std::max(res.worst_angle, std::min(dang, 180 - dang));
    }
  }
  return res;
}

// Streaks side by side, 2.5-6 px apart across their length (at 20 um/px, 0.2-0.5 grain
// diameters: grains flying together). Closer than the window, the smoothed image has one ridge
// (round in the window, or with several maxima along it); farther, maxima alternate between the
// two ridges and are found separate, and their Voronoi cells cut across both streaks. Both
// streaks are found, each centre within 0.5 px for at least 95 % of them, length within 5 % and
// angle within 2 degrees. Without the split, 0-43 % are (the single streak fitted over both, or
// pieces of them).
TEST(DetectorTest, SideBySideStreaksAreSplit) {
  for (double gap : {2.5, 3.5, 4.5, 6.0}) {
    const PairResult on = RunStreakPairs(gap, 0, true, 21);
    const PairResult off = RunStreakPairs(gap, 0, false, 21);
    std::printf(
        "side by side %.1f px: split finds %d of %d (%d detections; worst length %.2f %%, angle "
        "%.2f deg), without %d\n",
        gap, on.found, on.streaks, on.detections, 100 * on.worst_len, on.worst_angle, off.found);
    EXPECT_GE(on.found, 0.95 * on.streaks) << gap;
    EXPECT_LE(on.detections, on.streaks + 4) << gap;
    EXPECT_LT(on.worst_len, 0.05) << gap;
    EXPECT_LT(on.worst_angle, 2.0) << gap;
    EXPECT_LT(off.found, 0.5 * off.streaks) << gap;
  }
}

// Two streaks crossing at 30 and 45 degrees, their centres 2 px apart (one maximum where they
// cross): split too (at least 95 % and 85 % of them found within 0.5 px; 100 % and 90.5 %
// measured), and the two never suppress each other although each centre lies on the other's
// image. Without the split only one of each pair is found.
TEST(DetectorTest, CrossingStreaksAreSplit) {
  for (const auto& [cross, min_found] : {std::pair{30.0, 0.95}, std::pair{45.0, 0.85}}) {
    const PairResult on = RunStreakPairs(2.0, cross, true, 22);
    const PairResult off = RunStreakPairs(2.0, cross, false, 22);
    std::printf(
        "crossing at %.0f deg: split finds %d of %d (worst length %.2f %%, angle %.2f deg), "
        "without %d\n",
        cross, on.found, on.streaks, 100 * on.worst_len, on.worst_angle, off.found);
    EXPECT_GE(on.found, min_found * on.streaks) << cross;
    EXPECT_LT(on.worst_len, 0.05) << cross;
    EXPECT_LT(on.worst_angle, 2.0) << cross;
    EXPECT_LE(off.found, 0.5 * off.streaks) << cross;
  }
}

// Single streaks are not split: on 216 streaks 8-24 px long at SNR 20-60, one detection each.
TEST(DetectorTest, SingleStreaksAreNotSplit) {
  synth::SceneOptions o = StreakScene(true);
  o.noise.snr = 160;
  o.seed = 23;
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937_64 rng(23);
  std::uniform_real_distribution<double> u(0, 1);
  DetectorOptions d;
  d.spot_sigma_px = 1.3;
  int streaks = 0, detections = 0;
  for (int f = 0; f < 6; ++f) {
    std::vector<synth::Grain> grains;
    for (int k = 0; k < 36; ++k) {
      grains.push_back(StreakGrain(o, 40 + 60 * (k % 6) + u(rng), 40 + 60 * (k / 6) + u(rng),
                                   8 + 16 * u(rng), -90 + 180 * u(rng)));
    }
    cv::Mat frame;
    r.Finish(r.RenderSignal(grains, m), f).convertTo(frame, CV_32F, 1.0 / 255);
    streaks += static_cast<int>(grains.size());
    detections += static_cast<int>(DetectGrains(frame, r.background(), f, d).size());
  }
  EXPECT_EQ(detections, streaks);
}

// Dim streaks (peak ~5 noise sigmas of the raw image; 16 px long): measured as streaks, not as
// round spots on one part of them, whose centres would lie up to half a length off. Centre
// within 1.5 px (the evaluation's match radius) for at least 90 % of them, and a length within
// 25 %. (At a peak of 2-3 sigmas, 35-60 % are centred, with the window grown on the smoothed
// image or on the raw one.)
TEST(DetectorTest, DimStreaksAreMeasuredAsStreaks) {
  synth::SceneOptions o = StreakScene(true);
  o.noise.snr = 22;  // round-spot SNR; a 16 px streak's peak is ~0.23 of a round spot's
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  DetectorOptions d;
  d.spot_sigma_px = 1.3;
  d.threshold_sigma = 4;
  int n = 0, centred = 0, as_streak = 0;
  for (int f = 0; f < 4; ++f) {
    std::vector<synth::Grain> grains;
    std::vector<std::array<double, 2>> truth;
    for (int k = 0; k < 36; ++k) {
      const double x = 40 + 60 * (k % 6) + u(rng), y = 40 + 60 * (k / 6) + u(rng);
      grains.push_back(StreakGrain(o, x, y, 16.0, -60 + 120 * u(rng)));
      truth.push_back({x, y});
    }
    cv::Mat frame;
    r.Finish(r.RenderSignal(grains, m), f).convertTo(frame, CV_32F, 1.0 / 255);
    const auto dets = DetectGrains(frame, r.background(), f, d);
    for (const auto& [x, y] : truth) {
      ++n;
      for (const Detection& det : dets) {
        if (std::hypot(det.x - x, det.y - y) < 1.5) {
          ++centred;
          as_streak += std::fabs(det.streak_length / 16.0 - 1) < 0.25;
          break;
        }
      }
    }
  }
  std::printf("dim streaks: %d of %d centred within 1.5 px, %d measured as streaks\n", centred, n,
              as_streak);
  EXPECT_GE(centred, 0.9 * n);
  EXPECT_GE(as_streak, 0.9 * n);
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

// Strong detections do not depend on the weak threshold, also in a crowded frame of streaks
// (touching images, split streaks, dim neighbours beside bright ones): the detections without
// a weak threshold are exactly the unflagged ones with it.
TEST(DetectorTest, WeakThresholdLeavesTheStrongDetectionsAlone) {
  synth::SceneOptions o = StreakScene(true);
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  long weak = 0, strong = 0;
  for (int frame = 0; frame < 4; ++frame) {
    std::vector<synth::Grain> grains;
    for (int k = 0; k < 120; ++k) {
      const double x = 20 + u(rng) * (o.camera.width_px - 40);
      const double y = 20 + u(rng) * (o.camera.bed_row_px - 40);
      synth::Grain g = StreakGrain(o, x, y, 4 + 16 * u(rng), -80 + 160 * u(rng));
      g.state.y = (u(rng) - 0.5) * 4 * o.optics.sheet_sigma_m;  // bright to dim across the sheet
      grains.push_back(g);
    }
    cv::Mat img;
    r.Finish(r.RenderSignal(grains, m), frame).convertTo(img, CV_32F, 1.0 / 255);
    DetectorOptions off, on;
    on.weak_threshold_sigma = 4;
    const auto a = DetectGrains(img, r.background(), frame, off);
    const auto b = DetectGrains(img, r.background(), frame, on);
    std::vector<Detection> b_strong;
    for (const Detection& d : b) (d.weak ? weak : strong) += 1;
    for (const Detection& d : b) {
      if (!d.weak) b_strong.push_back(d);
    }
    ASSERT_EQ(a.size(), b_strong.size()) << "frame " << frame;
    for (size_t k = 0; k < a.size(); ++k) {
      EXPECT_EQ(a[k].x, b_strong[k].x);
      EXPECT_EQ(a[k].y, b_strong[k].y);
      EXPECT_EQ(a[k].streak_length, b_strong[k].streak_length);
      EXPECT_EQ(a[k].mass, b_strong[k].mass);
    }
  }
  EXPECT_GT(weak, 20);  // the scene does hold dim grains
  EXPECT_GT(strong, 200);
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

// Grains imaged as blurred discs (optics.grain_image = "disc", 10 px across, PSF 0.8 px; not
// the detector's Gaussian model), their streaks 1-30 px long at random angles, 16 per frame on a
// 100 px grid, 8 frames: alone (`gap_d` 0) or beside a second grain whose centre lies `gap_d`
// diameters away across the streak (1: the images touch), with a length within 20 % and a
// centre up to 1 px along. Per grain (or pair): whether two or more detections lie on its
// image (within 6 px of its segments), and whether every grain has a detection within 1.5 px.
struct DiscSplitResult {
  int cases = 0, several = 0, all_found = 0;
};
DiscSplitResult RunDiscStreaks(double gap_d, double snr, double spot_sigma, bool flat,
                               uint64_t seed) {
  synth::SceneOptions o = StreakScene(true);
  o.noise.snr = snr;
  o.camera.pixel_size_m = 40e-6;
  o.optics.grain_image = "disc";
  o.optics.psf_sigma_px = 0.8;
  o.seed = seed;
  synth::Renderer r(o);
  synth::FlightModel m(o);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  DetectorOptions d;
  d.spot_sigma_px = spot_sigma;
  d.max_size_px = 20;
  d.flat_grains = flat;
  constexpr double kDiameterPx = 10;
  const int per = gap_d > 0 ? 2 : 1;
  DiscSplitResult res;
  for (int f = 0; f < 8; ++f) {
    std::vector<synth::Grain> grains;
    std::vector<std::array<double, 4>> truth;
    for (int k = 0; k < 16; ++k) {
      const double x = 50 + 100 * (k % 4) + u(rng), y = 50 + 100 * (k / 4) + u(rng);
      const double len = 1 + 29 * u(rng), ang = -90 + 180 * u(rng), a = ang * M_PI / 180;
      truth.push_back({x, y, len, ang});
      if (per == 2) {
        const double along = 2 * (u(rng) - 0.5);
        truth.push_back({x - gap_d * kDiameterPx * std::sin(a) + along * std::cos(a),
                         y + gap_d * kDiameterPx * std::cos(a) + along * std::sin(a),
                         std::max(1.0, len * (0.8 + 0.4 * u(rng))), ang});
      }
    }
    for (const auto& [x, y, len, ang] : truth) {
      grains.push_back(StreakGrain(o, x, y, len, ang));
      grains.back().d_p = kDiameterPx * o.camera.pixel_size_m;
    }
    cv::Mat frame;
    r.Finish(r.RenderSignal(grains, m), f).convertTo(frame, CV_32F, 1.0 / 255);
    const auto dets = DetectGrains(frame, r.background(), f, d);
    for (size_t k = 0; k < truth.size(); k += per) {
      ++res.cases;
      int on = 0, found = 0;
      for (const Detection& det : dets) {
        bool near = false;
        for (int j = 0; j < per; ++j) {
          const auto& [x, y, len, ang] = truth[k + j];
          const double a = ang * M_PI / 180, dx = det.x - x, dy = det.y - y;
          const double l = std::clamp(dx * std::cos(a) + dy * std::sin(a), -0.5 * len, 0.5 * len);
          near = near || std::hypot(dx - l * std::cos(a), dy - l * std::sin(a)) < 6;
        }
        on += near;
      }
      for (int j = 0; j < per; ++j) {
        const auto& [x, y, len, ang] = truth[k + j];
        found += std::any_of(dets.begin(), dets.end(), [&](const Detection& det) {
          return std::hypot(det.x - x, det.y - y) < 1.5;
        });
      }
      res.several += on >= 2;
      res.all_found += found == per;
    }
  }
  return res;
}

// One grain's flat-topped streak is one detection (issue 23: fewer than 1 % split) at peak SNRs
// of 8-40 and both spot sizes `splash track` may work with on discs (2.7 px, their rms radius,
// and 3.5 px, the Gaussian fit's width): 0-0.8 % measured. Without the flat one-grain model the
// evidence test, held to a Gaussian's mismatch, splits 20-30 % of them at SNR 40.
TEST(DetectorTest, OneDiscsStreakIsNotSplit) {
  for (double sigma : {2.7, 3.5}) {
    for (double snr : {8.0, 15.0, 40.0}) {
      const DiscSplitResult one = RunDiscStreaks(0, snr, sigma, true, 31);
      std::printf("one disc, spot sigma %.1f px, SNR %.0f: %d of %d split\n", sigma, snr,
                  one.several, one.cases);
      EXPECT_LE(one.several, 0.01 * one.cases) << sigma << " " << snr;
      EXPECT_GE(one.all_found, 0.97 * one.cases) << sigma << " " << snr;
    }
    const DiscSplitResult gaussian = RunDiscStreaks(0, 40, sigma, false, 31);
    std::printf("one disc, spot sigma %.1f px, SNR 40, Gaussian model only: %d of %d split\n",
                sigma, gaussian.several, gaussian.cases);
    EXPECT_GE(gaussian.several, 0.1 * gaussian.cases) << sigma;
  }
}

// Two discs' streaks whose images touch (centres one diameter apart across the motion) are two
// detections (issue 23: at least 90 % split): with the measured spot size 2.7 px, 100 % at peak
// SNR 8-40, both centres within 1.5 px for 80-88 %. (With 3.5 px, 72-86 % split; at 0.75
// diameters, images overlapping, 26-75 %.)
TEST(DetectorTest, TouchingDiscsStreaksAreSplit) {
  for (double snr : {8.0, 15.0, 40.0}) {
    const DiscSplitResult two = RunDiscStreaks(1.0, snr, 2.7, true, 31);
    std::printf("touching discs, SNR %.0f: %d of %d pairs split, both found in %d\n", snr,
                two.several, two.cases, two.all_found);
    EXPECT_GE(two.several, 0.95 * two.cases) << snr;
    EXPECT_GE(two.all_found, 0.75 * two.cases) << snr;
  }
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
