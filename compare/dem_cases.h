// The DEM side of a comparison: one row per finished transport case folder (`splash dem run` or
// a case of `splash dem sweep`), from its summary.json and samples.h5 (docs/formats/dem.md), with
// gamma(13d +- 5d) intervals from the same estimator as the experiment (mass- and
// number-weighted). Used by the sweep's summary table and by `splash compare`.
//
// Units: the DEM's code units (U = sqrt((s-1) g d), d, rho_p; gamma in U^3/d); the dimensionless
// gamma / (g~ U) of the estimator sits beside it. Health flags: `steady` (no trend, stress
// closure), `sustained`, `closure_ok` (T1, T2 and T3 within 2 %, E1 and E2 within 5 % of their
// peaks beyond 3 block standard errors (model.md 6.8)). A case that is
// not finished is an error naming the folder; a case whose gamma cannot be estimated keeps its row
// with NaN intervals and the reason in `note`.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "compare/gamma_options.h"
#include "core/error.h"
#include "core/provenance.h"
#include "core/table.h"

namespace splash::compare {

struct DemCaseRow {
  std::string name, dir;
  double s = 0, Re = 0, theta = 0, theta_t = 0, theta_ratio = 0;
  long particles = 0;
  double time = 0;
  double Q = 0, Q_se = 0, M = 0, M_se = 0;
  // P^coll over the whole column (the headline, model.md 6.6 revision 2) and over z - z0 >= -4 d.
  double p_coll_above_minus4 = 0, p_coll_all = 0;
  double anisotropy_near_bed = 0;
  double t1_error = 0, t2_error = 0, stress_closure_error = 0, e1_residual = 0, e2_residual = 0;
  double e1_excess = 0, e2_excess = 0, e2c_excess = 0;  // residuals beyond 3 block SEs
  double gamma_mass_run_se = 0, p_coll_above_minus4_se = 0, p_coll_all_se = 0;
  bool steady = false, sustained = false, closure_ok = false;
  // gamma(13d +- 5d), U^3/d: pooled from the run's accumulators (summary.json) and, with
  // intervals, from samples.h5 (time-block bootstrap-t).
  double gamma_mass_run = 0, gamma_number_run = 0;
  double gamma_mass = 0, gamma_mass_lo = 0, gamma_mass_hi = 0;
  double gamma_number = 0, gamma_number_lo = 0, gamma_number_hi = 0;
  double gamma_dimensionless_mass = 0, gamma_dimensionless_number = 0;
  long gamma_samples = 0, gamma_blocks = 0;
  std::string note;  // why an estimate is missing, warnings
};

struct DemCaseTolerances {
  double t1 = 0.02, stress = 0.02, e1 = 0.05, e2 = 0.05;
};

// Reads one finished case folder. `gamma` sets window, resamples, seed (weighting is set per
// estimate). Errors: kData / kIo naming the folder and the file.
core::Result<DemCaseRow> ReadDemCase(const std::filesystem::path& dir, const GammaOptions& gamma,
                                     const DemCaseTolerances& tol = {});

// One column per field (units in the column), in row order; `name` and `note` go to the
// caller's side files (a Table holds numbers).
core::Table DemCaseTable(const std::vector<DemCaseRow>& rows);

// CSV (names and notes as the first and last columns) and HDF5 (/cases table plus /names and
// /notes string attributes) with provenance, both atomic.
core::Status WriteDemCaseTables(const std::vector<DemCaseRow>& rows,
                                const std::filesystem::path& csv_path,
                                const std::filesystem::path& h5_path,
                                const core::Provenance& provenance);

// Figures of a set of cases in `dir`: per density ratio s, the profile figures of every case
// (sim/dem_figures.h, prefix "s<s>_", one curve per Theta/Theta_t), and against Theta/Theta_t:
// P^coll (z - z0 >= -4 d and the whole bed) and gamma(13d +- 5d) (mass- and number-weighted),
// with intervals (P^coll: +- 2 block SE; gamma: the 95 % time-block bootstrap-t interval).
// Cases that are not steady or whose closure failed are drawn hollow.
core::Status WriteDemCaseFigures(const std::vector<DemCaseRow>& rows,
                                 const std::filesystem::path& dir);

}  // namespace splash::compare
