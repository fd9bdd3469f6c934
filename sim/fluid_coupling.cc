#include "sim/fluid_coupling.h"

#include <algorithm>
#include <cmath>

namespace splash::sim {

std::vector<std::pair<size_t, double>> SliceWeights(const std::vector<double>& grid_z, double z,
                                                    double r) {
  std::vector<std::pair<size_t, double>> out;
  ForEachSliceWeight(grid_z, z, r, [&](size_t k, double w) { out.emplace_back(k, w); });
  return out;
}

std::vector<double> DragPerVolume(const FluidColumn& column, const std::vector<double>& z,
                                  const std::vector<double>& radius,
                                  const std::vector<double>& drag_x, double length_x,
                                  double width) {
  std::vector<double> f(column.num_cells(), 0.0);
  for (size_t p = 0; p < z.size(); ++p) {
    ForEachSliceWeight(column.z(), z[p], radius[p],
                       [&](size_t k, double w) { f[k] += drag_x[p] * w; });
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
    ForEachSliceWeight(column.z(), z[p], radius[p], [&](size_t k, double w) { phi[k] += v * w; });
  }
  for (size_t k = 0; k < phi.size(); ++k) phi[k] /= length_x * width * column.cell_height(k);
  return phi;
}

}  // namespace splash::sim
