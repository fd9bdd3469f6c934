#include "tracking/linker.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <tuple>

#include "tracking/velocity_fit.h"

namespace splash::tracking {
namespace {

TEST(LinkerTest, HungarianMatchesBruteForce) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 50; ++trial) {
    const int n = 5;
    std::vector<double> c(n * n);
    for (double& x : c) x = u(rng);
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e300;
    do {
      double s = 0;
      for (int i = 0; i < n; ++i) s += c[i * n + perm[i]];
      best = std::min(best, s);
    } while (std::next_permutation(perm.begin(), perm.end()));
    std::vector<int> sol = SolveAssignment(c, n, n);
    double s = 0;
    for (int i = 0; i < n; ++i) s += c[i * n + sol[i]];
    EXPECT_NEAR(s, best, 1e-9);
  }
}

// Ballistic grains crossing each other, exact positions, one frame missing for one grain.
TEST(LinkerTest, LinksCrossingBallisticGrainsAndBridgesAGap) {
  LinkerOptions o;
  o.gravity_px = 0.05;
  o.prior_dx_px = 8;
  Linker linker(o);
  struct G {
    double x0, y0, vx, vy;
  } grains[] = {{10, 100, 8, -3}, {10, 60, 8, 3}, {200, 50, 6, 0}};
  for (int f = 0; f < 20; ++f) {
    std::vector<Detection> dets;
    for (int k = 0; k < 3; ++k) {
      if (k == 2 && f == 10) continue;  // missed once
      Detection d;
      d.frame = f;
      d.x = grains[k].x0 + grains[k].vx * f;
      d.y = grains[k].y0 + grains[k].vy * f + 0.5 * 0.05 * f * f;
      dets.push_back(d);
    }
    linker.AddFrame(f, dets);
  }
  linker.Finish();
  auto tracks = linker.TakeFinished();
  ASSERT_EQ(tracks.size(), 3u);
  for (const Track& t : tracks) {
    // Each track follows one grain: identify it by its first point and check every point.
    int k = -1;
    for (int j = 0; j < 3; ++j) {
      if (std::fabs(t.points[0].x - (grains[j].x0 + grains[j].vx * t.points[0].frame)) < 1e-9 &&
          std::fabs(t.points[0].y - (grains[j].y0 + grains[j].vy * t.points[0].frame +
                                     0.025 * t.points[0].frame * t.points[0].frame)) < 1e-9) {
        k = j;
      }
    }
    ASSERT_GE(k, 0);
    EXPECT_EQ(t.points.size(), k == 2 ? 19u : 20u);
    for (const TrackPoint& p : t.points) {
      EXPECT_NEAR(p.x, grains[k].x0 + grains[k].vx * p.frame, 1e-9);
    }
  }
  EXPECT_EQ(linker.stats().gap_links, 1);
}

// Weak detections continue established tracks and start none: grain A is strong in frames
// 0-2 and 6-9 and weak in 3-5 (one track of all ten points, three weak links); grain B is weak
// in every frame (no track); a weak detection one frame after a new track's first point is not
// linked to it (one point is no prediction to trust), so grain C's track bridges frame 1 as a
// gap; grain D's weak detection in frame 4 has a streak far shorter than its speed implies (5 px
// per frame over one frame of exposure), so it is not linked either and D's track bridges it.
TEST(LinkerTest, WeakDetectionsContinueTracksButStartNone) {
  LinkerOptions o;
  o.prior_dx_px = 5;
  o.exposure_frames = 1;
  Linker linker(o);
  for (int f = 0; f < 10; ++f) {
    std::vector<Detection> dets(4);
    for (size_t g = 0; g < dets.size(); ++g) {
      dets[g].frame = f;
      dets[g].x = 10 + 5 * f;
      dets[g].y = 50 + 100 * g;
      dets[g].streak_length = 5;
    }
    dets[0].weak = f >= 3 && f <= 5;  // A
    dets[1].weak = true;              // B
    dets[2].weak = f == 1;            // C
    dets[3].weak = f == 4;            // D
    if (f == 4) dets[3].streak_length = 0.5;
    linker.AddFrame(f, dets);
  }
  linker.Finish();
  auto tracks = linker.TakeFinished();
  ASSERT_EQ(tracks.size(), 3u);
  for (const Track& t : tracks) {
    const double y = t.points[0].y;
    const int missing = y == 50 ? -1 : y == 250 ? 1 : 4;
    EXPECT_NE(y, 150);
    EXPECT_EQ(t.points.size(), missing < 0 ? 10u : 9u);
    for (const TrackPoint& p : t.points) {
      EXPECT_EQ(p.y, y);
      EXPECT_EQ(p.x, 10 + 5 * p.frame);
      EXPECT_NE(p.frame, missing);
    }
  }
  EXPECT_EQ(linker.stats().weak_links, 3);
  EXPECT_EQ(linker.stats().weak_unlinked, 12);  // B's ten, C's and D's one each
  EXPECT_EQ(linker.stats().tracks_started, 3);
}

