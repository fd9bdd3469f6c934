#include "sim/fluid_column.h"

#include <algorithm>
#include <cmath>

#include "core/check.h"

namespace splash::sim {
namespace {

// du/dz from (nu + l^2 |S|) S = tau/rho_f, in a form stable for l -> 0.
double ShearRate(double tau_over_rho, double l, double nu) {
  const double a = std::fabs(tau_over_rho);
  const double s = 2 * a / (nu + std::sqrt(nu * nu + 4 * l * l * a));
  return std::copysign(s, tau_over_rho);
}

double MixingLengthSlope(double u, double l, double nu, double kappa, double r_c) {
  return kappa * (1 - std::exp(-std::sqrt(std::fabs(u) * std::max(l, 0.0) / (r_c * nu))));
}

}  // namespace

core::Status FluidOptions::Validate() const {
  using core::ErrorCode;
  if (!(height > 0)) return core::Fail(ErrorCode::kInvalidArgument, "fluid.height must be > 0");
  if (!(dz0 > 0 && dz_max >= dz0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "fluid: need 0 < dz0 <= dz_max");
  }
  if (!(stretch >= 1)) return core::Fail(ErrorCode::kInvalidArgument, "fluid.stretch must be >= 1");
  if (!(kappa > 0 && r_c > 0 && l_seed > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "fluid: kappa, r_c, l_seed must be > 0");
  }
  if (substeps < 1) return core::Fail(ErrorCode::kInvalidArgument, "fluid.substeps must be >= 1");
  return core::Ok();
}

FluidColumn::FluidColumn(const FluidOptions& options) : o_(options) {
  SPLASH_CHECK(o_.Validate().has_value(), "invalid FluidOptions");
  z_.push_back(o_.z_bottom);
  double dz = o_.dz0;
  while (z_.back() < o_.z_bottom + o_.height - 1e-12) {
    z_.push_back(std::min(z_.back() + dz, o_.z_bottom + o_.height));
    dz = std::min(dz * o_.stretch, o_.dz_max);
  }
  u_.assign(z_.size(), 0.0);
  l_.assign(z_.size(), 0.0);
  tau_f_.assign(z_.size(), 0.0);
  // Bins as wide as the smallest cell (at most 2^20 of them): the node at or below each bin's
  // bottom. VelocityAt is called for every grain at every step; a binary search there was 10 %
  // of a saltation run.
  const size_t nb = std::min<size_t>(static_cast<size_t>(std::ceil(o_.height / o_.dz0)), 1u << 20);
  bin_inv_width_ = static_cast<double>(nb) / o_.height;
  bin_node_.resize(nb + 1);
  size_t k = 0;
  for (size_t b = 0; b <= nb; ++b) {
    const double zb = z_.front() + static_cast<double>(b) / bin_inv_width_;
    while (k + 1 < z_.size() && z_[k + 1] <= zb) ++k;
    bin_node_[b] = static_cast<uint32_t>(k);
  }
}

core::Status FluidColumn::SolveQuasiSteady(const FlowParameters& flow,
                                           const std::vector<double>& drag_per_volume) {
  const size_t n = num_cells();
  SPLASH_CHECK(drag_per_volume.empty() || drag_per_volume.size() == n,
               "drag profile has {} cells, grid has {}", drag_per_volume.size(), n);
  const double rho_f = flow.rho_f(), nu = flow.nu();
  // tau_f at nodes: tau minus the particle-borne stress above.
  tau_f_[n] = flow.tau();
  for (size_t k = n; k-- > 0;) {
    const double f = drag_per_volume.empty() ? 0.0 : drag_per_volume[k];
    tau_f_[k] = tau_f_[k + 1] - f * cell_height(k);
  }
  u_[0] = 0;
  l_[0] = o_.l_seed;
  for (size_t k = 0; k < n; ++k) {
    const double h = cell_height(k) / o_.substeps;
    double u = u_[k], l = l_[k];
    for (int s = 0; s < o_.substeps; ++s) {
      // tau_f varies linearly inside the cell.
      auto tau_at = [&](double frac) {
        return (tau_f_[k] + (tau_f_[k + 1] - tau_f_[k]) * frac) / rho_f;
      };
      const double f0 = static_cast<double>(s) / o_.substeps;
      const double fh = (s + 0.5) / o_.substeps;
      const double f1 = (s + 1.0) / o_.substeps;
      const double du1 = ShearRate(tau_at(f0), l, nu);
      const double dl1 = MixingLengthSlope(u, l, nu, o_.kappa, o_.r_c);
      const double du2 = ShearRate(tau_at(fh), l + 0.5 * h * dl1, nu);
      const double dl2 =
          MixingLengthSlope(u + 0.5 * h * du1, l + 0.5 * h * dl1, nu, o_.kappa, o_.r_c);
      const double du3 = ShearRate(tau_at(fh), l + 0.5 * h * dl2, nu);
      const double dl3 =
          MixingLengthSlope(u + 0.5 * h * du2, l + 0.5 * h * dl2, nu, o_.kappa, o_.r_c);
      const double du4 = ShearRate(tau_at(f1), l + h * dl3, nu);
      const double dl4 = MixingLengthSlope(u + h * du3, l + h * dl3, nu, o_.kappa, o_.r_c);
      u += h / 6 * (du1 + 2 * du2 + 2 * du3 + du4);
      l += h / 6 * (dl1 + 2 * dl2 + 2 * dl3 + dl4);
    }
    u_[k + 1] = u;
    l_[k + 1] = l;
    if (!std::isfinite(u) || !std::isfinite(l)) {
      return core::Fail(core::ErrorCode::kRuntime,
                        "fluid solve produced a non-finite velocity at z = {} d (node {})",
                        z_[k + 1], k + 1);
    }
  }
  return core::Ok();
}

core::Status FluidColumn::StepTransient(const FlowParameters& flow,
                                        const std::vector<double>& drag_per_volume, double dt) {
  std::vector<double> beta(num_cells(), 0.0), source(num_cells(), 0.0);
  for (size_t k = 0; k < drag_per_volume.size(); ++k) source[k] = -drag_per_volume[k];
  return SolveImplicitDrag(flow, beta, source, dt);
}

core::Status FluidColumn::SolveImplicitDrag(const FlowParameters& flow,
                                            const std::vector<double>& beta,
                                            const std::vector<double>& source, double dt) {
  const size_t n = num_cells();
  SPLASH_CHECK(beta.size() == n && source.size() == n,
               "drag coefficients: {} and {} cells, grid {}", beta.size(), source.size(), n);
  const double rho_f = flow.rho_f(), nu = flow.nu();
  // Frozen eddy viscosity per cell (mixing length at the cell's middle).
  std::vector<double> nut(n);
  for (size_t k = 0; k < n; ++k) {
    const double lm = 0.5 * (l_[k] + l_[k + 1]);
    nut[k] = nu + lm * lm * std::fabs((u_[k + 1] - u_[k]) / cell_height(k));
  }
  // Unknowns u_1..u_n; node k's control volume is half of each adjacent cell.
  std::vector<double> a(n + 1, 0), b(n + 1, 0), c(n + 1, 0), r(n + 1, 0);
  const double inv_dt = dt > 0 ? 1.0 / dt : 0.0;
  for (size_t k = 1; k <= n; ++k) {
    const double hb = cell_height(k - 1);
    const double vol = 0.5 * (hb + (k < n ? cell_height(k) : 0.0));
    const double below = nut[k - 1] / hb;
    b[k] = vol * inv_dt + below + hb * beta[k - 1] / (4 * rho_f);
    a[k] = -below + hb * beta[k - 1] / (4 * rho_f);
    r[k] = vol * inv_dt * u_[k] + hb * source[k - 1] / (2 * rho_f);
    if (k < n) {
      const double ha = cell_height(k);
      const double above = nut[k] / ha;
      b[k] += above + ha * beta[k] / (4 * rho_f);
      c[k] = -above + ha * beta[k] / (4 * rho_f);
      r[k] += ha * source[k] / (2 * rho_f);
    } else {
      r[k] += flow.tau() / rho_f;  // imposed stress at the top
    }
  }
  // Thomas algorithm (u_0 = 0 drops out of the first row); diagonally dominant.
  for (size_t k = 2; k <= n; ++k) {
    const double w = a[k] / b[k - 1];
    b[k] -= w * c[k - 1];
    r[k] -= w * r[k - 1];
  }
  u_[0] = 0;
  u_[n] = r[n] / b[n];
  for (size_t k = n - 1; k >= 1; --k) u_[k] = (r[k] - c[k] * u_[k + 1]) / b[k];
  // Mixing length marched upward with the new velocities.
  l_[0] = o_.l_seed;
  for (size_t k = 0; k < n; ++k) {
    const double h = cell_height(k) / o_.substeps;
    double l = l_[k];
    for (int s = 0; s < o_.substeps; ++s) {
      const double um = u_[k] + (u_[k + 1] - u_[k]) * (s + 0.5) / o_.substeps;
      const double l_half = l + 0.5 * h * MixingLengthSlope(um, l, nu, o_.kappa, o_.r_c);
      l += h * MixingLengthSlope(um, l_half, nu, o_.kappa, o_.r_c);
    }
    l_[k + 1] = l;
  }
  // Fluid stress: the imposed stress minus the drag carried above (steady momentum balance).
  tau_f_[n] = flow.tau();
  for (size_t k = n; k-- > 0;) {
    const double f = beta[k] * 0.5 * (u_[k] + u_[k + 1]) - source[k];
    tau_f_[k] = tau_f_[k + 1] - f * cell_height(k);
  }
  for (size_t k = 0; k <= n; ++k) {
    if (!std::isfinite(u_[k]) || !std::isfinite(l_[k])) {
      return core::Fail(core::ErrorCode::kRuntime,
                        "fluid solve produced a non-finite velocity at z = {} d (node {})", z_[k],
                        k);
    }
  }
  return core::Ok();
}

double FluidColumn::VelocityAt(double z) const {
  if (z <= z_.front()) return 0.0;
  if (z >= z_.back()) return u_.back();
  // The cell with z_[k] <= z < z_[k + 1] (what a binary search gives), from the bin table; the
  // walks correct the bin index's rounding.
  const size_t b =
      std::min(static_cast<size_t>((z - z_.front()) * bin_inv_width_), bin_node_.size() - 1);
  size_t k = bin_node_[b];
  while (k > 0 && z_[k] > z) --k;
  while (z_[k + 1] <= z) ++k;
  const double t = (z - z_[k]) / (z_[k + 1] - z_[k]);
  return u_[k] + t * (u_[k + 1] - u_[k]);
}

}  // namespace splash::sim
