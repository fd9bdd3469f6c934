#include "sim/transport_options.h"

#include <cmath>

#include <fmt/format.h>

namespace splash::sim {
namespace {

core::Status Bad(const std::string& msg) {
  return core::Fail(core::ErrorCode::kInvalidArgument, "{}", msg);
}

}  // namespace

double ReferenceThetaT(double s, double Re) {
  if (Re != 10) return 0;
  if (s == 2) return 0.12;
  if (s == 2000) return 0.004;
  return 0;
}

double TransportOptions::ThetaT() const { return theta_t > 0 ? theta_t : ReferenceThetaT(s, Re); }
double TransportOptions::Theta() const { return theta > 0 ? theta : theta_ratio * ThetaT(); }

core::Status TransportOptions::Validate() const {
  if (!(s > 1) || !std::isfinite(s)) return Bad(fmt::format("flow.s must be > 1, got {}", s));
  if (!(Re > 0) || !std::isfinite(Re)) return Bad(fmt::format("flow.Re must be > 0, got {}", Re));
  if (theta < 0 || !std::isfinite(theta)) {
    return Bad(fmt::format("flow.theta must be > 0, got {}", theta));
  }
  if (theta == 0) {
    if (!(theta_ratio > 0)) {
      return Bad(fmt::format("flow.theta_ratio must be > 0, got {}", theta_ratio));
    }
    if (!(ThetaT() > 0)) {
      return Bad(fmt::format(
          "flow.theta_t: no reference threshold for s = {}, Re = {}; give flow.theta or "
          "flow.theta_t",
          s, Re));
    }
  }
  if (theta_t < 0) return Bad("flow.theta_t must be >= 0");
  if (!(d_min > 0) || !(d_max >= d_min)) {
    return Bad(fmt::format("domain.d_min, domain.d_max must satisfy 0 < d_min <= d_max ({}, {})",
                           d_min, d_max));
  }
  if (length_x != 0 && !(length_x >= 3 * d_max)) {
    return Bad(
        fmt::format("domain.length_x = {} d is smaller than a few grains (need >= 3 d_max = {} d)",
                    length_x, 3 * d_max));
  }
  if (!(bed_depth >= 1))
    return Bad(fmt::format("domain.bed_depth must be >= 1 d, got {}", bed_depth));
  if (fluid_height != 0 && !(fluid_height > bed_depth + 5)) {
    return Bad(fmt::format("domain.fluid_height = {} d must be well above the bed", fluid_height));
  }
  if (!(stiffness_multiplier > 0)) return Bad("contact.stiffness_multiplier must be > 0");
  if (tangential != "coulomb" && tangential != "cundall-strack") {
    return Bad(fmt::format(
        "contact.tangential must be \"coulomb\" or \"cundall-strack\", got \"{}\"", tangential));
  }
  if (!(mu >= 0)) return Bad("contact.mu must be >= 0");
  if (!(nu_t_ratio >= 0) || !std::isfinite(nu_t_ratio)) {
    return Bad(fmt::format("contact.nu_t_ratio must be >= 0, got {}", nu_t_ratio));
  }
  if (!(restitution == 0 || (restitution > 0 && restitution < 1))) {
    return Bad(fmt::format(
        "contact.restitution must be 0 (the cited constants) or in (0, 1), got {}", restitution));
  }
  if (drag_law != "sphere" && drag_law != "natural") {
    return Bad(fmt::format("drag.law must be \"sphere\" or \"natural\", got \"{}\"", drag_law));
  }
  for (auto [v, name] : {std::pair{dt, "time.dt"},
                         {settle_time, "time.settle_time"},
                         {spinup_time, "time.spinup_time"},
                         {averaging_time, "time.averaging_time"},
                         {series_interval, "output.series_interval"},
                         {snapshot_interval, "output.snapshot_interval"},
                         {checkpoint_interval, "output.checkpoint_interval"},
                         {profile_height, "output.profile_height"}}) {
    if (!(v >= 0) || !std::isfinite(v)) return Bad(fmt::format("{} must be >= 0, got {}", name, v));
  }
  if (fluid_every < 1) return Bad("fluid.fluid_every must be >= 1");
  if (fluid_solver != "quasi-steady" && fluid_solver != "quasi-steady-explicit" &&
      fluid_solver != "transient") {
    return Bad(fmt::format(
        "fluid.solver must be \"quasi-steady\", \"quasi-steady-explicit\" or \"transient\", got "
        "\"{}\"",
        fluid_solver));
  }
  if (!(drag_average_time >= 0)) return Bad("fluid.drag_average_time must be >= 0");
  if (sample_every < 1) return Bad("output.sample_every must be >= 1");
  if (contact_every < 1) return Bad("output.contact_every must be >= 1");
  if (!(profile_dz > 0)) return Bad("output.profile_dz must be > 0");
  if (balance_refine < 0 || balance_refine > 16) {
    return Bad("output.balance_refine must be in 0-16 (sub-bins per profile bin; 0: automatic)");
  }
  if (!(plane_dz > 0)) return Bad("output.plane_dz must be > 0");
  if (!(neighbour_skin >= 0 && neighbour_skin <= 5)) {
    return Bad("contact.neighbour_skin must be in [0, 5] d (0: automatic)");
  }
  if (!(neighbour_horizon <= 100)) {
    return Bad("contact.neighbour_horizon must be <= 100 d/U (negative: automatic, 0: off)");
  }
  if (threads < 0) return Bad("threads must be >= 0");
  // The time step against the stability limit of the contact law.
  const ContactOptions c = Contact();
  const double tc = c.ContactTime(SphereMass(d_min) / 2);
  if (dt > tc / 5) {
    return Bad(
        fmt::format("time.dt = {} is above the stability limit t_c,min/5 = {:.4g}", dt, tc / 5));
  }
  return core::Ok();
}

ContactOptions TransportOptions::Contact() const {
  ContactOptions c = ContactOptions::Cited(1.0 / (s - 1), stiffness_multiplier);
  c.mu = mu;
  c.tangential = tangential == "cundall-strack" ? TangentialLaw::kCundallStrack
                                                : TangentialLaw::kRegularisedCoulomb;
  c.nu_t = nu_t_ratio * c.nu_n;
  if (restitution > 0) c.damping_alpha = ContactOptions::DampingForRestitution(restitution);
  return c;
}

DragOptions TransportOptions::Drag() const {
  DragOptions d;
  if (drag_law == "natural") d.law = DragLaw::kNatural;
  return d;
}

TransportOptions TransportOptions::Resolved() const {
  TransportOptions r = *this;
  const bool salt = saltation();
  if (r.theta == 0) r.theta = Theta();
  if (r.theta_t == 0) r.theta_t = ReferenceThetaT(s, Re);
  if (r.length_x == 0) r.length_x = salt ? 1000 : 100;
  if (r.fluid_height == 0) r.fluid_height = salt ? 2000 : 100;
  if (r.neighbour_skin == 0) r.neighbour_skin = salt ? 0.5 : 0.2;
  if (r.neighbour_horizon < 0) r.neighbour_horizon = salt ? 2.0 : 0;
  const ContactOptions c = Contact();
  if (r.dt == 0) r.dt = c.ContactTime(SphereMass(d_min) / 2) / 20;
  if (r.settle_time == 0) {
    const double h_loose = 1.35 * r.bed_depth * 1.25 + 2;
    r.settle_time = 3 * std::sqrt(2 * h_loose * s);
  }
  if (r.spinup_time == 0) r.spinup_time = salt ? 1e4 : 1e3;
  if (r.averaging_time == 0) r.averaging_time = salt ? 5e4 : 5e3;
  if (r.seed_kick < 0) r.seed_kick = salt ? 0.5 : 0.0;
  if (r.series_interval == 0) r.series_interval = salt ? 10 : 1;
  // ~20 snapshots over the averaging window; at most ~100 over the whole flowing run (a short
  // averaging window after a long spin-up gave one snapshot every step).
  if (r.snapshot_interval == 0) {
    r.snapshot_interval = std::max(r.averaging_time / 20, (r.spinup_time + r.averaging_time) / 100);
  }
  if (r.checkpoint_interval == 0) r.checkpoint_interval = (r.spinup_time + r.averaging_time) / 10;
  if (r.profile_height == 0) r.profile_height = salt ? 150 : 40;
  // Sub-bins where the dense bed surface shears within a fraction of d (bedload); none in dilute
  // saltation, where products of sub-bin means that share grains add more bias than they remove.
  if (r.balance_refine == 0) r.balance_refine = salt ? 1 : 4;
  return r;
}

std::vector<TransportOptions::Field> TransportOptions::Fields() {
  return {
      {"flow.s", &s, "density ratio rho_p/rho_f"},
      {"flow.Re", &Re, "particle Reynolds number sqrt((s-1)gd) d/nu"},
      {"flow.theta", &theta, "Shields number (0: theta_ratio x Theta_t)"},
      {"flow.theta_ratio", &theta_ratio, "Theta/Theta_t"},
      {"flow.theta_t", &theta_t,
       "threshold Theta_t (0: the paper's reference, 0.12 at s=2 and 0.004 at s=2000)"},
      {"domain.length_x", &length_x, "periodic length, d (0: auto)"},
      {"domain.bed_depth", &bed_depth, "mobile bed depth, d"},
      {"domain.fluid_height", &fluid_height, "fluid column height H, d (0: auto)"},
      {"domain.d_min", &d_min, "smallest diameter, d"},
      {"domain.d_max", &d_max, "largest diameter, d"},
      {"contact.stiffness_multiplier", &stiffness_multiplier, "k_n multiplier (restitution kept)"},
      {"contact.tangential", &tangential, "coulomb (regularised) or cundall-strack"},
      {"contact.mu", &mu, "friction coefficient"},
      {"contact.nu_t_ratio", &nu_t_ratio,
       "tangential damping nu_t / nu_n (both laws; Cundall-Strack's dashpot; 0: spring only)"},
      {"contact.restitution", &restitution,
       "normal restitution: 0 = the cited constants (e = 0.82-0.90 by pair), or one e in (0, 1) "
       "for every pair"},
      {"drag.law", &drag_law,
       "drag law: sphere (model.md 4.2) or natural (Ferguson & Church 2004, C1 = 18, C2 = 1)"},
      {"contact.neighbour_skin", &neighbour_skin,
       "Verlet-list skin of the neighbour search, d (0: 0.5 saltation, 0.2 bedload; speed "
       "only: the results do not depend on it)",
       false},
      {"contact.neighbour_horizon", &neighbour_horizon,
       "growth of a fast grain's half-skin per unit speed, d/U (negative: automatic, 0: off; "
       "speed only)",
       false},
      {"time.dt", &dt, "time step, d/U (0: t_c,min/20)"},
      {"time.settle_time", &settle_time, "settling without flow, d/U (0: auto)"},
      {"time.spinup_time", &spinup_time, "spin-up, d/U (0: auto)"},
      {"time.averaging_time", &averaging_time, "averaging window, d/U (0: auto)"},
      {"fluid.solver", &fluid_solver,
       "quasi-steady (implicit drag, default), quasi-steady-explicit, or transient "
       "(model.md 3.5)"},
      {"fluid.fluid_every", &fluid_every, "DEM steps per fluid update"},
      {"fluid.drag_average_time", &drag_average_time,
       "averaging time of the drag fed to the fluid, d/U"},
      {"fluid.seed_kick", &seed_kick, "upward kick of top grains, U (-1: auto)"},
      {"output.series_interval", &series_interval, "observables, d/U (0: auto)"},
      {"output.snapshot_interval", &snapshot_interval, "particle snapshots, d/U (0: auto)"},
      {"output.checkpoint_interval", &checkpoint_interval, "checkpoints, d/U (0: auto)"},
      {"output.sample_every", &sample_every, "steps between profile samples"},
      {"output.contact_every", &contact_every,
       "steps between samples of the contact terms (energy balance, plane stresses)"},
      {"output.profile_dz", &profile_dz, "profile bin height, d"},
      {"output.balance_refine", &balance_refine,
       "energy-balance sub-bins per profile bin (model.md 6.9; 0: 4 bedload, 1 saltation)"},
      {"output.profile_height", &profile_height, "profile top, d (0: auto)"},
      {"output.plane_dz", &plane_dz, "method-of-planes spacing, d"},
      {"seed", &seed, "random seed (placement, diameters)"},
      {"threads", &threads, "OpenMP threads (0: automatic, one per 2 500 grains up to all cores)"},
  };
}

std::string TransportOptions::CheckpointToml() const {
  TransportOptions copy = *this;
  core::OptionFields f;
  for (const Field& field : copy.Fields()) {
    if (field.in_checkpoint) f.Add(field.key, field.target);
  }
  return f.ToToml();
}

core::Result<TransportOptions> TransportOptions::FromCheckpointToml(
    const std::string& text, const std::string& source_name) {
  TransportOptions o;
  core::OptionFields f;
  for (const Field& field : o.Fields()) {
    if (field.in_checkpoint) f.Add(field.key, field.target);
  }
  SPLASH_RETURN_IF_ERROR(f.FromToml(text, source_name, /*require_all=*/true));
  return o;
}

}  // namespace splash::sim