TEST(LinkerTest, LinksAcrossTheGridEdgesAndSparseFrames) {
  LinkerOptions o;
  o.prior_dx_px = 3;
  Linker linker(o);
  auto det = [](int f, double x, double y) {
    Detection d;
    d.frame = f;
    d.x = x;
    d.y = y;
    return d;
  };
  for (int f = 0; f < 8; ++f) {
    std::vector<Detection> ds;
    ds.push_back(det(f, -30 + 3.0 * f, -5 - 0.5 * f));  // moves out of the top-left corner
    if (f % 2 == 0) ds.push_back(det(f, 900 + 3.0 * f, 700));
    if (f == 5) ds.clear();  // an empty frame, bridged (max_gap 2)
    linker.AddFrame(f, ds);
  }
  linker.Finish();
  std::vector<Track> tracks = linker.TakeFinished();
  ASSERT_FALSE(tracks.empty());
  std::sort(tracks.begin(), tracks.end(),
            [](const Track& a, const Track& b) { return a.points.size() > b.points.size(); });
  EXPECT_EQ(tracks[0].points.size(), 7u);  // frames 0-4, 6, 7
  for (const TrackPoint& p : tracks[0].points) EXPECT_LT(p.x, 0);
  ASSERT_EQ(tracks.size(), 2u);
  EXPECT_EQ(tracks[1].points.size(), 4u);  // frames 0, 2, 4, 6
  for (const TrackPoint& p : tracks[1].points) EXPECT_GT(p.x, 800);
  EXPECT_EQ(linker.stats().gap_links, 4);  // 4 -> 6 for the first grain, every link of the second
}

// Adaptive gate: a grain on an exact straight path (prediction errors 0) whose detection is
// missing in frame 6 while a distractor sits 2.5 px from its prediction: with gate_sigma the gate
// has shrunk to min_search_radius_px (1.5 px) and the distractor starts its own track; with the
// fixed 4 px gate the track takes the distractor. In frame 7 the distractor's one-point track
// (wide gate) competes with the grain's track for its detection: with established_first, or in
// one stage with normalised costs, the grain keeps it and the gap is bridged; in one stage with
// squared-distance costs the new track takes it.
TEST(LinkerTest, AdaptiveGateRejectsADistractorNearAQuietTrack) {
  auto run = [](double gate_sigma, bool established_first, bool normalised = true) {
    LinkerOptions o;
    o.prior_dx_px = 5;
    o.gate_sigma = gate_sigma;
    o.established_first = established_first;
    o.normalised_cost = normalised;
    o.backward_sigma = 0;  // the forward gate alone
    Linker linker(o);
    for (int f = 0; f < 10; ++f) {
      std::vector<Detection> ds;
      Detection d;
      d.frame = f;
      d.x = 10 + 5.0 * f;
      d.y = 50 + 1.0 * f;
      if (f != 6) ds.push_back(d);
      if (f == 6) {
        d.y += 2.5;  // the distractor
        ds.push_back(d);
      }
      linker.AddFrame(f, ds);
    }
    linker.Finish();
    std::vector<Track> tracks = linker.TakeFinished();
    for (const Track& t : tracks) {
      if (t.points.front().frame != 0) continue;
      bool took_distractor = false;
      for (const TrackPoint& p : t.points) took_distractor |= p.frame == 6;
      return std::make_pair(took_distractor, t.points.size());
    }
    return std::make_pair(false, size_t{0});
  };
  const auto adaptive = run(4, true), one_stage = run(4, false), fixed = run(0, true);
  const auto squared = run(4, false, false);
  EXPECT_FALSE(adaptive.first);
  EXPECT_EQ(adaptive.second, 9u);  // frames 0-5 and 7-9, the gap bridged
  EXPECT_FALSE(one_stage.first);
  EXPECT_EQ(one_stage.second, 9u);
  EXPECT_FALSE(squared.first);
  EXPECT_EQ(squared.second, 7u);  // frames 0-5 and 8: frame 7 went to the distractor's track
  EXPECT_TRUE(fixed.first);
}

