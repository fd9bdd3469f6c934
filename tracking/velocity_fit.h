// Per-track local polynomial fits: at every point of a track, a least-squares quadratic in time
// over a window of `window` points (centred; shifted at the track ends) gives position,
// velocity and acceleration, with standard errors from the fit residuals (s^2 (X'X)^-1; with no
// residual degrees of freedom, from `position_sigma_px`). Units: px and frames. Pure, thread-safe.
//
// Track ends: a shifted window evaluates the quadratic off its centre, where the velocity's
// variance is many times the centred one's (7 points: 13x at the end point, 6x one point in).
// There the window grows, as far as the track allows, to `end_window` points (default 15: the
// end point's variance 1.4x the centred 7-point one's; the acceleration of a grain changes by a
// few per cent over 15 frames at the camera rates of docs/ptv.md, so the quadratic still holds).
#pragma once

#include <vector>

#include "core/error.h"
#include "tracking/linker.h"

namespace splash::tracking {

struct VelocityFitOptions {
  int window = 7;                   // points per fit (>= 3)
  int end_window = 15;              // points per fit where the window is shifted (>= window)
  double position_sigma_px = 0.05;  // floor for the residual sd
  // Short tracks (fewer than short_track_points points; 0: off): a quadratic's acceleration from
  // 3-4 points is noise (a 1.5 px error along a long streak gives ~37 g at 1 000 frames/s, 0.1 mm
  // px), so such a track is fitted as a whole, linear in time, with its acceleration fixed to
  // known_ax/ay_px (px/frame^2; splash track sets gravity, g~ towards the bed, and no drag). Its
  // points then report that acceleration, so no acceleration test can flag them; their velocity
  // errors come from the linear fit (from position_sigma_px where it has no residual dof). Tracks
  // of 2 points are fitted too.
  int short_track_points = 0;
  double known_ax_px = 0, known_ay_px = 0;
  core::Status Validate() const;
};

struct FittedPoint {
  int frame = 0;
  int detection = 0;
  double x = 0, y = 0;    // fitted position, px
  double vx = 0, vy = 0;  // px/frame
  double ax = 0, ay = 0;  // px/frame^2
  double sigma_vx = 0, sigma_vy = 0;
  double residual_rms = 0;  // px
  bool at_end = false;      // the window was shifted (track end)
};

// Tracks with fewer than 3 points give no fitted points (2 where short tracks are fitted with a
// known acceleration).
std::vector<FittedPoint> FitTrack(const Track& track, const VelocityFitOptions& o);

}  // namespace splash::tracking
