// The cessation threshold Theta_t: "the minimal Shields number at which transport once initiated
// can be sustained" (the reference paper, model.md 5.4). A descending ladder of Shields numbers
// is run from a transporting state: the first rung starts from a settled bed (flow on, seed kick),
// every further rung continues from the grains of the previous one (TransportRun::ContinueAt),
// until a rung dies out. The transport load (M_moving, or Q) of the sustained rungs is fitted
// linearly in Theta (weighted by 1/se^2) and extrapolated to zero: Theta_t = -a/b with its
// delta-method standard error; the dead rung just below confirms it.
//
// Finite-size extinction (model.md 5.4 revision 2): a rung measures cessation only when many
// grains fly, N_fly = M_moving L_x W / m_mean >= `min_flying` (10). Rungs below it are flagged
// (`small_box`) and left out of the fit, with the L_x that would give min_flying; a rung that
// dies after a small-box rung is evidence of nothing and never confirms the threshold. Both
// loads, Q and M_moving, are extrapolated; the headline is `fit`'s, and the difference between
// the two is reported as a systematic error.
//
// A rung is dead when its Q over the last quarter of the averaging window is below
// `dead_fraction` of the first rung's Q (transport decays to zero below the threshold; a
// sustained rung keeps a steady Q). Code units (model.md 1.4). Not thread-safe per call.
// Failures: the run's own (physics guards), kInvalidArgument for a ladder that is not strictly
// descending or has fewer than 3 rungs, kRuntime when fewer than 2 rungs sustain transport (no
// extrapolation possible; the rungs are still returned through `on_rung`).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/error.h"
#include "sim/transport_run.h"

namespace splash::sim {

struct ThresholdOptions {
  TransportOptions base;  // s, Re, domain, contacts, ...; flow.theta is set per rung
  // Shields numbers of the ladder (strictly descending). Empty: the multiples `ratios` of
  // `theta_guess` (or of the paper's reference Theta_t for (s, Re) when theta_guess is 0).
  std::vector<double> thetas;
  std::vector<double> ratios = {2.0, 1.6, 1.3, 1.1, 0.95, 0.8, 0.65, 0.5};
  double theta_guess = 0;
  double spinup_time = 0;     // per continued rung, d/U (0: the base's resolved spin-up / 2)
  double averaging_time = 0;  // per rung, d/U (0: the base's resolved averaging time)
  // The load fitted against Theta, "Q" or "M_moving", over the lowest `fit_rungs` sustained rungs
  // (0: all of them): a straight line holds only near the threshold (Q grows faster than
  // linearly further up), and M_moving of the moving grains stays finite as transport stops
  // (bedload reference ladder, bench/results/2026-12-14-threshold-s2: M_moving over all five
  // sustained rungs extrapolated to 0.086, below the dead rung at 0.096; Q over the lowest three
  // to 0.099, inside the bracket).
  std::string fit = "Q";
  int fit_rungs = 3;
  double dead_fraction = 0.02;
  // Rungs with fewer grains in flight are left out of the fit (the run summary's own rule).
  double min_flying = kMinFlying;
  bool stop_at_first_dead = true;

  core::Status Validate() const;
};

struct ThresholdRung {
  double theta = 0, theta_ratio = 0;
  double Q = 0, Q_se = 0, M_moving = 0, M_moving_se = 0;
  double Q_last_quarter = 0;
  // Grains in flight and the box length (NaN / 0: unknown, the rung is used as it is).
  double n_fly = NAN, length_x = 0;
  bool alive = false;
  bool small_box = false;  // set by the fit: n_fly < min_flying
  TransportSummary summary;
};

// One load's straight line through the fitted rungs, extrapolated to zero.
struct LoadFit {
  bool ok = false;
  std::string error;  // why not (ok = false)
  double theta_t = NAN, theta_t_se = NAN;
  double slope = 0, intercept = 0;  // load = intercept + slope * Theta
  int rungs = 0;
};

struct ThresholdResult {
  std::vector<ThresholdRung> rungs;
  double theta_t = 0, theta_t_se = 0;  // extrapolated, of the load `fit`
  double slope = 0, intercept = 0;     // load = intercept + slope * Theta
  int fitted_rungs = 0;
  double lowest_alive = 0, highest_dead = 0;  // the bracket from the ladder (0: none)
  bool confirmed = false;  // a dead rung below the extrapolated value, after a big-enough rung
  bool died_on_small_box = false;  // the first dead rung follows a small-box rung
  std::string fit;
  LoadFit q, m_moving;                 // both loads' fits
  double theta_t_systematic = NAN;     // |Theta_t(Q) - Theta_t(M_moving)|, when both fit
  int small_box_rungs = 0;             // sustained rungs left out: n_fly < min_flying
  double length_x_for_min_flying = 0;  // the largest L_x any of them needed, d
};

// Fits `res->rungs` (ladder order, descending Theta) as FindThreshold does and fills every other
// field of `res`; for refitting a finished ladder (`splash dem threshold --refit`). Failures as
// FindThreshold's fit (fewer than 2 sustained rungs, a load that does not grow with Theta).
core::Status FitThreshold(const ThresholdOptions& options, ThresholdResult* res);

core::Result<ThresholdResult> FindThreshold(
    const ThresholdOptions& options, const std::function<void(const ThresholdRung&)>& on_rung);

// `splash dem threshold`: a ladder run (or a finished one refitted) into its folder.
struct ThresholdStudyOptions {
  ThresholdOptions ladder;
  std::filesystem::path output_dir;
  // Refit the rungs of output_dir/threshold_rungs.csv with ladder.fit and ladder.fit_rungs
  // instead of running the ladder (the table and its provenance are kept).
  bool refit = false;
  bool overwrite = false;    // a new ladder in a folder that holds an earlier one's files
  std::string config_toml;   // the resolved configuration, for the provenance
  std::string command_line;  // for the provenance
};

// What the study reports as it goes: `started` once the options and the folder are checked,
// `rung` for every rung as it finishes (or as it is read back on a refit). Both may be null.
struct ThresholdProgress {
  std::function<void()> started;
  std::function<void(const ThresholdRung&)> rung;
};

// Validates, prepares the folder (core/output_folder.h), runs FindThreshold (or reads the rungs
// back and FitThreshold), then writes threshold_rungs.csv (not on a refit; also when the fit
// fails), threshold.json and threshold.png/.svg (docs/formats/dem.md). Failures: the options'
// (kInvalidArgument), a folder holding an earlier ladder, --refit without a finished ladder
// (kInvalidArgument), the run's and the fit's (above), I/O naming the file.
core::Result<ThresholdResult> RunThresholdStudy(const ThresholdStudyOptions& options,
                                                const ThresholdProgress& progress);

// The rung table's header line, one rung's line, and the closing paragraph, as the command
// prints them (each ends with a newline).
std::string ThresholdRungHeader();
std::string FormatThresholdRung(const ThresholdRung& r, double min_flying);
std::string FormatThresholdResult(const ThresholdResult& res, const ThresholdStudyOptions& options);

}  // namespace splash::sim
