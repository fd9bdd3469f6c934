#include "tracking/trackpy_locate.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>

namespace splash::tracking {
namespace {

// scipy.ndimage.correlate1d with a normalised Gaussian, mode 'constant' (zeros), down the
// columns then along the rows, in double, summed in scipy's order for a symmetric kernel (the
// centre term, then each pair of taps from the outermost in), so that values at the band-pass's
// clip level fall on the same side of it as in trackpy. Whole rows at a time (contiguous).
cv::Mat Lowpass(const cv::Mat& img, double sigma) {
  const int lw = static_cast<int>(4 * sigma + 0.5);
  std::vector<double> k(2 * lw + 1);
  for (int i = -lw; i <= lw; ++i) k[i + lw] = std::exp(i * i / (-2 * sigma * sigma));
  const double sum = std::accumulate(k.begin(), k.end(), 0.0);
  for (double& v : k) v /= sum;
  const int rows = img.rows, cols = img.cols;
  // Axis 0: output row r from input rows r - lw .. r + lw (zeros beyond the edges).
  cv::Mat tmp(img.size(), CV_64F);
  const std::vector<double> zeros(cols, 0.0);
  auto row = [&](int r) { return r < 0 || r >= rows ? zeros.data() : img.ptr<double>(r); };
  for (int r = 0; r < rows; ++r) {
    double* out = tmp.ptr<double>(r);
    const double* centre = row(r);
    for (int c = 0; c < cols; ++c) out[c] = centre[c] * k[lw];
    for (int t = -lw; t < 0; ++t) {
      const double* a = row(r + t);
      const double* b = row(r - t);
      const double w = k[t + lw];
      for (int c = 0; c < cols; ++c) out[c] += (a[c] + b[c]) * w;
    }
  }
  // Axis 1: along each row, zero-padded.
  cv::Mat out(img.size(), CV_64F);
  std::vector<double> line(cols + 2 * lw, 0.0);
  for (int r = 0; r < rows; ++r) {
    std::copy(tmp.ptr<double>(r), tmp.ptr<double>(r) + cols, line.begin() + lw);
    double* o = out.ptr<double>(r);
    const double* p = &line[lw];
    for (int c = 0; c < cols; ++c) o[c] = p[c] * k[lw];
    for (int t = -lw; t < 0; ++t) {
      const double w = k[t + lw];
      for (int c = 0; c < cols; ++c) o[c] += (p[c + t] + p[c - t]) * w;
    }
  }
  return out;
}

// scipy.ndimage.uniform_filter1d along axis 0 then 1, mode 'nearest', as running sums (exact
// for integer images); on integer images each pass's result is truncated, as scipy writes it
// into the integer array.
cv::Mat Boxcar(const cv::Mat& img, int size, bool integer) {
  const int rows = img.rows, cols = img.cols, h = size / 2;
  auto finish = [&](double s) {
    const double v = s / size;  // >= 0 for an image of counts
    return integer ? static_cast<double>(static_cast<int64_t>(v)) : v;
  };
  // Axis 0: a running sum per column, a row at a time.
  cv::Mat tmp(img.size(), CV_64F);
  std::vector<double> acc(cols, 0.0);
  for (int d = -h; d <= size - 1 - h; ++d) {
    const double* p = img.ptr<double>(std::clamp(d, 0, rows - 1));
    for (int c = 0; c < cols; ++c) acc[c] += p[c];
  }
  for (int r = 0; r < rows; ++r) {
    double* out = tmp.ptr<double>(r);
    for (int c = 0; c < cols; ++c) out[c] = finish(acc[c]);
    const double* in = img.ptr<double>(std::clamp(r + size - h, 0, rows - 1));
    const double* leave = img.ptr<double>(std::clamp(r - h, 0, rows - 1));
    for (int c = 0; c < cols; ++c) acc[c] += in[c] - leave[c];
  }
  // Axis 1: along each row.
  cv::Mat out(img.size(), CV_64F);
  for (int r = 0; r < rows; ++r) {
    const double* line = tmp.ptr<double>(r);
    double* o = out.ptr<double>(r);
    double s = 0;
    for (int d = -h; d <= size - 1 - h; ++d) s += line[std::clamp(d, 0, cols - 1)];
    for (int c = 0; c < cols; ++c) {
      o[c] = finish(s);
      s += line[std::clamp(c + size - h, 0, cols - 1)] - line[std::clamp(c - h, 0, cols - 1)];
    }
  }
  return out;
}

// numpy.percentile (linear interpolation) of the non-zero values of an 8-bit image (from its
// histogram); NaN when there are none.
double PercentileOfNonZero(const cv::Mat& img, double percentile) {
  std::array<size_t, 256> hist{};
  for (int r = 0; r < img.rows; ++r) {
    const uint8_t* p = img.ptr<uint8_t>(r);
    for (int c = 0; c < img.cols; ++c) ++hist[p[c]];
  }
  size_t n = 0;
  for (int v = 1; v < 256; ++v) n += hist[v];
  if (n == 0) return std::nan("");
  const double pos = percentile / 100 * (n - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  auto value_at = [&](size_t rank) {  // the rank-th smallest non-zero value
    size_t seen = 0;
    for (int v = 1; v < 256; ++v) {
      seen += hist[v];
      if (rank < seen) return static_cast<double>(v);
    }
    return 255.0;
  };
  const double a = value_at(lo);
  const double b = value_at(std::min(lo + 1, n - 1));
  return a + (b - a) * (pos - lo);
}

// The frame as trackpy reads it: in counts (rounded) for integer formats, else as given.
cv::Mat RawImage(const cv::Mat& frame, const TrackpyLocateOptions& o, bool integer) {
  cv::Mat raw;
  frame.convertTo(raw, CV_64F, integer ? o.full_scale : 1.0);
  if (integer) {
    for (int r = 0; r < raw.rows; ++r) {
      double* p = raw.ptr<double>(r);  // counts >= 0: rounding by truncation of x + 0.5
      for (int c = 0; c < raw.cols; ++c)
        p[c] = static_cast<double>(static_cast<int64_t>(p[c] + 0.5));
    }
  }
  return raw;
}

// 1. Band-pass, clipped below one count (1/255 for float frames); 2. to 0-255 integers
// (truncated: the values are >= 0), scaled by *scale = 255 / the band-passed maximum.
cv::Mat BandpassTo8Bit(const cv::Mat& raw, const TrackpyLocateOptions& o, bool integer,
                       int smoothing, double* scale_out) {
  cv::Mat band = Lowpass(raw, o.noise_size) - Boxcar(raw, smoothing, integer);
  const double clip = integer ? 1.0 : 1.0 / 255;
  double image_max = 0;
  for (int r = 0; r < band.rows; ++r) {
    double* p = band.ptr<double>(r);
    for (int c = 0; c < band.cols; ++c) {
      if (!(p[c] >= clip)) p[c] = 0;
      image_max = std::max(image_max, p[c]);
    }
  }
  const double scale = image_max == 0 ? 1.0 : 255.0 / image_max;
  cv::Mat img(band.size(), CV_8U);
  for (int r = 0; r < band.rows; ++r) {
    const double* p = band.ptr<double>(r);
    uint8_t* q = img.ptr<uint8_t>(r);
    for (int c = 0; c < band.cols; ++c) q[c] = static_cast<uint8_t>(scale * p[c]);
  }
  *scale_out = scale;
  return img;
}

// 3. Maxima of a grey dilation over a box of side `box`, above `threshold`, at least `margin`
// from the edge, in raster order, as (col, row).
std::vector<cv::Point> DilationMaxima(const cv::Mat& img, int box, double threshold, int margin) {
  cv::Mat dil;
  // scipy's grey_dilation reflects the box: for an even size k the window is -(k/2 - 1) .. k/2.
  cv::dilate(img, dil, cv::Mat::ones(box, box, CV_8U), cv::Point((box - 1) / 2, (box - 1) / 2), 1,
             cv::BORDER_CONSTANT, cv::Scalar(0));
  std::vector<cv::Point> coords;
  for (int r = 0; r < img.rows; ++r) {
    for (int c = 0; c < img.cols; ++c) {
      const uint8_t v = img.at<uint8_t>(r, c);
      if (v != dil.at<uint8_t>(r, c) || !(v > threshold)) continue;
      if (r < margin || c < margin || r > img.rows - margin - 1 || c > img.cols - margin - 1) {
        continue;
      }
      coords.emplace_back(c, r);
    }
  }
  return coords;
}

struct Refined {
  double x, y, mass, signal;
};

// 4. Centre of mass over the disc of `radius`, walking by whole pixels (at most 10 steps).
std::vector<Refined> RefineByCentroid(const cv::Mat& img, const std::vector<cv::Point>& coords,
                                      int radius) {
  std::vector<std::pair<int, int>> disc;
  for (int dy = -radius; dy <= radius; ++dy) {
    for (int dx = -radius; dx <= radius; ++dx) {
      if (dy * dy + dx * dx <= radius * radius) disc.emplace_back(dy, dx);
    }
  }
  std::vector<Refined> refined;
  refined.reserve(coords.size());
  for (cv::Point p : coords) {
    int cy = p.y, cx = p.x;
    double my = radius, mx = radius, mass = 0, signal = 0;
    double fy = cy, fx = cx;
    for (int it = 0; it < 10; ++it) {
      double sum = 0, sy = 0, sx = 0, peak = 0;
      for (const auto& [dy, dx] : disc) {
        const double v = img.at<uint8_t>(cy + dy, cx + dx);
        sum += v;
        sy += v * (dy + radius);
        sx += v * (dx + radius);
        peak = std::max(peak, v);
      }
      my = sum == 0 ? radius : sy / sum;
      mx = sum == 0 ? radius : sx / sum;
      fy = my - radius + cy;
      fx = mx - radius + cx;
      mass = sum;
      signal = peak;
      const double oy = my - radius, ox = mx - radius;
      if (std::fabs(oy) < 0.6 && std::fabs(ox) < 0.6) break;
      if (oy > 0.6) ++cy;
      if (oy < -0.6) --cy;
      if (ox > 0.6) ++cx;
      if (ox < -0.6) --cx;
      cy = std::clamp(cy, radius, img.rows - 1 - radius);
      cx = std::clamp(cx, radius, img.cols - 1 - radius);
    }
    refined.push_back({fx, fy, mass, signal});
  }
  return refined;
}

// 5. Of pairs closer than the separation, the one of lower mass dropped (equal masses: the
// one whose rescaled coordinates sum to more is kept), as trackpy's where_close.
std::vector<char> DropClose(const std::vector<Refined>& refined, double separation) {
  std::vector<char> drop(refined.size(), 0);
  const double reach2 = (1 - 1e-7) * (1 - 1e-7);
  std::vector<size_t> order(refined.size());
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return refined[a].y < refined[b].y; });
  for (size_t oi = 0; oi < order.size(); ++oi) {
    const size_t i = order[oi];
    for (size_t oj = oi + 1; oj < order.size(); ++oj) {
      const size_t j = order[oj];
      const double dy = (refined[i].y - refined[j].y) / separation;
      if (dy < -1) break;  // sorted by y: no later one is close
      const double dx = (refined[i].x - refined[j].x) / separation;
      if (dy * dy + dx * dx > reach2) continue;
      size_t loser;
      if (refined[i].mass != refined[j].mass) {
        loser = refined[i].mass > refined[j].mass ? j : i;
      } else {
        const double si = (refined[i].y + refined[i].x) / separation;
        const double sj = (refined[j].y + refined[j].x) / separation;
        loser = si > sj ? j : i;
      }
      drop[loser] = 1;
    }
  }
  return drop;
}

}  // namespace

