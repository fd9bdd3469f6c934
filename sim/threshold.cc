#include "sim/threshold.h"

#include <fmt/format.h>
#include <gsl/gsl_fit.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <span>

#include "core/atomic_file.h"
#include "core/output_folder.h"
#include "core/plot.h"
#include "core/provenance.h"
#include "core/table.h"

namespace splash::sim {

core::Status ThresholdOptions::Validate() const {
  auto bad = [](const std::string& m) {
    return tl::unexpected(core::Error{core::ErrorCode::kInvalidArgument, m});
  };
  const std::vector<double>& l = thetas.empty() ? ratios : thetas;
  if (l.size() < 3)
    return bad(fmt::format(
        "threshold: the ladder (--ladder or --ratios) needs at least 3 rungs, got {}", l.size()));
  for (size_t k = 0; k < l.size(); ++k) {
    if (!(l[k] > 0)) return bad(fmt::format("threshold: rung {} is {} (must be > 0)", k, l[k]));
    if (k > 0 && !(l[k] < l[k - 1])) {
      return bad(fmt::format("threshold: the ladder must descend strictly (rung {}: {} after {})",
                             k, l[k], l[k - 1]));
    }
  }
  if (thetas.empty() && !(theta_guess > 0) && ReferenceThetaT(base.s, base.Re) <= 0) {
    return bad(
        fmt::format("threshold: no reference Theta_t for s = {}, Re = {}; give "
                    "--theta-guess or an explicit --ladder",
                    base.s, base.Re));
  }
  {
    TransportOptions b = base;  // the Shields number comes from the ladder
    b.theta = thetas.empty() ? 1.0 : thetas.front();
    SPLASH_RETURN_IF_ERROR(b.Validate());
  }
  if (fit != "M_moving" && fit != "Q") {
    return bad(fmt::format("threshold: --fit must be M_moving or Q, got '{}'", fit));
  }
  if (fit_rungs < 0 || fit_rungs == 1) {
    return bad(fmt::format("threshold: fit_rungs must be 0 (all) or >= 2, got {}", fit_rungs));
  }
  if (!(dead_fraction > 0 && dead_fraction < 1)) {
    return bad(fmt::format("threshold: dead_fraction must be in (0, 1), got {}", dead_fraction));
  }
  if (!(min_flying >= 0)) {
    return bad(fmt::format("threshold: min_flying must be >= 0, got {}", min_flying));
  }
  if (!(spinup_time >= 0) || !(averaging_time >= 0)) {
    return bad("threshold: spinup_time and averaging_time must be >= 0");
  }
  return core::Ok();
}

namespace {

// The weighted straight line of one load over the rungs (x, y, w), extrapolated to zero.
LoadFit FitLine(const std::vector<double>& x, const std::vector<double>& y,
                const std::vector<double>& w) {
  LoadFit f;
  f.rungs = static_cast<int>(x.size());
  if (x.size() < 2) {
    f.error = fmt::format("only {} rung(s) to fit", x.size());
    return f;
  }
  double c0, c1, cov00, cov01, cov11, chisq;
  gsl_fit_wlinear(x.data(), 1, w.data(), 1, y.data(), 1, x.size(), &c0, &c1, &cov00, &cov01, &cov11,
                  &chisq);
  // With weights 1/se^2, scale the covariance by the reduced chi^2 when it exceeds 1 (scatter
  // beyond the block errors).
  const double dof = static_cast<double>(x.size()) - 2;
  const double scale = dof > 0 ? std::max(1.0, chisq / dof) : 1.0;
  cov00 *= scale;
  cov01 *= scale;
  cov11 *= scale;
  f.intercept = c0;
  f.slope = c1;
  if (!(c1 > 0)) {
    f.error = fmt::format(
        "the load does not grow with Theta over the sustained rungs (slope {:.3g}); lengthen the "
        "averaging or widen the ladder",
        c1);
    return f;
  }
  const double x0 = -c0 / c1;
  f.theta_t = x0;
  // Delta method for x0 = -c0/c1.
  const double v = (cov00 + x0 * x0 * cov11 + 2 * x0 * cov01) / (c1 * c1);
  f.theta_t_se = std::sqrt(std::max(0.0, v));
  f.ok = true;
  return f;
}

}  // namespace

core::Status FitThreshold(const ThresholdOptions& options, ThresholdResult* res) {
  // The sustained rungs above the first dead one, less those with too few grains in flight.
  res->fit = options.fit;
  res->lowest_alive = 0;
  res->highest_dead = 0;
  res->died_on_small_box = false;
  res->small_box_rungs = 0;
  res->length_x_for_min_flying = 0;
  std::vector<size_t> used;
  bool previous_small = false;
  for (size_t k = 0; k < res->rungs.size(); ++k) {
    ThresholdRung& r = res->rungs[k];
    r.small_box = std::isfinite(r.n_fly) && r.n_fly < options.min_flying;
    if (!r.alive) {
      res->highest_dead = std::max(res->highest_dead, r.theta);
      res->died_on_small_box = previous_small;
      break;
    }
    res->lowest_alive = r.theta;
    previous_small = r.small_box;
    if (r.small_box) {
      ++res->small_box_rungs;
      if (r.length_x > 0) {
        res->length_x_for_min_flying =
            std::max(res->length_x_for_min_flying,
                     LengthXForFlying(r.length_x, r.n_fly, options.min_flying));
      }
      continue;
    }
    used.push_back(k);
  }
  // The lowest fit_rungs of them (the last in ladder order).
  if (options.fit_rungs > 0 && used.size() > static_cast<size_t>(options.fit_rungs)) {
    used.erase(used.begin(),
               used.begin() + static_cast<std::ptrdiff_t>(used.size()) - options.fit_rungs);
  }
  auto fit_load = [&](bool q) {
    std::vector<double> x, y, w;
    for (size_t k : used) {
      const ThresholdRung& r = res->rungs[k];
      const double v = q ? r.Q : r.M_moving;
      const double se = q ? r.Q_se : r.M_moving_se;
      x.push_back(r.theta);
      y.push_back(v);
      w.push_back(se > 0 && std::isfinite(se) ? 1 / (se * se) : 1.0);
    }
    return FitLine(x, y, w);
  };
  res->q = fit_load(true);
  res->m_moving = fit_load(false);
  res->theta_t_systematic =
      res->q.ok && res->m_moving.ok ? std::fabs(res->q.theta_t - res->m_moving.theta_t) : NAN;
  const LoadFit& f = options.fit == "Q" ? res->q : res->m_moving;
  res->fitted_rungs = f.rungs;
  res->intercept = f.intercept;
  res->slope = f.slope;
  res->theta_t = f.theta_t;
  res->theta_t_se = f.theta_t_se;
  if (used.size() < 2) {
    std::string small;
    if (res->small_box_rungs > 0) {
      small = fmt::format(
          "; {} sustained rung(s) had fewer than {:g} grains in flight (N_fly) and were left out: "
          "a box of L_x >= {:.0f} d would give {:g}; run the ladder on such a box",
          res->small_box_rungs, options.min_flying, res->length_x_for_min_flying,
          options.min_flying);
    }
    return core::Fail(core::ErrorCode::kRuntime,
                      "threshold: only {} rung(s) with sustained transport to fit (the first at "
                      "Theta = {:.4g}){}",
                      used.size(), res->rungs.empty() ? 0.0 : res->rungs.front().theta,
                      small.empty() ? std::string("; start the ladder higher") : small);
  }
  if (!f.ok) return core::Fail(core::ErrorCode::kRuntime, "threshold: {}", f.error);
  res->confirmed = res->highest_dead > 0 && !res->died_on_small_box &&
                   res->highest_dead <= f.theta_t + 2 * f.theta_t_se;
  return core::Ok();
}

core::Result<ThresholdResult> FindThreshold(
    const ThresholdOptions& options, const std::function<void(const ThresholdRung&)>& on_rung) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  std::vector<double> thetas = options.thetas;
  if (thetas.empty()) {
    const double guess = options.theta_guess > 0 ? options.theta_guess
                                                 : ReferenceThetaT(options.base.s, options.base.Re);
    for (double r : options.ratios) thetas.push_back(r * guess);
  }
  TransportOptions first = options.base;
  first.theta = thetas.front();
  first = first.Resolved();
  const double spin = options.spinup_time > 0 ? options.spinup_time : 0.5 * first.spinup_time;
  const double avg = options.averaging_time > 0 ? options.averaging_time : first.averaging_time;
  first.averaging_time = avg;
  auto run = TransportRun::Create(first);
  if (!run) return tl::unexpected(run.error());
  ThresholdResult res;
  res.fit = options.fit;
  double q_first = NAN;
  for (size_t k = 0; k < thetas.size(); ++k) {
    if (k > 0) SPLASH_RETURN_IF_ERROR(run->ContinueAt(thetas[k], spin, avg));
    spdlog::info("threshold: rung {} of {}: Theta = {:.4g}", k + 1, thetas.size(), thetas[k]);
    SPLASH_RETURN_IF_ERROR(run->Advance(run->total_steps(), nullptr));
    auto s = run->Summarise();
    if (!s) return tl::unexpected(s.error());
    ThresholdRung r;
    r.theta = thetas[k];
    r.theta_ratio = s->theta_t > 0 ? thetas[k] / s->theta_t : NAN;
    r.Q = s->Q;
    r.Q_se = s->Q_se;
    r.M_moving = s->M_moving;
    r.M_moving_se = s->M_moving_se;
    r.n_fly = s->n_fly;
    r.length_x = run->options().length_x;
    if (r.n_fly < options.min_flying) {
      spdlog::warn(
          "threshold: rung {} (Theta = {:.4g}) has only {:.3g} grains in flight (N_fly < {:g}): "
          "it is left out of the fit; a box of L_x >= {:.0f} d would give {:g}",
          k + 1, thetas[k], r.n_fly, options.min_flying,
          LengthXForFlying(r.length_x, r.n_fly, options.min_flying), options.min_flying);
    }
    const auto& q = run->series().Q;
    const size_t n = q.size(), from = n - std::max<size_t>(1, n / 4);
    double sum = 0;
    for (size_t i = from; i < n; ++i) sum += q[i];
    r.Q_last_quarter = n > 0 ? sum / static_cast<double>(n - from) : 0;
    if (k == 0) q_first = r.Q_last_quarter;
    r.alive = r.Q_last_quarter > options.dead_fraction * q_first;
    r.summary = *s;
    res.rungs.push_back(r);
    if (on_rung) on_rung(r);
    if (k == 0 && !r.alive) break;
    if (!r.alive && options.stop_at_first_dead) break;
  }
  SPLASH_RETURN_IF_ERROR(FitThreshold(options, &res));
  return res;
}

