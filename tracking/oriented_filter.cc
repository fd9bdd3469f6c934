#include "tracking/oriented_filter.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

namespace splash::tracking {
namespace {

// Median and robust sd (1.4826 MAD) of every 4th pixel of every 4th row.
void RobustLevel(const cv::Mat& img, double* median, double* sd) {
  std::vector<float> v;
  v.reserve(static_cast<size_t>(img.rows / 4 + 1) * (img.cols / 4 + 1));
  for (int r = 0; r < img.rows; r += 4) {
    const float* p = img.ptr<float>(r);
    for (int c = 0; c < img.cols; c += 4) v.push_back(p[c]);
  }
  auto mid = v.begin() + v.size() / 2;
  std::nth_element(v.begin(), mid, v.end());
  const double m = *mid;
  for (float& x : v) x = std::fabs(x - static_cast<float>(m));
  std::nth_element(v.begin(), mid, v.end());
  *median = m;
  *sd = 1.4826 * *mid;
}

}  // namespace

std::vector<double> OrientedLengths(double spot_sigma_px, double max_length_px) {
  std::vector<double> out;
  for (double l = 4 * spot_sigma_px; l < max_length_px; l *= 2) out.push_back(l);
  if (max_length_px >= 4 * spot_sigma_px) out.push_back(max_length_px);
  return out;
}

cv::Mat LineKernel(double length_px, double angle_deg) {
  const int half = static_cast<int>(std::ceil(0.5 * length_px)) + 1;
  cv::Mat k = cv::Mat::zeros(2 * half + 1, 2 * half + 1, CV_32F);
  const double th = angle_deg * M_PI / 180, ct = std::cos(th), st = std::sin(th);
  const int n = std::max(2, static_cast<int>(std::ceil(length_px / 0.1)) + 1);
  for (int i = 0; i < n; ++i) {
    const double s = -0.5 * length_px + length_px * i / (n - 1);
    const double x = half + s * ct, y = half + s * st;
    const int x0 = static_cast<int>(std::floor(x)), y0 = static_cast<int>(std::floor(y));
    const double fx = x - x0, fy = y - y0;
    k.at<float>(y0, x0) += static_cast<float>((1 - fx) * (1 - fy));
    k.at<float>(y0, x0 + 1) += static_cast<float>(fx * (1 - fy));
    k.at<float>(y0 + 1, x0) += static_cast<float>((1 - fx) * fy);
    k.at<float>(y0 + 1, x0 + 1) += static_cast<float>(fx * fy);
  }
  k /= cv::sum(k)[0];
  return k;
}

std::vector<OrientedCandidate> OrientedCandidates(const cv::Mat& smooth, const OrientedBank& bank,
                                                  double threshold_sigma, int margin) {
  std::vector<OrientedCandidate> out;
  if (bank.lengths_px.empty() || bank.angles < 1 || smooth.empty()) return out;
  cv::Mat best(smooth.size(), CV_32F, cv::Scalar(-1e30f));
  cv::Mat which(smooth.size(), CV_16U, cv::Scalar(0));
  cv::Mat resp;
  int index = 0;
  for (size_t li = 0; li < bank.lengths_px.size(); ++li) {
    for (int a = 0; a < bank.angles; ++a, ++index) {
      const double angle = 180.0 * a / bank.angles;
      cv::filter2D(smooth, resp, CV_32F, LineKernel(bank.lengths_px[li], angle), cv::Point(-1, -1),
                   0, cv::BORDER_REPLICATE);
      double med = 0, sd = 0;
      RobustLevel(resp, &med, &sd);
      if (!(sd > 0)) continue;
      const float m = static_cast<float>(med), inv = static_cast<float>(1 / sd);
      for (int r = 0; r < resp.rows; ++r) {
        const float* p = resp.ptr<float>(r);
        float* b = best.ptr<float>(r);
        uint16_t* w = which.ptr<uint16_t>(r);
        for (int c = 0; c < resp.cols; ++c) {
          const float v = (p[c] - m) * inv;
          if (v > b[c]) {
            b[c] = v;
            w[c] = static_cast<uint16_t>(index);
          }
        }
      }
    }
  }
  const float thr = static_cast<float>(threshold_sigma);
  const int m0 = std::max(margin, 1);
  for (int r = m0; r < best.rows - m0; ++r) {
    const float* up = best.ptr<float>(r - 1);
    const float* s = best.ptr<float>(r);
    const float* dn = best.ptr<float>(r + 1);
    for (int c = m0; c < best.cols - m0; ++c) {
      const float v = s[c];
      if (v < thr) continue;
      if (v < s[c + 1] || v <= s[c - 1] || v < up[c - 1] || v < up[c] || v < up[c + 1] ||
          v < dn[c - 1] || v < dn[c] || v < dn[c + 1]) {
        continue;
      }
      const int k = which.at<uint16_t>(r, c);
      out.push_back(
          {r, c, bank.lengths_px[k / bank.angles], 180.0 * (k % bank.angles) / bank.angles, v});
    }
  }
  return out;
}

}  // namespace splash::tracking
