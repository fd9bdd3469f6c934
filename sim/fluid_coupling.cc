#include "sim/fluid_coupling.h"

#include <algorithm>
#include <cmath>

namespace splash::sim {
namespace {

// Volume of the sphere (radius r, centre zc) below height zeta.
double VolumeBelow(double zeta, double zc, double r) {
  const double h = std::clamp(zeta - (zc - r), 0.0, 2 * r);  // cap height from the bottom
  return M_PI * h * h * (3 * r - h) / 3;
}

}  // namespace

std::vector<std::pair<size_t, double>> SliceWeights(const std::vector<double>& grid_z, double z,
                                                    double r) {
  std::vector<std::pair<size_t, double>> out;
  const size_t n = grid_z.size() - 1;
  const double v = 4.0 / 3.0 * M_PI * r * r * r;
  const size_t lo = static_cast<size_t>(std::max<std::ptrdiff_t>(
      0, std::upper_bound(grid_z.begin(), grid_z.end(), z - r) - grid_z.begin() - 1));
  for (size_t k = std::min(lo, n - 1); k < n; ++k) {
    const double bottom = k == 0 ? -INFINITY : grid_z[k];
    const double top = k + 1 == n ? INFINITY : grid_z[k + 1];
    if (bottom > z + r) break;
    const double part = VolumeBelow(std::min(top, z + r + 1), z, r) -
                        VolumeBelow(std::max(bottom, z - r - 1), z, r);
    if (part > 0) out.emplace_back(k, part / v);
  }
  return out;
}

std::vector<double> DragPerVolume(const FluidColumn& column, const std::vector<double>& z,
                                  const std::vector<double>& radius,
                                  const std::vector<double>& drag_x, double length_x,
                                  double width) {
  std::vector<double> f(column.num_cells(), 0.0);
  for (size_t p = 0; p < z.size(); ++p) {
    for (const auto& [k, w] : SliceWeights(column.z(), z[p], radius[p])) f[k] += drag_x[p] * w;
  }
  for (size_t k = 0; k < f.size(); ++k) f[k] /= length_x * width * column.cell_height(k);
  return f;
}

std::vector<double> SolidFraction(const FluidColumn& column, const std::vector<double>& z,
                                  const std::vector<double>& radius, double length_x,
                                  double width) {
  std::vector<double> phi(column.num_cells(), 0.0);
  for (size_t p = 0; p < z.size(); ++p) {
    const double v = 4.0 / 3.0 * M_PI * std::pow(radius[p], 3);
    for (const auto& [k, w] : SliceWeights(column.z(), z[p], radius[p])) phi[k] += v * w;
  }
  for (size_t k = 0; k < phi.size(); ++k) phi[k] /= length_x * width * column.cell_height(k);
  return phi;
}

}  // namespace splash::sim