// ---- the study: a ladder into its folder ---------------------------------------------------

namespace {

namespace fs = std::filesystem;

// The rungs of a finished ladder's threshold_rungs.csv. Tables written before N_fly was recorded
// get it from M_moving, the base's L_x and the mean mass of its uniform diameters.
core::Result<std::vector<ThresholdRung>> ReadRungs(const fs::path& csv, const ThresholdOptions& o) {
  auto t = core::ReadCsv(csv);
  if (!t) return tl::unexpected(t.error());
  for (const char* c :
       {"theta", "Q", "Q_se", "M_moving", "M_moving_se", "Q_last_quarter", "alive"}) {
    if (auto col = t->Require(c, csv.string()); !col) return tl::unexpected(col.error());
  }
  const double tt = ReferenceThetaT(o.base.s, o.base.Re);
  const TransportOptions base = o.base.Resolved();
  const double d4 = std::pow(base.d_max, 4) - std::pow(base.d_min, 4);
  const double m_mean = base.d_max > base.d_min ? M_PI / 6 * d4 / (4 * (base.d_max - base.d_min))
                                                : SphereMass(base.d_min);
  const bool has_n_fly = t->Find("N_fly") != nullptr && t->Find("length_x") != nullptr;
  std::vector<ThresholdRung> rungs;
  for (size_t i = 0; i < t->num_rows(); ++i) {
    ThresholdRung r;
    r.theta = t->Get("theta").values[i];
    r.theta_ratio = tt > 0 ? r.theta / tt : 0;
    r.Q = t->Get("Q").values[i];
    r.Q_se = t->Get("Q_se").values[i];
    r.M_moving = t->Get("M_moving").values[i];
    r.M_moving_se = t->Get("M_moving_se").values[i];
    r.Q_last_quarter = t->Get("Q_last_quarter").values[i];
    r.alive = t->Get("alive").values[i] > 0.5;
    r.length_x = has_n_fly ? t->Get("length_x").values[i] : base.length_x;
    r.n_fly = has_n_fly ? t->Get("N_fly").values[i] : r.M_moving * r.length_x / m_mean;
    rungs.push_back(r);
  }
  return rungs;
}

// threshold_rungs.csv's table: one row per rung.
core::Table RungTable(const std::vector<ThresholdRung>& rungs) {
  core::Table t;
  auto add = [&](const char* name, const char* unit, auto get) {
    auto& c = t.AddColumn(name, unit);
    for (const auto& r : rungs) c.values.push_back(get(r));
  };
  add("theta", "1", [](const auto& r) { return r.theta; });
  add("Q", "rho_p d U", [](const auto& r) { return r.Q; });
  add("Q_se", "rho_p d U", [](const auto& r) { return r.Q_se; });
  add("M_moving", "rho_p d", [](const auto& r) { return r.M_moving; });
  add("M_moving_se", "rho_p d", [](const auto& r) { return r.M_moving_se; });
  add("Q_last_quarter", "rho_p d U", [](const auto& r) { return r.Q_last_quarter; });
  add("alive", "1", [](const auto& r) { return r.alive ? 1.0 : 0.0; });
  add("N_fly", "grains", [](const auto& r) { return r.n_fly; });
  add("length_x", "d", [](const auto& r) { return r.length_x; });
  return t;
}

nlohmann::json LoadFitJson(const LoadFit& f) {
  nlohmann::json l = {{"ok", f.ok}, {"rungs", f.rungs}};
  if (f.ok) {
    l["theta_t"] = f.theta_t;
    l["theta_t_se"] = f.theta_t_se;
    l["intercept"] = f.intercept;
    l["slope"] = f.slope;
  } else {
    l["error"] = f.error;
  }
  return l;
}

// threshold.json.
nlohmann::json ThresholdJson(const ThresholdResult& res, const ThresholdStudyOptions& so,
                             const core::Provenance& prov) {
  const ThresholdOptions& o = so.ladder;
  auto finite_or_null = [](double v) {
    return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json();
  };
  return nlohmann::json{{"theta_t", res.theta_t},
                        {"theta_t_se", res.theta_t_se},
                        {"theta_t_reference_paper", ReferenceThetaT(o.base.s, o.base.Re)},
                        {"fit",
                         {{"load", res.fit},
                          {"intercept", res.intercept},
                          {"slope", res.slope},
                          {"rungs", res.fitted_rungs},
                          {"lowest_rungs_option", o.fit_rungs},
                          {"refit_of_a_finished_ladder", so.refit}}},
                        {"theta_t_Q", LoadFitJson(res.q)},
                        {"theta_t_M_moving", LoadFitJson(res.m_moving)},
                        {"theta_t_systematic", finite_or_null(res.theta_t_systematic)},
                        {"min_flying", o.min_flying},
                        {"small_box_rungs", res.small_box_rungs},
                        {"length_x_for_min_flying", res.length_x_for_min_flying},
                        {"lowest_sustained_theta", res.lowest_alive},
                        {"highest_dead_theta", res.highest_dead},
                        {"died_on_a_small_box", res.died_on_small_box},
                        {"confirmed_by_a_dead_rung", res.confirmed},
                        {"s", o.base.s},
                        {"Re", o.base.Re},
                        {"provenance", nlohmann::json::parse(prov.ToJson())}};
}

// The figure: the fitted load against Theta (2 se bars, hollow where the rung died) with the
// fitted line from the extrapolated threshold to the highest fitted rung.
core::PlotPanel ThresholdPanel(const ThresholdResult& res, const std::vector<ThresholdRung>& rungs,
                               const ThresholdOptions& o) {
  core::PlotPanel p;
  p.title = fmt::format("s = {:g}, Re = {:g}: #gH#dt#u = {:.4g} ± {:.2g}", o.base.s, o.base.Re,
                        res.theta_t, 2 * res.theta_t_se);
  p.x_label = "#gH";
  p.y_label = res.fit == "Q" ? "Q (#gr#dp#u d U)" : "M#dmoving#u (#gr#dp#u d)";
  p.y_zero_lines = {0};
  p.x_zero_lines = {res.theta_t};
  core::PlotSeries pts;
  pts.label = "rungs (hollow: died out)";
  pts.style = core::PlotSeries::Style::kPoints;
  for (const auto& r : rungs) {
    const double v = res.fit == "Q" ? r.Q : r.M_moving;
    const double e = res.fit == "Q" ? r.Q_se : r.M_moving_se;
    pts.x.push_back(r.theta);
    pts.y.push_back(v);
    pts.y_lo.push_back(v - 2 * e);
    pts.y_hi.push_back(v + 2 * e);
    pts.hollow.push_back(!r.alive);
  }
  core::PlotSeries line;
  line.label = "weighted linear fit";
  line.style = core::PlotSeries::Style::kLine;
  line.line_style = 2;
  double fit_top = res.theta_t;  // the highest fitted rung
  size_t end = 0;
  while (end < rungs.size() && rungs[end].alive) ++end;
  if (end >= static_cast<size_t>(res.fitted_rungs) && res.fitted_rungs > 0) {
    fit_top = rungs[end - static_cast<size_t>(res.fitted_rungs)].theta;
  }
  for (double x : {res.theta_t, fit_top}) {
    line.x.push_back(x);
    line.y.push_back(res.intercept + res.slope * x);
  }
  p.series = {pts, line};
  p.legend_position = core::LegendPosition::kTopLeft;
  return p;
}

// The options, the folder (a new ladder never mixes with an earlier one's files) and, on a
// refit, the finished ladder's table.
core::Status PrepareStudy(const ThresholdStudyOptions& so) {
  SPLASH_RETURN_IF_ERROR(so.ladder.Validate());
  const fs::path& dir = so.output_dir;
  if (!so.refit) {
    core::OutputFolderOptions folder;
    folder.overwrite = so.overwrite;
    SPLASH_RETURN_IF_ERROR(core::PrepareOutputFolder(
        dir, {"threshold_rungs.csv", "threshold.json", "threshold.png", "threshold.svg"}, folder));
  }
  if (so.refit && !fs::exists(dir / "threshold_rungs.csv")) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "--refit: {} not found (no finished ladder in this folder)",
                      (dir / "threshold_rungs.csv").string());
  }
  return core::Ok();
}

