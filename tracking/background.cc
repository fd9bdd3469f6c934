#include "tracking/background.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>

namespace splash::tracking {

core::Result<BackgroundMode> ParseBackgroundMode(const std::string& name, const std::string& key) {
  if (name == "auto") return BackgroundMode::kAuto;
  if (name == "median") return BackgroundMode::kMedian;
  if (name == "bandpass") return BackgroundMode::kBandpass;
  if (name == "none") return BackgroundMode::kNone;
  return core::Fail(core::ErrorCode::kInvalidArgument,
                    "{} must be \"auto\", \"median\", \"bandpass\" or \"none\", got \"{}\"", key,
                    name);
}

const char* BackgroundModeName(BackgroundMode mode) {
  switch (mode) {
    case BackgroundMode::kAuto:
      return "auto";
    case BackgroundMode::kMedian:
      return "median";
    case BackgroundMode::kBandpass:
      return "bandpass";
    case BackgroundMode::kNone:
      return "none";
  }
  return "?";
}

void BandpassBackground(const cv::Mat& frame, int half_width, cv::Mat* out) {
  const int n = 2 * std::max(half_width, 1) + 1;
  cv::blur(frame, *out, cv::Size(n, n), cv::Point(-1, -1), cv::BORDER_REFLECT);
}

void UniformBackground(const cv::Mat& frame, cv::Mat* out) {
  std::vector<float> v;
  v.reserve(static_cast<size_t>(frame.total() / 16 + 1));
  for (int r = 0; r < frame.rows; r += 4) {
    const float* p = frame.ptr<float>(r);
    for (int c = 0; c < frame.cols; c += 4) v.push_back(p[c]);
  }
  float med = 0;
  if (!v.empty()) {
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    med = v[v.size() / 2];
  }
  out->create(frame.size(), CV_32F);
  out->setTo(cv::Scalar(med));
}

void BackgroundModel::Add(const cv::Mat& frame) {
  if (static_cast<int>(frames_.size()) < window_) {
    frames_.push_back(frame.clone());
  } else {
    frame.copyTo(frames_[next_]);
    next_ = (next_ + 1) % frames_.size();
  }
  if (++since_update_ >= update_ || median_.empty()) stale_ = true;
}

const cv::Mat& BackgroundModel::Current() {
  if (!stale_ && !median_.empty()) return median_;
  since_update_ = 0;
  stale_ = false;
  const int n = static_cast<int>(frames_.size());
  median_.create(frames_[0].size(), CV_32F);
  // Per row, blocks of kBlock pixels: the n values of each pixel are sorted by an odd-even
  // transposition network of branch-free min/max steps that the compiler vectorises across the
  // block (n passes; the result is the exact upper median, as std::nth_element gives).
  constexpr int kBlock = 64;
  const int cols = median_.cols;
#pragma omp parallel
  {
    std::vector<float> buf(static_cast<size_t>(n) * kBlock);
#pragma omp for schedule(static)
    for (int r = 0; r < median_.rows; ++r) {
      float* out = median_.ptr<float>(r);
      for (int c0 = 0; c0 < cols; c0 += kBlock) {
        const int bw = std::min(kBlock, cols - c0);
        for (int k = 0; k < n; ++k) {
          const float* src = frames_[k].ptr<float>(r) + c0;
          std::copy(src, src + bw, buf.begin() + static_cast<size_t>(k) * kBlock);
        }
        for (int pass = 0; pass < n; ++pass) {
          for (int i = pass % 2; i + 1 < n; i += 2) {
            float* a = buf.data() + static_cast<size_t>(i) * kBlock;
            float* b = a + kBlock;
            for (int c = 0; c < kBlock; ++c) {
              const float lo = std::min(a[c], b[c]), hi = std::max(a[c], b[c]);
              a[c] = lo;
              b[c] = hi;
            }
          }
        }
        const float* mid = buf.data() + static_cast<size_t>(n / 2) * kBlock;
        std::copy(mid, mid + bw, out + c0);
      }
    }
  }
  return median_;
}

}  // namespace splash::tracking