// Detections with non-finite or huge coordinates (a corrupt input) take no grid cell or are put
// in coarse cells; the ordinary grain beside them still links in every frame.
TEST(LinkerTest, NonFiniteAndFarDetectionsDoNotBreakTheGrid) {
  LinkerOptions o;
  o.prior_dx_px = 2;
  Linker linker(o);
  for (int f = 0; f < 6; ++f) {
    std::vector<Detection> ds(3);
    for (Detection& d : ds) d.frame = f;
    ds[0].x = 100 + 2.0 * f;
    ds[0].y = 40;
    ds[1].x = std::numeric_limits<double>::quiet_NaN();
    ds[1].y = 5;
    ds[2].x = 1e12;
    ds[2].y = -1e12;
    linker.AddFrame(f, ds);
  }
  linker.Finish();
  size_t longest = 0;
  for (const Track& t : linker.TakeFinished()) longest = std::max(longest, t.points.size());
  EXPECT_EQ(longest, 6u);
}

// One grain per frame at x = 10 + 5 f, y = y_of(f), through a linker with the fixed 4 px forward
// gate (which accepts every link of these paths) and the given backward_sigma: the sorted track
// lengths and the linker's statistics.
std::pair<std::vector<size_t>, LinkStats> LinkOneDetectionPerFrame(
    double backward_sigma, int frames, const std::function<double(int)>& y_of) {
  LinkerOptions o;
  o.prior_dx_px = 5;
  o.gate_sigma = 0;
  o.backward_sigma = backward_sigma;
  Linker linker(o);
  for (int f = 0; f < frames; ++f) {
    Detection d;
    d.frame = f;
    d.x = 10 + 5.0 * f;
    d.y = y_of(f);
    linker.AddFrame(f, {d});
  }
  linker.Finish();
  std::vector<size_t> lengths;
  for (const Track& t : linker.TakeFinished()) lengths.push_back(t.points.size());
  std::sort(lengths.begin(), lengths.end());
  return {lengths, linker.stats()};
}

// Forward-backward consistency: a track that follows grain A (velocity (5, 0) px/frame) to the
// point X where grain B (velocity (5, 2)) crosses it, and then grain B (the only detection in
// each frame; the forward prediction accepts every link). Predicting frame 4 backwards from X and
// the next two points of B misses A's frame-4 position by 2 px, more than the gate: the track is
// split into A's frames 0-4 and frames 5-11. A straight track is left whole.
TEST(LinkerTest, BackwardPredictionSplitsATrackThatSwitchesGrains) {
  auto run = [](double backward_sigma, bool switch_grain) {
    return LinkOneDetectionPerFrame(backward_sigma, 12, [&](int f) {
      return 50 + (switch_grain && f > 5 ? 2.0 * (f - 5) : 0.0);
    });
  };
  EXPECT_EQ(run(0, true).first, std::vector<size_t>({12}));
  const auto split = run(4, true);
  EXPECT_EQ(split.first, std::vector<size_t>({5, 7}));
  EXPECT_EQ(split.second.backward_cuts, 1);
  EXPECT_EQ(run(4, false).first, std::vector<size_t>({12}));
}

// A new track's wide gate must not take an established track's detection: with squared
// distances and squared gates as costs, leaving the new track unlinked (25^2) costs more than
// moving the established track's detection to it (10^2 + 1.5^2), and the grain's track breaks.
TEST(LinkerTest, NewTrackDoesNotTakeAnEstablishedTracksDetection) {
  auto run = [](bool normalised) {
    LinkerOptions o;
    o.prior_dx_px = 5;
    o.normalised_cost = normalised;
    Linker linker(o);
    for (int f = 0; f < 9; ++f) {
      std::vector<Detection> dets(1);
      dets[0].frame = f;
      dets[0].x = 10 + 5.0 * f;  // the grain
      dets[0].y = 50;
      if (f == 5) {  // a one-frame detection whose prior prediction is 10 px from the grain's
        dets.push_back(dets[0]);
        dets[1].y = 60;
      }
      linker.AddFrame(f, dets);
    }
    linker.Finish();
    size_t longest = 0;
    for (const Track& t : linker.TakeFinished()) longest = std::max(longest, t.points.size());
    return longest;
  };
  EXPECT_EQ(run(true), 9u);
  EXPECT_LT(run(false), 9u);
}