// The rungs read back and refitted (each reported through `on_rung`).
core::Result<ThresholdResult> Refit(const ThresholdStudyOptions& so,
                                    const std::function<void(const ThresholdRung&)>& on_rung) {
  auto rungs = ReadRungs(so.output_dir / "threshold_rungs.csv", so.ladder);
  if (!rungs) return tl::unexpected(rungs.error());
  ThresholdResult res;
  for (const ThresholdRung& r : *rungs) {
    res.rungs.push_back(r);
    on_rung(r);
  }
  SPLASH_RETURN_IF_ERROR(FitThreshold(so.ladder, &res));
  return res;
}

}  // namespace

core::Result<ThresholdResult> RunThresholdStudy(const ThresholdStudyOptions& so,
                                                const ThresholdProgress& progress) {
  SPLASH_RETURN_IF_ERROR(PrepareStudy(so));
  if (progress.started) progress.started();
  std::vector<ThresholdRung> rungs;  // every rung, also when the fit fails
  auto on_rung = [&](const ThresholdRung& r) {
    rungs.push_back(r);
    if (progress.rung) progress.rung(r);
  };
  core::Result<ThresholdResult> res =
      so.refit ? Refit(so, on_rung) : FindThreshold(so.ladder, on_rung);
  core::Provenance prov = core::Provenance::Current(so.command_line, so.config_toml);
  prov.seeds["placement"] = so.ladder.base.seed;
  const fs::path& dir = so.output_dir;
  if (!so.refit) {  // a refit keeps the ladder's own table and its provenance
    SPLASH_RETURN_IF_ERROR(
        core::WriteCsv(RungTable(rungs), dir / "threshold_rungs.csv", prov.ToCsvComments()));
  }
  if (!res) return res;
  SPLASH_RETURN_IF_ERROR(core::WriteTextAtomically(dir / "threshold.json",
                                                   ThresholdJson(*res, so, prov).dump(2) + "\n"));
  const core::PlotPanel panel = ThresholdPanel(*res, rungs, so.ladder);
  SPLASH_RETURN_IF_ERROR(
      core::WriteFigure(dir / "threshold", core::FigureOptions{}, std::span(&panel, 1)));
  return res;
}

