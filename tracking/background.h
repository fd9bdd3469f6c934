// The background a frame is compared with before detection (tracking/detector.h subtracts it):
// - median: the per-pixel temporal median of a sliding window of frames (BackgroundModel). Right
//   for wind-tunnel recordings with a static bed and moving grains; it erases static and slow
//   particles, and needs a window of frames.
// - bandpass: the frame's own local mean over a (2 h + 1)^2 box, h about a particle diameter
//   (trackpy's bandpass background; the detector's Gaussian smoothing is the other half of the
//   band-pass). Right for static or slow particles and single frames; a large bright object (a
//   bed band) is not removed.
// - none: the frame's own median level only (a uniform background).
// Frames are CV_32F. Not thread-safe (BackgroundModel); the functions are.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

#include "core/error.h"

namespace splash::tracking {

enum class BackgroundMode { kAuto, kMedian, kBandpass, kNone };

// "auto", "median", "bandpass", "none"; kInvalidArgument naming `key` otherwise.
core::Result<BackgroundMode> ParseBackgroundMode(const std::string& name, const std::string& key);
const char* BackgroundModeName(BackgroundMode mode);

// The local mean of `frame` over a (2 half_width + 1)^2 box (edges reflected), into *out.
void BandpassBackground(const cv::Mat& frame, int half_width, cv::Mat* out);
// A frame of `frame`'s median value (from every 4th pixel of every 4th row), into *out.
void UniformBackground(const cv::Mat& frame, cv::Mat* out);

// Background: the per-pixel temporal median of a sliding window of frames, recomputed every
// `update` frames. Not thread-safe.
class BackgroundModel {
 public:
  BackgroundModel(int window, int update) : window_(window), update_(update) {}
  void Add(const cv::Mat& frame);
  const cv::Mat& Current();  // median of the frames in the window
  bool empty() const { return frames_.empty(); }

 private:
  int window_, update_;
  std::vector<cv::Mat> frames_;
  size_t next_ = 0;
  int since_update_ = 0;
  cv::Mat median_;
  bool stale_ = true;
};

}  // namespace splash::tracking
