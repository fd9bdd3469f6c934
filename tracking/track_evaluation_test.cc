#include "tracking/track_evaluation.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::tracking {
namespace {

// A truth of 6 grain-frames in frame 0 (d = 1 mm, pixel 0.1 mm, exposure 1 ms, so a grain at
// |v| m/s draws a streak of 10 |v| px), detections of some of them, and tracks and samples that
// keep some of those. Everything below is counted by hand.
struct Scene {
  core::Table truth, detections, tracks, samples;
};

Scene MakeScene() {
  Scene s;
  // id, x_px, y_px, z (m), vx, vz, snr, in_sheet
  const double rows[][8] = {
      {1, 10, 10, 0.010, 0.05, 0.10, 20, 1},   // window, rising, L = 1.1 px: detected, sampled
      {2, 50, 10, 0.012, 0.60, -0.80, 20, 1},  // window, falling, L = 10 px: detected (off 3 px)
      {3, 90, 10, 0.015, 0.30, 0.40, 20, 1},   // window, rising, L = 5 px: missed
      {4, 130, 10, 0.010, 0.00, -0.20, 3, 1},  // SNR below 5: not counted
      {5, 170, 10, 0.005, 0.00, 0.30, 20, 1},  // z/d = 5: outside the window
      {6, 210, 10, 0.010, 0.00, 0.30, 20, 0},  // out of the sheet
  };
  std::vector<double> c[8];
  for (const auto& r : rows) {
    for (int k = 0; k < 8; ++k) c[k].push_back(r[k]);
  }
  s.truth.AddColumn("particle", "1", c[0], true);
  s.truth.AddColumn("frame", "frame", std::vector<double>(6, 0), true);
  s.truth.AddColumn("x_px", "px", c[1]);
  s.truth.AddColumn("y_px", "px", c[2]);
  s.truth.AddColumn("z", "m", c[3]);
  s.truth.AddColumn("vx", "m/s", c[4]);
  s.truth.AddColumn("vz", "m/s", c[5]);
  s.truth.AddColumn("snr", "1", c[6]);
  s.truth.AddColumn("in_sheet", "1", c[7], true);
  // Detections: grain 1 at 0.5 px, grain 2 at 3 px (within 1.5 + 10 / 4 = 4 px), nothing near
  // grain 3 (the nearest at 6 px), grain 4.
  s.detections.AddColumn("frame", "frame", {0, 0, 0, 0}, true);
  s.detections.AddColumn("x", "px", {10.5, 53, 96, 130});
  s.detections.AddColumn("y", "px", {10, 10, 10, 10});
  // Tracks of 2 points (min_length 2): track 7 follows grain 1 (frames 0, 1), track 8 grain 2.
  // Frame 1 has no truth here, so track 7's second point matches nothing; the majority is still
  // grain 1 (1 vote against none).
  s.tracks.AddColumn("particle", "1", {7, 7, 8, 8}, true);
  s.tracks.AddColumn("frame", "frame", {0, 1, 0, 1}, true);
  s.tracks.AddColumn("x", "px", {10.5, 11, 53, 60});
  s.tracks.AddColumn("y", "px", {10, 10, 10, 10});
  // Only track 7's point in frame 0 is a sample (track 8's end points were dropped).
  s.samples.AddColumn("particle", "1", {7}, true);
  s.samples.AddColumn("frame", "frame", {0}, true);
  return s;
}

SelectionScoreOptions Options() {
  SelectionScoreOptions o;
  o.d_m = 1e-3;
  o.exposure_s = 1e-3;
  o.pixel_size_m = 1e-4;
  o.min_length = 2;
  o.match_px = 1.5;
  return o;
}

TEST(ScoreSelection, CountsByDirectionAndStreakLength) {
  Scene s = MakeScene();
  // Track 8's point in frame 0 is 3 px from grain 2: beyond match_px, so track 8 follows nothing.
  auto r = ScoreSelection(s.detections, s.tracks, s.samples, s.truth, Options());
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->all.n, 3);
  EXPECT_EQ(r->all.detected, 2);
  EXPECT_EQ(r->all.sampled, 1);
  ASSERT_EQ(r->by_direction.size(), 2u);
  EXPECT_EQ(r->by_direction[0].name, "rising");
  EXPECT_EQ(r->by_direction[0].n, 2);  // grains 1, 3
  EXPECT_EQ(r->by_direction[0].detected, 1);
  EXPECT_EQ(r->by_direction[0].sampled, 1);
  EXPECT_EQ(r->by_direction[1].n, 1);  // grain 2
  EXPECT_EQ(r->by_direction[1].detected, 1);
  EXPECT_EQ(r->by_direction[1].sampled, 0);
  // Bins 0-2, 2-5, 5-10, 10-20, 20-30, >= 30 px: L = 1.1 (grain 1), 5 (grain 3: the 5-10 bin,
  // edges belong to the upper bin), 10 (grain 2: 10-20).
  ASSERT_EQ(r->by_streak.size(), 6u);
  EXPECT_EQ(r->by_streak[0].name, "0-2 px");
  EXPECT_EQ(r->by_streak[5].name, ">= 30 px");
  EXPECT_EQ(r->by_streak[0].n, 1);
  EXPECT_EQ(r->by_streak[0].detected, 1);
  EXPECT_EQ(r->by_streak[1].n, 0);
  EXPECT_EQ(r->by_streak[2].n, 1);
  EXPECT_EQ(r->by_streak[2].detected, 0);
  EXPECT_EQ(r->by_streak[3].n, 1);
  EXPECT_EQ(r->by_streak[3].detected, 1);
  EXPECT_TRUE(std::isnan(r->by_streak[1].detected_share()));
  // gamma ratios: sum vz^3 / sum vz^2 over the selected rows against all three.
  const double v[] = {0.10, -0.80, 0.40};
  double a2 = 0, a3 = 0;
  for (double x : v) {
    a2 += x * x;
    a3 += x * x * x;
  }
  const double g_all = a3 / a2;
  const double g_det = (0.001 - 0.512) / (0.01 + 0.64);
  EXPECT_NEAR(r->gamma_ratio_detected, g_det / g_all, 1e-12);
  EXPECT_NEAR(r->gamma_ratio_sampled, 0.10 / g_all, 1e-12);  // grain 1 alone: v^3 / v^2 = v
}