std::string ThresholdRungHeader() {
  return fmt::format("{:>10s} {:>8s} {:>10s} {:>10s} {:>12s} {:>8s} {:>6s}\n", "Theta", "Th/Tt_ref",
                     "Q", "M_moving", "Q(last 1/4)", "N_fly", "alive");
}

std::string FormatThresholdRung(const ThresholdRung& r, double min_flying) {
  return fmt::format("{:>10.4g} {:>8.3g} {:>10.4g} {:>10.4g} {:>12.4g} {:>8.3g} {:>6s}{}\n",
                     r.theta, r.theta_ratio, r.Q, r.M_moving, r.Q_last_quarter, r.n_fly,
                     r.alive ? "yes" : "DEAD",
                     r.alive && r.n_fly < min_flying ? "  (few grains in flight: not fitted)" : "");
}

std::string FormatThresholdResult(const ThresholdResult& res, const ThresholdStudyOptions& so) {
  const ThresholdOptions& o = so.ladder;
  const LoadFit& other = res.fit == "Q" ? res.m_moving : res.q;
  const char* other_name = res.fit == "Q" ? "M_moving" : "Q";
  const std::string systematic =
      other.ok ? fmt::format("{} gives {:.4g} +- {:.2g}: systematic error {:.2g}", other_name,
                             other.theta_t, 2 * other.theta_t_se, res.theta_t_systematic)
               : fmt::format("{} does not extrapolate ({})", other_name, other.error);
  const std::string dead =
      res.highest_dead > 0
          ? (res.died_on_small_box
                 ? fmt::format("first dead rung {:.4g} died after a rung with few grains in "
                               "flight: evidence of nothing",
                               res.highest_dead)
                 : fmt::format("first dead rung {:.4g}{}", res.highest_dead,
                               res.confirmed ? " (consistent with it within 2 se)"
                                             : " (far ABOVE the extrapolation: check)"))
          : std::string("NO rung died out: not confirmed, extend the ladder down");
  const std::string small_box =
      res.small_box_rungs > 0
          ? fmt::format(
                "{} sustained rung(s) had N_fly < {:g} and were left out: L_x >= {:.0f} "
                "d would give {:g}\n",
                res.small_box_rungs, o.min_flying, res.length_x_for_min_flying, o.min_flying)
          : std::string();
  return fmt::format(
      "Theta_t = {:.4g} +- {:.2g} (2 se; linear extrapolation of {} over the lowest {} sustained "
      "rungs with N_fly >= {:g}); {}; lowest sustained rung {:.4g}, {} (paper: {:g})\n{}"
      "wrote {}/threshold.json, threshold_rungs.csv, threshold.png\n",
      res.theta_t, 2 * res.theta_t_se, res.fit, res.fitted_rungs, o.min_flying, systematic,
      res.lowest_alive, dead, ReferenceThetaT(o.base.s, o.base.Re), small_box,
      so.output_dir.string());
}

}  // namespace splash::sim
