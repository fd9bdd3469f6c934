// A uniform grid over one frame's detections for neighbour queries (the linker's gates): cells
// of at least `min_cell` px and about one detection per cell over their bounding box (at most
// ~4 cells per detection, also for a long thin box), the detections stored by cell in compressed
// rows (a counting sort). Detections with a non-finite coordinate take no cell. Units: px.
// Holds a pointer to the detections given to Build: they must outlive the queries. Reusable
// (buffers kept between frames); not thread-safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "tracking/detector.h"

namespace splash::tracking {

class DetectionGrid {
 public:
  void Build(const std::vector<Detection>& dets, double min_cell);
  // Whether any detection has a cell.
  bool any() const { return any_; }
  // Calls f(j, d2) for each detection j in the cells that the square of half-side r around
  // (px, py) touches, d2 its squared distance from there, until f returns false.
  template <typename F>
  void ForEachNear(double px, double py, double r, F&& f) const {
    const std::vector<Detection>& dets = *dets_;
    const long x0 = std::max(0L, CellX(px - r)), x1 = std::min(gnx_ - 1, CellX(px + r));
    const long y0 = std::max(0L, CellY(py - r)), y1 = std::min(gny_ - 1, CellY(py + r));
    for (long gy = y0; gy <= y1; ++gy) {
      for (long gx = x0; gx <= x1; ++gx) {
        const long c = gy * gnx_ + gx;
        for (int q = cell_start_[c]; q < cell_start_[c + 1]; ++q) {
          const int j = cell_items_[q];
          const double dx = dets[j].x - px, dy = dets[j].y - py;
          if (!f(j, dx * dx + dy * dy)) return;
        }
      }
    }
  }
  // Whether a detection lies within r of (px, py).
  bool AnyWithin(double px, double py, double r) const {
    bool hit = false;
    ForEachNear(px, py, r, [&](int, double d2) {
      hit = d2 <= r * r;
      return !hit;
    });
    return hit;
  }

 private:
  // Cell indices, clamped to [-1, n] before the integer conversion (far or NaN positions).
  static long ClampCell(double v, long n) {
    if (!(v > -1)) return -1L;  // also NaN
    return v >= static_cast<double>(n) ? n : static_cast<long>(std::floor(v));
  }
  long CellX(double x) const { return ClampCell((x - xmin_) / cell_, gnx_); }
  long CellY(double y) const { return ClampCell((y - ymin_) / cell_, gny_); }

  const std::vector<Detection>* dets_ = nullptr;
  double xmin_ = 0, ymin_ = 0, cell_ = 1;
  long gnx_ = 1, gny_ = 1;
  bool any_ = false;
  std::vector<int> cell_start_, cell_of_, cell_items_, fill_;
};

}  // namespace splash::tracking
