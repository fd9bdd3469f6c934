#include "tracking/detection_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <vector>

namespace splash::tracking {
namespace {

std::vector<Detection> RandomDetections(int n, double width, double height, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0, width), uy(0, height);
  std::vector<Detection> dets(n);
  for (Detection& d : dets) {
    d.x = ux(rng);
    d.y = uy(rng);
  }
  return dets;
}

// Every detection within r of a query point is visited (the grid's cells cover the square of
// half-side r), with its squared distance; also on a long thin frame, whose cells grow.
TEST(DetectionGridTest, VisitsEveryDetectionWithinTheRadius) {
  for (const auto& [w, h] : {std::pair{500.0, 400.0}, std::pair{20000.0, 10.0}}) {
    const std::vector<Detection> dets = RandomDetections(800, w, h, 5);
    DetectionGrid grid;
    grid.Build(dets, 10);
    ASSERT_TRUE(grid.any());
    std::mt19937 rng(9);
    std::uniform_real_distribution<double> ux(-20, w + 20), uy(-20, h + 20);
    for (int q = 0; q < 200; ++q) {
      const double px = ux(rng), py = uy(rng), r = 15;
      std::set<int> expected, found;
      for (int j = 0; j < static_cast<int>(dets.size()); ++j) {
        if (std::hypot(dets[j].x - px, dets[j].y - py) <= r) expected.insert(j);
      }
      grid.ForEachNear(px, py, r, [&](int j, double d2) {
        EXPECT_DOUBLE_EQ(d2, std::pow(dets[j].x - px, 2) + std::pow(dets[j].y - py, 2));
        if (d2 <= r * r) found.insert(j);
        return true;
      });
      EXPECT_EQ(found, expected);
      EXPECT_EQ(grid.AnyWithin(px, py, r), !expected.empty());
    }
  }
}

TEST(DetectionGridTest, NonFiniteDetectionsTakeNoCellAndFarQueriesFindNothing) {
  std::vector<Detection> dets(2);
  dets[0].x = 10;
  dets[0].y = 10;
  dets[1].x = std::numeric_limits<double>::quiet_NaN();
  dets[1].y = 10;
  DetectionGrid grid;
  grid.Build(dets, 5);
  int visits = 0;
  grid.ForEachNear(10, 10, 1e6, [&](int j, double) {
    EXPECT_EQ(j, 0);
    ++visits;
    return true;
  });
  EXPECT_EQ(visits, 1);
  EXPECT_FALSE(grid.AnyWithin(1e9, 1e9, 5));
  EXPECT_FALSE(grid.AnyWithin(std::numeric_limits<double>::quiet_NaN(), 10, 5));
  // No finite detection: no cell at all.
  dets.erase(dets.begin());
  grid.Build(dets, 5);
  EXPECT_FALSE(grid.any());
  EXPECT_FALSE(grid.AnyWithin(0, 0, 100));
}

}  // namespace
}  // namespace splash::tracking
