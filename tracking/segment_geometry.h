// Geometry of line segments and axes in the image plane (px, y down), shared by the detector
// (streak images, non-maximum suppression) and the pipeline (streaks against the track's
// velocity). Header-only; pure functions.
#pragma once

#include <algorithm>
#include <cmath>

namespace splash::tracking {

// Squared distance of the point (dx, dy), relative to a segment's centre, from the segment of
// half-length h along the unit axis (ct, st).
inline double SegmentDistance2(double dx, double dy, double ct, double st, double h) {
  const double along = std::clamp(dx * ct + dy * st, -h, h);
  const double ex = dx - along * ct, ey = dy - along * st;
  return ex * ex + ey * ey;
}

// A segment's angle (radians, any turn) in degrees in (-90, 90]: a segment's angle is modulo
// 180.
inline double SegmentAngleDeg(double rad) {
  double deg = std::fmod(rad * 180 / M_PI, 180.0);
  if (deg > 90) deg -= 180;
  if (deg <= -90) deg += 180;
  return deg;
}

// The angle between two axes a and b (undirected lines), in [0, half_turn / 2]: |a - b| modulo
// half a turn, folded. The unit is the caller's: half_turn is M_PI for radians, 180 for degrees.
inline double AxisDifference(double a, double b, double half_turn) {
  const double d = std::fmod(std::fabs(a - b), half_turn);
  return std::min(d, half_turn - d);
}

}  // namespace splash::tracking
