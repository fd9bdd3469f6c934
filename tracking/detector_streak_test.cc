#include "tracking/background.h"
#include "tracking/detector.h"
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

using testing::SpotScene;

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
// round spot: 20-60 for these streaks). Length within 5 % and angle within 2 degrees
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

// One grain's flat-topped streak is one detection (the target: fewer than 1 % split) at peak SNRs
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
// detections (the target: at least 90 % split): with the measured spot size 2.7 px, 100 % at peak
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

}  // namespace
}  // namespace splash::tracking
