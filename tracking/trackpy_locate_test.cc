#include "tracking/trackpy_locate.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <map>

#include "core/table.h"
#include "tracking/frame_source.h"

namespace splash::tracking {
namespace {

// Two bright discs and a dimmer one within the separation of the first: the two are found at
// their centres, the dimmer neighbour dropped; a mass cut above the smaller disc's mass drops it.
TEST(TrackpyLocateTest, FindsDiscsKeepsTheBrighterOfCloseOnes) {
  cv::Mat f(60, 80, CV_32F, cv::Scalar(10 / 255.0));
  auto disc = [&](int cx, int cy, double level, int rad) {
    for (int y = -rad; y <= rad; ++y) {
      for (int x = -rad; x <= rad; ++x) {
        if (x * x + y * y <= rad * rad) f.at<float>(cy + y, cx + x) = level / 255.0;
      }
    }
  };
  disc(20, 20, 200, 2);
  disc(27, 22, 120, 2);  // 7.3 px from the first: within the separation (12 px)
  disc(55, 40, 150, 1);
  TrackpyLocateOptions o;
  o.diameter = 7;
  o.separation = 12;
  const auto all = TrackpyLocate(f, o);
  ASSERT_EQ(all.size(), 2u);
  std::map<int, TrackpyFeature> by_x;
  for (const auto& t : all) by_x[static_cast<int>(std::lround(t.x))] = t;
  ASSERT_TRUE(by_x.count(20) && by_x.count(55));
  EXPECT_NEAR(by_x[20].y, 20, 0.35);  // the dimmer disc pulls a little at the window's edge
  EXPECT_NEAR(by_x[55].x, 55, 1e-9);
  EXPECT_NEAR(by_x[55].y, 40, 1e-9);
  EXPECT_GT(by_x[20].mass, by_x[55].mass);
  o.minmass = 0.5 * (by_x[20].mass + by_x[55].mass);
  const auto bright = TrackpyLocate(f, o);
  ASSERT_EQ(bright.size(), 1u);
  EXPECT_EQ(std::lround(bright[0].x), 20);
}

// trackpy 0.6.4's own features on the walkthrough's 20 frames (../shared/data/real), with its
// settings: the same features, at the same positions and masses.
TEST(TrackpyLocateTest, ReproducesTrackpyOnItsWalkthroughFrames) {
  const std::filesystem::path dir = "../shared/data/real/trackpy_bulk_water";
  if (!std::filesystem::exists(dir)) GTEST_SKIP() << dir << " is absent";
  FrameSourceOptions fo;
  fo.channel = 1;
  fo.dark_particles = true;
  auto src = FrameSource::Open(dir / "frames", fo);
  ASSERT_TRUE(src) << src.error().message;
  auto ref = core::ReadCsv(dir / "trackpy_trajectories.csv");
  ASSERT_TRUE(ref) << ref.error().message;
  std::map<int, std::vector<std::array<double, 3>>> want;
  for (size_t i = 0; i < ref->num_rows(); ++i) {
    want[static_cast<int>(ref->Get("frame").values[i])].push_back(
        {ref->Get("x").values[i], ref->Get("y").values[i], ref->Get("mass").values[i]});
  }
  TrackpyLocateOptions o;
  o.diameter = 11;
  o.minmass = 20;
  cv::Mat frame;
  int index = 0;
  size_t total = 0, matched = 0, found = 0;
  double worst = 0, worst_mass = 0;
  while (*(*src)->Next(&frame, &index)) {
    const auto got = TrackpyLocate(frame, o);
    found += got.size();
    for (const auto& w : want[index]) {
      ++total;
      for (const auto& g : got) {
        const double d = std::hypot(g.x - w[0], g.y - w[1]);
        if (d < 1e-6) {
          ++matched;
          worst = std::max(worst, d);
          worst_mass = std::max(worst_mass, std::fabs(g.mass - w[2]));
          break;
        }
      }
    }
  }
  EXPECT_EQ(total, 11438u);
  EXPECT_EQ(found, total);
  EXPECT_EQ(matched, total);
  EXPECT_LT(worst, 1e-9);
  EXPECT_LT(worst_mass, 1e-9);
}

}  // namespace
}  // namespace splash::tracking
