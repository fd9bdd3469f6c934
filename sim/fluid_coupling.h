// Two-way coupling between the particles and the fluid column (docs/model.md 3.2, 3.5): each
// particle's drag is spread over the fluid cells in proportion to the volume of the sphere slice
// inside each cell, V_k = pi [r^2 zeta - (zeta - z_p)^3 / 3] between the cell's limits; the part
// of a sphere below the bottom of the column is lumped into the first cell and the part above the
// top into the last, so the weights of every sphere sum to 1 and the coupling conserves momentum
// exactly. Slab volume per cell: L_x W dz. Pure functions, thread-safe.
#pragma once

#include <utility>
#include <vector>

#include "sim/fluid_column.h"

namespace splash::sim {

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
