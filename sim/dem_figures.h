// Figures of the fluctuation-energy balance profiles (the reference paper's Figures 1-4) for one
// run or for a set of runs of one regime (one curve per case), with block-standard-error bars:
//
//   fig1_dissipation   Gamma^coll_ii and Gamma^drag_ii (left), their zz parts (right)
//   fig2_heat_flux     q_zii and its contact part q^c_zii (left), granular temperature T (right)
//   fig3_velocity      <v_x>/sqrt(T) (left), shear ratio R = d<v_x>/dz / (sqrt(T)/d) (right)
//   fig4_anisotropy    T_xx/T_zz (left), gamma(z) and P(>z)/M(>z) (right)
//
// each as <prefix>fig*.png and .svg. Heights z - z0 above the bed surface on the vertical axis;
// values in the plot units of model.md 6.6 (Gamma in rho_p g~ U, q in rho_p g~ d U, T in U^2,
// gamma in g~ U; U = sqrt((s-1) g d), g~ = (s-1) g / s). Error bars: +- 1 block standard error.
// Failures: core::WriteFigure's (kIo naming the path, kData for a curve without finite points).
#pragma once

#include <filesystem>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/transport_run.h"

namespace splash::sim {

struct ProfileCurve {
  std::string label;
  // "z_above_bed" (d) and every ProfileColumns() name with its "<name>_se", in plot units.
  std::map<std::string, std::vector<double>> columns;
};

// From a finished run; `summary` gives z0.
ProfileCurve RunProfileCurve(const TransportRun& run, const TransportSummary& summary,
                             const std::string& label);

// From dem.h5 (/observables/energy_balance_plot_units); kData naming the file when absent.
core::Result<ProfileCurve> ReadProfileCurve(const std::filesystem::path& dem_h5,
                                            const std::string& label);

struct ProfileFigureOptions {
  std::string title;   // e.g. "saltation, s = 2000, Re = 10"
  std::string prefix;  // file-name prefix inside dir
  double z_lo = -4;    // lowest height shown, d above the bed surface
  double z_hi = 0;     // highest; 0: where the mass above drops below 1e-3 of its bed value, at
                       // most 10 d (bedload) or 30 d (saltation); dissipation panels stop at 10 d
  bool saltation = false;
  std::vector<std::string> formats = {"png", "svg"};
};

core::Status WriteProfileFigures(const std::filesystem::path& dir,
                                 std::span<const ProfileCurve> curves,
                                 const ProfileFigureOptions& options);

}  // namespace splash::sim
