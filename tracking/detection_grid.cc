#include "tracking/detection_grid.h"

namespace splash::tracking {

void DetectionGrid::Build(const std::vector<Detection>& dets, double min_cell) {
  dets_ = &dets;
  const int nd = static_cast<int>(dets.size());
  auto finite = [&](int j) { return std::isfinite(dets[j].x) && std::isfinite(dets[j].y); };
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;
  bool any = false;
  for (int j = 0; j < nd; ++j) {
    if (!finite(j)) continue;
    xmin = any ? std::min(xmin, dets[j].x) : dets[j].x;
    xmax = any ? std::max(xmax, dets[j].x) : dets[j].x;
    ymin = any ? std::min(ymin, dets[j].y) : dets[j].y;
    ymax = any ? std::max(ymax, dets[j].y) : dets[j].y;
    any = true;
  }
  const double area = std::max((xmax - xmin) * (ymax - ymin), 1.0);
  double cell = std::max({min_cell, 4.0, std::sqrt(area / std::max(nd, 1))});
  const double max_cells = 4.0 * nd + 1024;
  while ((std::floor((xmax - xmin) / cell) + 1) * (std::floor((ymax - ymin) / cell) + 1) >
         max_cells) {
    cell *= 2;
  }
  any_ = any;
  xmin_ = xmin;
  ymin_ = ymin;
  cell_ = cell;
  gnx_ = static_cast<long>((xmax - xmin) / cell) + 1;
  gny_ = static_cast<long>((ymax - ymin) / cell) + 1;
  cell_start_.assign(static_cast<size_t>(gnx_ * gny_) + 1, 0);
  cell_of_.resize(nd);
  for (int j = 0; j < nd; ++j) {
    if (!finite(j)) {
      cell_of_[j] = -1;
      continue;
    }
    cell_of_[j] = static_cast<int>(CellY(dets[j].y) * gnx_ + CellX(dets[j].x));
    ++cell_start_[cell_of_[j] + 1];
  }
  for (size_t c = 1; c < cell_start_.size(); ++c) cell_start_[c] += cell_start_[c - 1];
  cell_items_.resize(nd);
  fill_.assign(cell_start_.begin(), cell_start_.end() - 1);
  for (int j = 0; j < nd; ++j) {
    if (cell_of_[j] >= 0) cell_items_[fill_[cell_of_[j]]++] = j;
  }
}

}  // namespace splash::tracking