// A grain missing for 4 frames (beyond max_gap = 2) under gravity: its two pieces are joined
// when stitching is on (the straight lines under gravity meet exactly); a grain starting in the
// same frame 8 px away is not joined to it; with stitching off the pieces stay apart.
TEST(LinkerTest, StitchesTrackPiecesAcrossALongGap) {
  auto run = [](int stitch_max_gap) {
    LinkerOptions o;
    o.prior_dx_px = 5;
    o.gravity_px = 0.2;
    o.stitch_max_gap = stitch_max_gap;
    Linker linker(o);
    for (int f = 0; f < 20; ++f) {
      std::vector<Detection> dets;
      Detection d;
      d.frame = f;
      if (f < 8 || f > 11) {  // frames 8-11 missing
        d.x = 10 + 5.0 * f;
        d.y = 50 - 3.0 * f + 0.1 * f * f;
        dets.push_back(d);
      }
      if (f >= 12) {  // another grain, starting where the first reappears
        d.x = 10 + 5.0 * f;
        d.y = 50 - 3.0 * f + 0.1 * f * f + 8.0;
        dets.push_back(d);
      }
      linker.AddFrame(f, dets);
    }
    linker.Finish();
    std::vector<size_t> lengths;
    for (const Track& t : linker.TakeFinished()) lengths.push_back(t.points.size());
    std::sort(lengths.begin(), lengths.end());
    return std::make_pair(lengths, linker.stats().stitches);
  };
  EXPECT_EQ(run(4), std::make_pair(std::vector<size_t>({8, 16}), 1L));
  EXPECT_EQ(run(3), std::make_pair(std::vector<size_t>({8, 8, 8}), 0L));  // the gap is 4
  EXPECT_EQ(run(-1), std::make_pair(std::vector<size_t>({8, 8, 8}), 0L));
}

// Streak shape against the track's speed (exposure of one frame, so a grain moving 10 px per
// frame draws a 10 px streak): a detection drawn 16 px long (two grains' images fitted as one)
// 1.2 px off the grain's path, inside the gate, is not linked, the gap is bridged; a last
// detection drawn 2 px long (a grain leaving the sheet during the exposure) or 14 px long is
// dropped; a 9 px one is kept. With exposure_frames 0 neither check applies: the track takes
// the merged image, and the backward check then cuts it in two.
TEST(LinkerTest, StreakLengthMustFitTheTracksSpeed) {
  auto run = [](double exposure_frames, double last_length) {
    LinkerOptions o;
    o.prior_dx_px = 10;
    o.exposure_frames = exposure_frames;
    Linker linker(o);
    for (int f = 0; f < 12; ++f) {
      Detection d;
      d.frame = f;
      d.x = 10 + 10.0 * f;
      d.y = f == 6 ? 51.2 : 50;  // the merged image's centre lies between the two grains
      d.streak_length = f == 6 ? 16 : (f == 11 ? last_length : 10);
      linker.AddFrame(f, {d});
    }
    linker.Finish();
    std::vector<Track> tracks = linker.TakeFinished();
    std::sort(tracks.begin(), tracks.end(),
              [](const Track& a, const Track& b) { return a.points.size() > b.points.size(); });
    std::vector<int> frames;
    for (const TrackPoint& p : tracks.front().points) frames.push_back(p.frame);
    return std::make_pair(frames, linker.stats().partial_ends);
  };
  const auto shaped = run(1, 2), kept_end = run(1, 9), off = run(0, 2);
  // 14 px: linked (under 10 x 1.2 + 3), but over the end test's 10 x 1.1 + 2.
  const auto long_end = run(1, 14);
  EXPECT_EQ(long_end, shaped);
  EXPECT_EQ(shaped.first, std::vector<int>({0, 1, 2, 3, 4, 5, 7, 8, 9, 10}));
  EXPECT_EQ(shaped.second, 1);
  EXPECT_EQ(kept_end.first, std::vector<int>({0, 1, 2, 3, 4, 5, 7, 8, 9, 10, 11}));
  EXPECT_EQ(kept_end.second, 0);
  EXPECT_EQ(off.first.size(), 6u);
  EXPECT_EQ(off.second, 0);
}

