// Streak candidates by integrated signal (issue 23: detection whose efficiency does not depend on
// a grain's speed). A grain's image smeared into a streak of length L spreads its light over L
// spot widths, so the peak of the spot-smoothed image falls about as 1 / sqrt(L) of the
// matched-filter SNR and long faint streaks never pass a spot threshold although their whole
// signal would. Here the spot-smoothed image is averaged again along line segments of a bank of
// lengths and orientations (an oriented matched filter for a Gaussian streak of that length:
// the spot Gaussian convolved with the segment), each response is divided by its own noise (the
// robust sd of that filtered image), and the best normalised response per pixel is searched
// for maxima. A streak then passes the threshold when its integrated SNR does, at any length in
// the bank, up to the bank's mismatch loss (about 10 % of the SNR between lengths a factor 2
// apart, 6 % between orientations 15 degrees apart at L = 8 spot sigmas).
// Units: pixels, angles in degrees from +x towards +y (image, y down). Pure functions;
// thread-compatible (no shared state).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace splash::tracking {

struct OrientedCandidate {
  int row = 0, col = 0;
  double length_px = 0;  // the best filter's length
  double angle_deg = 0;  // the best filter's orientation, [0, 180)
  double snr = 0;        // its response in units of its own noise sd
};

struct OrientedBank {
  std::vector<double> lengths_px;  // each > 0
  int angles = 12;                 // orientations over [0, 180)
};

// The bank's lengths for streaks up to max_length_px: 4 spot sigmas, then doubling, the last
// one max_length_px (empty when max_length_px < 4 spot sigmas: no streak is long enough to
// need it).
std::vector<double> OrientedLengths(double spot_sigma_px, double max_length_px);

// The line kernel of length `length_px` at `angle_deg`: the segment sampled every 0.1 px and
// split bilinearly onto the pixels, normalised to sum 1 (CV_32F, odd square size).
cv::Mat LineKernel(double length_px, double angle_deg);

// Maxima (3 x 3) of the best normalised response of `smooth` (the spot-smoothed,
// background-subtracted image, CV_32F) over the bank that reach `threshold_sigma`, at least
// `margin` px from the frame edge, in raster order.
std::vector<OrientedCandidate> OrientedCandidates(const cv::Mat& smooth, const OrientedBank& bank,
                                                  double threshold_sigma, int margin);

}  // namespace splash::tracking