TEST(ScoreSelection, SampledNeedsATrackThatFollowsTheGrain) {
  Scene s = MakeScene();
  // Make track 8's frame-0 point match grain 2 and give it a sample: grain 2 becomes sampled.
  s.tracks = core::Table();
  s.tracks.AddColumn("particle", "1", {7, 7, 8, 8}, true);
  s.tracks.AddColumn("frame", "frame", {0, 1, 0, 1}, true);
  s.tracks.AddColumn("x", "px", {10.5, 11, 50.5, 60});
  s.tracks.AddColumn("y", "px", {10, 10, 10, 10});
  s.samples = core::Table();
  s.samples.AddColumn("particle", "1", {7, 8}, true);
  s.samples.AddColumn("frame", "frame", {0, 0}, true);
  auto r = ScoreSelection(s.detections, s.tracks, s.samples, s.truth, Options());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->all.sampled, 2);
  EXPECT_EQ(r->by_direction[1].sampled, 1);
  // With min_length 3 a 2-point track is scored only where it gave samples (a short track whose
  // streaks confirm its motion): track 8 without samples follows no grain.
  SelectionScoreOptions o = Options();
  o.min_length = 3;
  s.samples = core::Table();
  s.samples.AddColumn("particle", "1", {7}, true);
  s.samples.AddColumn("frame", "frame", {0}, true);
  auto r3 = ScoreSelection(s.detections, s.tracks, s.samples, s.truth, o);
  ASSERT_TRUE(r3);
  EXPECT_EQ(r3->all.sampled, 1);
  EXPECT_EQ(r3->by_direction[1].sampled, 0);
  EXPECT_EQ(r3->all.detected, 2);  // detection does not depend on the tracks
}

TEST(ScoreSelection, FramesAfterTheLastDetectionAreLeftOut) {
  Scene s = MakeScene();
  s.truth.Get("frame").values[2] = 5;  // grain 3 now in frame 5; the detections stop at frame 0
  auto r = ScoreSelection(s.detections, s.tracks, s.samples, s.truth, Options());
  ASSERT_TRUE(r);
  EXPECT_EQ(r->all.n, 2);
}

TEST(ScoreSelection, BadInputIsAnError) {
  Scene s = MakeScene();
  SelectionScoreOptions o = Options();
  o.d_m = 0;
  auto r = ScoreSelection(s.detections, s.tracks, s.samples, s.truth, o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, core::ErrorCode::kInvalidArgument);
  core::Table no_snr;
  for (const char* c : {"particle", "frame", "x_px", "y_px", "z", "vx", "vz", "in_sheet"}) {
    no_snr.AddColumn(c, "1", s.truth.Get(c).values);
  }
  auto r2 = ScoreSelection(s.detections, s.tracks, s.samples, no_snr, Options());
  ASSERT_FALSE(r2);
  EXPECT_EQ(r2.error().code, core::ErrorCode::kData);
  EXPECT_NE(r2.error().message.find("'snr'"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