// Two grains start side by side in frame 0: A fast (20 px/frame, drawing a 10 px streak in half
// a frame's exposure), B slow (5 px/frame, a 2.5 px image: no streak prior). Around the
// mean-flow prior (12 px/frame) neither first link is made (the cheaper assignment would swap
// them, and the swapped streak lengths do not fit the speeds), so both tracks lose frame 0; A's
// own streak predicts it where it is, and both tracks are whole.
TEST(LinkerTest, OnePointTracksPredictFromTheirOwnStreak) {
  auto track_lengths = [](double streak_prior_rel) {
    LinkerOptions o;
    o.prior_dx_px = 12;
    o.exposure_frames = 0.5;
    o.streak_prior_rel = streak_prior_rel;
    Linker linker(o);
    for (int f = 0; f < 6; ++f) {
      Detection a, b;
      a.frame = b.frame = f;
      a.x = 10 + 20.0 * f;
      a.y = 50;
      a.streak_length = 10;
      a.streak_angle = 0;
      b.x = 12 + 5.0 * f;
      b.y = 53;
      b.streak_length = 2.5;
      linker.AddFrame(f, {a, b});
    }
    linker.Finish();
    // Points of the tracks starting on A's and on B's image in frame 0 that keep their grain (0:
    // none).
    std::pair<size_t, size_t> n{0, 0};
    for (const Track& t : linker.TakeFinished()) {
      if (t.points[0].frame != 0) continue;
      const int grain = t.points[0].detection;
      bool pure = true;
      for (const TrackPoint& p : t.points) pure = pure && p.detection == grain;
      if (pure) (grain == 0 ? n.first : n.second) = t.points.size();
    }
    return n;
  };
  EXPECT_EQ(track_lengths(0.15), std::make_pair(size_t{6}, size_t{6}));
  EXPECT_EQ(track_lengths(0), std::make_pair(size_t{0}, size_t{0}));  // frame 0 in neither
}

// The last two links have no three points after them for the backward prediction: a track whose
// last point (or last two) is a neighbour's image inside the forward gate ends before it.
TEST(LinkerTest, ForwardCheckEndsATrackWhoseTailSwitchesGrains) {
  auto run = [](double backward_sigma, int switched_points) {
    const int n = 12;
    const auto r = LinkOneDetectionPerFrame(backward_sigma, n, [&](int f) {
      const int into = f - (n - switched_points) + 1;  // > 0 on the neighbour's points
      return 50 + (into > 0 ? 2.5 * into : 0.0);
    });
    return std::make_tuple(r.first, r.second.tail_cuts, r.second.backward_cuts);
  };
  EXPECT_EQ(run(4, 1), std::make_tuple(std::vector<size_t>({1, 11}), 1L, 0L));
  EXPECT_EQ(run(4, 2), std::make_tuple(std::vector<size_t>({2, 10}), 1L, 0L));
  EXPECT_EQ(run(0, 1), std::make_tuple(std::vector<size_t>({12}), 0L, 0L));
  EXPECT_EQ(run(4, 0), std::make_tuple(std::vector<size_t>({12}), 0L, 0L));
}

}  // namespace
}  // namespace splash::tracking

