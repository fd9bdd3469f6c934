// The bed surface z = 0 of docs/model.md 5.3: the height where the (volume-weighted, time-
// averaged) solid fraction falls to half its bed value, phi(z0) = phi_b / 2. phi_b is the mean
// of phi over cells at least 2 d above the glued row and at least 2 d below the surface; the
// window is iterated once (the surface defines it). z0 by linear interpolation between cell
// centres. Heights in the DEM's coordinates (d, glued row centres at 0). Pure, thread-safe.
#pragma once

#include <vector>

#include "core/error.h"

namespace splash::sim {

struct BedSurface {
  double z0 = 0;     // bed surface, d
  double phi_b = 0;  // bed solid fraction
};

// `z_centre[k]`, `phi[k]`: cell centres (increasing) and solid fractions; `z_glue_top` the top of
// the glued row. kData when no cell reaches phi_b/2 from above (no bed).
core::Result<BedSurface> FindBedSurface(const std::vector<double>& z_centre,
                                        const std::vector<double>& phi, double z_glue_top);

}  // namespace splash::sim
