#include "tracking/trackpy_comparison.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::tracking {
namespace {

core::Table MakeTable(const std::vector<std::string>& names,
                      const std::vector<std::vector<double>>& cols) {
  core::Table t;
  for (size_t k = 0; k < names.size(); ++k) t.AddColumn(names[k], "", false).values = cols[k];
  return t;
}

// Exact small case. trackpy: two trajectories of 5 frames (A at x = 10, B at x = 50) and one
// faint feature (mass 1, below the 20th percentile). splash: A found at every frame 0.2 px off,
// B missed at frame 2 and found 3 px off at frame 4, one detection of its own; tracks: A whole,
// B in two pieces (frames 0-1, 3-4).
TEST(TrackpyComparisonTest, ExactFiguresOnASmallCase) {
  std::vector<double> f, x, y, m, p;
  for (int k = 0; k < 5; ++k) {
    for (auto [xx, id] : {std::pair{10.0, 0.0}, std::pair{50.0, 1.0}}) {
      f.push_back(k);
      x.push_back(xx);
      y.push_back(20);
      m.push_back(100 + k);
      p.push_back(id);
    }
  }
  f.push_back(0);
  x.push_back(90);
  y.push_back(20);
  m.push_back(1);
  p.push_back(2);
  const core::Table tp = MakeTable({"frame", "x", "y", "mass", "particle"}, {f, x, y, m, p});
  std::vector<double> df, dx, dy;
  std::vector<double> kp, kf, kx, ky;
  for (int k = 0; k < 5; ++k) {
    df.push_back(k), dx.push_back(10.2), dy.push_back(20);
    kp.push_back(0), kf.push_back(k), kx.push_back(10.2), ky.push_back(20);
    if (k == 2) continue;
    const double bx = k == 4 ? 53.0 : 50.25;
    df.push_back(k), dx.push_back(bx), dy.push_back(20);
    kp.push_back(k < 2 ? 1 : 2), kf.push_back(k), kx.push_back(bx), ky.push_back(20);
  }
  df.push_back(3), dx.push_back(120.5), dy.push_back(60.5);  // splash's own detection
  const core::Table det = MakeTable({"frame", "x", "y"}, {df, dx, dy});
  // Track rows contiguous per track.
  std::vector<size_t> order(kp.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return kp[a] < kp[b]; });
  std::vector<double> sp, sf, sx, sy;
  for (size_t i : order)
    sp.push_back(kp[i]), sf.push_back(kf[i]), sx.push_back(kx[i]), sy.push_back(ky[i]);
  const core::Table trk = MakeTable({"particle", "frame", "x", "y"}, {sp, sf, sx, sy});
  auto c = CompareWithTrackpy(det, trk, tp, 1.0);
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->features, 11);
  EXPECT_EQ(c->detections, 10);
  // Above the 20th percentile (mass 1 and 100 are at or below it): 8 of A and B's frames 1-4,
  // found: A's 4 and B's frames 1 and 3 -> 6 of 8.
  EXPECT_DOUBLE_EQ(c->recall, 6.0 / 8);
  EXPECT_DOUBLE_EQ(c->recall_all, 8.0 / 11);
  EXPECT_DOUBLE_EQ(c->precision, 8.0 / 10);
  EXPECT_EQ(c->trajectories, 2);
  EXPECT_DOUBLE_EQ(c->trajectories_whole, 0.5);
  EXPECT_DOUBLE_EQ(c->trajectories_one_track, 0.5);
  EXPECT_EQ(c->links, 4 + 1 + 1);
  EXPECT_EQ(c->links_judged, 4 + 1);  // B's 3 -> 4 ends on an unmatched detection
  EXPECT_DOUBLE_EQ(c->links_in_trackpy, 1.0);
  // Per frame splash / trackpy: 2/3, 2/2, 1/2, 3/2, 2/2; the first farthest from 1 is frame 2's.
  EXPECT_DOUBLE_EQ(c->count_ratio_worst, 0.5);
  EXPECT_NEAR(c->count_ratio_mean, (2.0 / 3 + 1 + 0.5 + 1.5 + 1) / 5, 1e-12);
}

// Matching is one to one: two features 0.8 px apart share their nearest detection, which
// goes to the nearer one (whatever the row order); the other is not found, and a NaN mass is
// left out of the percentile.
TEST(TrackpyComparisonTest, ASharedDetectionGoesToTheNearestFeature) {
  for (bool swapped : {false, true}) {
    std::vector<double> x = {10.0, 10.8}, p = {0, 1};
    if (swapped) {
      std::swap(x[0], x[1]);
      std::swap(p[0], p[1]);
    }
    const core::Table tp =
        MakeTable({"frame", "x", "y", "mass", "particle"}, {{0, 0}, x, {5, 5}, {50, NAN}, p});
    const core::Table det = MakeTable({"frame", "x", "y"}, {{0}, {10.1}, {5}});
    const core::Table trk = MakeTable({"particle", "frame", "x", "y"}, {{0}, {0}, {10.1}, {5}});
    auto c = CompareWithTrackpy(det, trk, tp, 1.0);
    ASSERT_TRUE(c) << c.error().message;
    EXPECT_DOUBLE_EQ(c->recall_all, 0.5) << swapped;
    EXPECT_DOUBLE_EQ(c->precision, 1.0);
  }
}

TEST(TrackpyComparisonTest, MissingColumnIsNamed) {
  const core::Table tp = MakeTable({"frame", "x", "y"}, {{0}, {1}, {1}});
  const core::Table det = MakeTable({"frame", "x", "y"}, {{0}, {1}, {1}});
  const core::Table trk = MakeTable({"particle", "frame", "x", "y"}, {{0}, {0}, {1}, {1}});
  auto c = CompareWithTrackpy(det, trk, tp);
  ASSERT_FALSE(c);
  EXPECT_NE(c.error().message.find("'mass'"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