namespace splash::tracking {
namespace {

// Walkers 30 px apart taking Gaussian steps of `step` px rms per frame (Brownian tracers), or
// moving `drift` px per frame to +x; exact positions.
std::vector<std::vector<Detection>> Walkers(int frames, double step, double drift, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> n(0, step);
  std::vector<std::array<double, 2>> p;
  for (int k = 0; k < 30; ++k) p.push_back({15.0 + 30 * (k % 6), 15.0 + 30 * (k / 6)});
  std::vector<std::vector<Detection>> out(frames);
  for (int f = 0; f < frames; ++f) {
    for (auto& q : p) {
      if (f > 0) {
        q[0] += drift + n(rng);
        q[1] += n(rng);
      }
      Detection d;
      d.frame = f;
      d.x = q[0];
      d.y = q[1];
      out[f].push_back(d);
    }
  }
  return out;
}

// Tracks of >= `frames` points from linking `dets` with `o`, and the linker's statistics.
std::pair<int, LinkStats> WholeTracks(const LinkerOptions& o,
                                      const std::vector<std::vector<Detection>>& dets) {
  Linker l(o);
  for (size_t f = 0; f < dets.size(); ++f) l.AddFrame(static_cast<int>(f), dets[f]);
  l.Finish();
  int whole = 0;
  for (const Track& t : l.TakeFinished()) whole += t.points.size() == dets.size();
  return {whole, l.stats()};
}

// Brownian tracers (1.2 px rms steps): the nearest model follows every one whole; the ballistic
// model under a large gravity (a physical calibration of tracers in water) sends its two-point
// predictions off, and the motion check says so, naming a better model.
TEST(LinkerTest, NearestFollowsBrownianTracersAndTheCheckFlagsBallistic) {
  const auto dets = Walkers(30, 1.2, 0, 3);
  LinkerOptions nearest;
  nearest.motion = MotionModel::kNearest;
  nearest.search_radius_px = 6;
  const auto [whole, stats] = WholeTracks(nearest, dets);
  EXPECT_EQ(whole, 30);
  EXPECT_EQ(MotionAdvice(stats, MotionModel::kNearest), "");
  LinkerOptions ballistic = nearest;
  ballistic.motion = MotionModel::kBallistic;
  ballistic.gravity_px = 20;  // px/frame^2
  const auto [whole_b, stats_b] = WholeTracks(ballistic, dets);
  EXPECT_LT(whole_b, 5);
  const std::string advice = MotionAdvice(stats_b, MotionModel::kBallistic);
  EXPECT_NE(advice.find("try --motion nearest"), std::string::npos) << advice;
  EXPECT_GT(stats_b.hits_nearest, 0.9 * stats_b.predictions);
}

// Tracers drifting 7 px per frame with 0.3 px jitter, gate 4 px: constant velocity follows them
// all; nearest (the last position) cannot.
TEST(LinkerTest, ConstantVelocityFollowsDriftingTracers) {
  const auto dets = Walkers(20, 0.3, 7, 4);
  LinkerOptions cv;
  cv.motion = MotionModel::kConstantVelocity;
  cv.prior_dx_px = 7;  // the first link of each track, from the mean-flow prior
  const auto [whole, stats] = WholeTracks(cv, dets);
  EXPECT_EQ(whole, 30);
  EXPECT_EQ(MotionAdvice(stats, MotionModel::kConstantVelocity), "");
  LinkerOptions nearest = cv;
  nearest.motion = MotionModel::kNearest;
  const int whole_n = WholeTracks(nearest, dets).first;
  EXPECT_EQ(whole_n, 0);
}

// With an exposure (a calibrated recording) the nearest model's streak-length gate takes the
// speed of the last step (its prediction carries none): tracers moving 4 px per frame, drawn
// as 4 px streaks over an exposure of one frame, are followed whole; 12 px streaks are not this
// speed's and are refused.
TEST(LinkerTest, NearestGatesStreaksByTheLastStep) {
  auto dets = Walkers(10, 0.2, 4, 8);
  for (auto& frame : dets) {
    for (Detection& d : frame) d.streak_length = 4;  // longer than streak_excess_px (3)
  }
  LinkerOptions o;
  o.motion = MotionModel::kNearest;
  o.search_radius_px = 6;
  o.exposure_frames = 1;
  EXPECT_EQ(WholeTracks(o, dets).first, 30);
  for (auto& frame : dets) {
    for (Detection& d : frame) d.streak_length = 12;
  }
  EXPECT_EQ(WholeTracks(o, dets).first, 0);
}

TEST(LinkerTest, MotionModelNames) {
  for (MotionModel m :
       {MotionModel::kBallistic, MotionModel::kConstantVelocity, MotionModel::kNearest}) {
    auto back = ParseMotionModel(MotionModelName(m), "link.motion");
    ASSERT_TRUE(back);
    EXPECT_EQ(*back, m);
  }
  auto bad = ParseMotionModel("brownian", "link.motion");
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("link.motion"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
