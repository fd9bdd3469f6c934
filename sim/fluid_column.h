// The 1D Reynolds-averaged fluid column with the modified mixing length (docs/model.md 3):
//
//   tau_f = rho_f (nu + l^2 |du/dz|) du/dz,   dl/dz = kappa [1 - exp(-sqrt(|u| l / (R_c nu)))],
//   u = 0 and l = l_seed at z = z_bottom, tau_f(z) = tau - int_z^H f_x dz' (quasi-steady limit).
//
// The quasi-steady solve (the default of model.md 3.5) marches upward with RK4 on a stretched
// grid: cell sizes grow geometrically from dz0 to at most dz_max. Units: the DEM's (lengths in
// d, velocities in U); inputs come as FlowParameters. Not thread-safe per object.
#pragma once

#include <cstdint>
#include <vector>

#include "core/error.h"
#include "sim/units.h"

namespace splash::sim {

struct FluidOptions {
  double z_bottom = 0;    // bottom of the column (centres of the glued row), d
  double height = 2000;   // H above z_bottom, d
  double dz0 = 0.05;      // first cell, d (model.md: d/20)
  double stretch = 1.02;  // geometric growth of cell sizes
  double dz_max = 5.0;    // largest cell, d
  double kappa = 0.4;
  double r_c = 7.0;
  double l_seed = 1e-8;  // mixing length at the bottom, d (l = 0 is a spurious fixed point)
  int substeps = 4;      // RK4 steps per cell
  core::Status Validate() const;
};

class FluidColumn {
 public:
  // Builds the stretched grid. CHECKs that options are valid (call Validate() first).
  explicit FluidColumn(const FluidOptions& options);

  // Node heights (size N+1) and cell sizes (size N).
  const std::vector<double>& z() const { return z_; }
  size_t num_cells() const { return z_.size() - 1; }
  double cell_height(size_t k) const { return z_[k + 1] - z_[k]; }

  // Quasi-steady solve: `drag_per_volume[k]` is the streamwise drag force on particles per unit
  // volume in cell k (the fluid feels -f_x); size num_cells() or empty (clean fluid). Fills u
  // and l at the nodes and tau_f. Fails (kRuntime) when the solution is not finite.
  core::Status SolveQuasiSteady(const FlowParameters& flow,
                                const std::vector<double>& drag_per_volume);

  // Transient option (model.md 3.5, Campmans' scheme): one backward-Euler step of length `dt` of
  //   rho_f du/dt = d tau_f/dz - f_x,  tau_f = rho_f (nu + l^2 |du/dz|) du/dz,
  // with the eddy viscosity frozen from the current profile (a tridiagonal solve, unconditionally
  // stable), u = 0 at the bottom and tau_f = tau at the top; then l is marched upward with the
  // new u. Starts from the current u (zero, or a previous solve). Its steady limit is the
  // quasi-steady solution. kRuntime when the result is not finite.
  core::Status StepTransient(const FlowParameters& flow, const std::vector<double>& drag_per_volume,
                             double dt);

  // Implicit-drag solve (the default coupling of the run driver): the drag on the particles in
  // cell k is linearised in the cell's fluid velocity, f_k = beta_k (u_k + u_{k+1})/2 - source_k
  // (beta from the particles' current drag coefficients, so f equals their drag at the current
  // state), and
  //   rho_f du/dt = d tau_f/dz - f(u),  tau_f = rho_f (nu + l^2 |du/dz|) du/dz
  // is solved with the eddy viscosity frozen from the current profile in one tridiagonal solve:
  // dt > 0 is one backward-Euler step, dt = 0 the steady limit (one Picard step of the
  // quasi-steady problem). Implicit drag keeps the coupling stable in dense beds where the
  // explicit quasi-steady solve, fed the drag of the previous update, oscillates and diverges
  // (at s = 2000 the loop gain is ~10 (h/d)^2 for a leak h into the bed). tau_f at the nodes is
  // tau minus the drag above (momentum-conservative). kRuntime when the result is not finite.
  core::Status SolveImplicitDrag(const FlowParameters& flow, const std::vector<double>& beta,
                                 const std::vector<double>& source, double dt);

  // Restores a saved profile (checkpoints); false when the sizes do not match the grid.
  bool SetState(std::vector<double> u, std::vector<double> l, std::vector<double> tau_f) {
    if (u.size() != z_.size() || l.size() != z_.size() || tau_f.size() != z_.size()) return false;
    u_ = std::move(u);
    l_ = std::move(l);
    tau_f_ = std::move(tau_f);
    return true;
  }

  const std::vector<double>& u() const { return u_; }
  const std::vector<double>& mixing_length() const { return l_; }
  const std::vector<double>& tau_f() const { return tau_f_; }
  // Velocity at height z by linear interpolation (0 below the bottom, top value above H).
  double VelocityAt(double z) const;

 private:
  FluidOptions o_;
  std::vector<double> z_, u_, l_, tau_f_;
  std::vector<uint32_t> bin_node_;  // VelocityAt's lookup: node at or below each bin's bottom
  double bin_inv_width_ = 0;
};

}  // namespace splash::sim
