// Two-way coupling between the particles and the fluid column (docs/model.md 3.2, 3.5): each
// particle's drag is spread over the fluid cells in proportion to the volume of the sphere slice
// inside each cell, V_k = pi [r^2 zeta - (zeta - z_p)^3 / 3] between the cell's limits; the part
// of a sphere below the bottom of the column is lumped into the first cell and the part above the
// top into the last, so the weights of every sphere sum to 1 and the coupling conserves momentum
// exactly. Slab volume per cell: L_x W dz. Pure functions, thread-safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <utility>
#include <vector>

#include "sim/fluid_column.h"

namespace splash::sim {

// Calls visit(cell, fraction of the sphere's volume) for every cell a sphere of radius r centred
// at height z overlaps, bottom to top, without allocating: the per-grain loops of the coupling.
template <class Visit>
void ForEachSliceWeight(const std::vector<double>& grid_z, double z, double r, Visit&& visit) {
  const size_t n = grid_z.size() - 1;
  const double v = 4.0 / 3.0 * M_PI * r * r * r;
  // Volume of the sphere below height zeta.
  auto below = [z, r](double zeta) {
    const double h = std::clamp(zeta - (z - r), 0.0, 2 * r);  // cap height from the bottom
    return M_PI * h * h * (3 * r - h) / 3;
  };
  const size_t lo = static_cast<size_t>(std::max<std::ptrdiff_t>(
      0, std::upper_bound(grid_z.begin(), grid_z.end(), z - r) - grid_z.begin() - 1));
  double v_bottom = 0;  // volume below the current cell's bottom (0 for the first cell)
  for (size_t k = std::min(lo, n - 1); k < n; ++k) {
    const double bottom = k == 0 ? -INFINITY : grid_z[k];
    if (bottom > z + r) break;
    const double top = k + 1 == n ? INFINITY : grid_z[k + 1];
    if (k == std::min(lo, n - 1)) v_bottom = below(std::max(bottom, z - r - 1));
    const double v_top = below(std::min(top, z + r + 1));
    if (v_top > v_bottom) visit(k, (v_top - v_bottom) / v);
    v_bottom = v_top;
  }
}

// (cell, fraction of the sphere's volume) for a sphere of radius r centred at height z.
std::vector<std::pair<size_t, double>> SliceWeights(const std::vector<double>& grid_z, double z,
                                                    double r);

// Streamwise drag force on particles per unit volume in each cell:
// f_k = sum_p F_x,p w_p,k / (L_x W dz_k).
std::vector<double> DragPerVolume(const FluidColumn& column, const std::vector<double>& z,
                                  const std::vector<double>& radius,
                                  const std::vector<double>& drag_x, double length_x, double width);

// Solid volume fraction per cell: phi_k = sum_p V_p w_p,k / (L_x W dz_k).
std::vector<double> SolidFraction(const FluidColumn& column, const std::vector<double>& z,
                                  const std::vector<double>& radius, double length_x, double width);

}  // namespace splash::sim
