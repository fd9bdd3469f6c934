#include "sim/threshold.h"

#include <fmt/format.h>
#include <gsl/gsl_fit.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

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

}  // namespace splash::sim
