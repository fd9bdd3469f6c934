// Streak candidates by integrated signal, for a detection whose efficiency does not depend on a
// grain's speed. A grain's image smeared into a streak of length L spreads its light over L
// spot widths, so the peak of the spot-smoothed image falls about as 1 / sqrt(L) of the
// matched-filter SNR and long faint streaks never pass a spot threshold although their whole
// signal would. Here the spot-smoothed image is averaged again along line segments of a bank of
// lengths and orientations (an oriented matched filter for a Gaussian streak of that length:
// the spot Gaussian convolved with the segment), and a segment's mean is divided by the sd that
// the smoothed image's noise gives it (its robust sd `noise_sd` and its correlation, a Gaussian
// of sd sqrt(2) spot sigmas for white pixel noise). A streak then passes the threshold when its
// integrated SNR does, at any length in the bank, up to the bank's mismatch loss (about 10 % of
// the SNR between lengths a factor 2 apart, 6 % between orientations 15 degrees apart at L = 8
// spot sigmas).
//
// The bank is evaluated only where a streak can be: at seeds, the local maxima (3 x 3) of the
// smoothed image above seed_sigma noise sds (along a streak of SNR s the smoothed image still
// peaks at about s sqrt(2 sqrt(pi) sigma / L)); from each seed the best segment's centre is
// sought along its axis, one px at a time, within half its length. The cost is that of the seeds,
// not of the frame.
// Units: pixels, angles in degrees from +x towards +y (image, y down), in [0, 180). Pure
// functions; thread-compatible (no shared state).
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace splash::tracking {

struct OrientedCandidate {
  int row = 0, col = 0;  // the best segment's centre (nearest pixel)
  double length_px = 0;  // the best filter's length
  double angle_deg = 0;  // the best filter's orientation, [0, 180)
  double snr = 0;        // its response in units of its noise sd
};

struct OrientedBank {
  std::vector<double> lengths_px;  // each > 0
  int angles = 12;                 // orientations over [0, 180)
  double spot_sigma_px = 1;        // of the smoothing (for the noise correlation)
  double seed_sigma = 3;           // seeds: maxima of the smoothed image above this many sds
};

// The bank's lengths for streaks up to max_length_px: 4 spot sigmas, then doubling, and
// max_length_px itself where it is more than sqrt(2) x the last of them (empty when
// max_length_px < 4 spot sigmas: no streak is long enough to need it).
std::vector<double> OrientedLengths(double spot_sigma_px, double max_length_px);

// The noise sd of the mean of a smoothed image (spot sigma s, noise sd 1) over `n` points spaced
// `step` px along a line: sqrt(sum_ij exp(-(i - j)^2 step^2 / (4 s^2))) / n.
double SegmentNoiseFactor(int n, double step, double spot_sigma_px);

// Candidates of streaks in `smooth` (the spot-smoothed, background-subtracted image, CV_32F;
// `median` and `noise_sd` its level and robust sd) whose best segment mean reaches
// threshold_sigma noise sds, at least `margin` px from the frame edge; of candidates closer than
// half the shorter one's length plus 2 spot sigmas only the stronger is kept. In raster order.
std::vector<OrientedCandidate> OrientedCandidates(const cv::Mat& smooth, double median,
                                                  double noise_sd, const OrientedBank& bank,
                                                  double threshold_sigma, int margin);

}  // namespace splash::tracking
