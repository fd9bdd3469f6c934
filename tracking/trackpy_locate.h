// TrackpyLocate: trackpy's rule for which features a frame holds (trackpy 0.6 `locate` with
// preprocess=True, the Python engine), for `detect.candidates = "trackpy"`: the detector then
// refines exactly trackpy's features with its own fits, so that a user moving from trackpy finds
// the same particles (with splash's sub-pixel positions, which do not lock to pixels).
//
// The steps, as trackpy performs them on an integer image (`full_scale` > 1: the frame times
// full_scale, rounded, is the camera's counts) or a float one (full_scale = 1):
//   1. band-pass: a Gaussian of sigma `noise_size` (truncated at 4 sigma, zero padding) minus a
//      boxcar of `smoothing_size` (edge-replicated; on integer images each 1-D pass is truncated
//      to an integer, as scipy's uniform_filter1d writes into the integer input), values below 1
//      (1/255 for floats) set to 0;
//   2. scaled to 0-255 and truncated to integers (255 / its maximum: trackpy's convert_to_int);
//   3. local maxima of a grey dilation over a box of int(2 separation / sqrt 2) px (zero padding),
//      brighter than the `percentile` of the non-zero pixels, at least `margin` px from the edges
//      (max(diameter / 2, separation / 2 - 1, smoothing_size / 2));
//   4. each refined by the centre of mass over a disc of radius diameter / 2, moved by a pixel
//      while off by more than 0.6 px (at most 10 times); mass = the disc's sum;
//   5. of features closer than `separation`, the brighter (by mass) kept;
//   6. mass / scale > minmass kept (mass in the camera's counts for integer images).
// Positions: x = column, y = row (px, origin at the centre of the top-left pixel). Input: CV_32F,
// bright particles (already inverted for dark ones). Deterministic; thread-safe.
#pragma once

#include <opencv2/core.hpp>

#include <vector>

namespace splash::tracking {

struct TrackpyLocateOptions {
  int diameter = 11;        // odd, px (trackpy's `diameter`)
  double minmass = 0;       // counts (integer images) or full scale (floats)
  double separation = 0;    // px; 0: diameter + 1 (trackpy's default)
  double percentile = 64;   // trackpy's default
  double noise_size = 1;    // px, the Gaussian's sigma
  int smoothing_size = 0;   // odd, px; 0: diameter (trackpy's default)
  double full_scale = 255;  // the frame's full scale in counts (1: a float image)
};

struct TrackpyFeature {
  double x = 0, y = 0;  // px
  double mass = 0;      // trackpy's mass, counts (full scale for floats)
  double signal = 0;    // the peak of the scaled band-passed disc, as mass is scaled
};

std::vector<TrackpyFeature> TrackpyLocate(const cv::Mat& frame, const TrackpyLocateOptions& o);

}  // namespace splash::tracking