std::vector<TrackpyFeature> TrackpyLocate(const cv::Mat& frame, const TrackpyLocateOptions& o) {
  const bool integer = o.full_scale > 1;
  const cv::Mat raw = RawImage(frame, o, integer);
  const int diameter = o.diameter;
  const int radius = diameter / 2;
  const double separation = o.separation > 0 ? o.separation : diameter + 1;
  const int smoothing = o.smoothing_size > 0 ? o.smoothing_size : diameter;
  double scale = 1;
  const cv::Mat img = BandpassTo8Bit(raw, o, integer, smoothing, &scale);
  const int box = static_cast<int>(2 * separation / std::sqrt(2.0));
  const double threshold = PercentileOfNonZero(img, o.percentile);
  std::vector<TrackpyFeature> out;
  if (std::isnan(threshold)) return out;
  const int margin = std::max({radius, static_cast<int>(separation) / 2 - 1, smoothing / 2});
  const std::vector<Refined> refined =
      RefineByCentroid(img, DilationMaxima(img, box, threshold, margin), radius);
  const std::vector<char> drop = DropClose(refined, separation);
  // 6. The mass cut, in the input's units.
  for (size_t i = 0; i < refined.size(); ++i) {
    if (drop[i]) continue;
    const double mass = refined[i].mass / scale;
    if (!(mass > o.minmass)) continue;
    out.push_back({refined[i].x, refined[i].y, mass, refined[i].signal / scale});
  }
  return out;
}

}  // namespace splash::tracking
