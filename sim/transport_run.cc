#include "sim/transport_run.h"

#include <omp.h>

#include "core/check.h"
#include "core/memory.h"
#include "core/window_gamma.h"

#include <gsl/gsl_rng.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "sim/bed_surface.h"
#include "sim/checkpoint.h"
#include "sim/fluid_coupling.h"

namespace splash::sim {
namespace {

constexpr double kW = 1.0;  // out-of-plane thickness W = d (Ambiguity A6)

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

core::Result<TransportRun> TransportRun::Create(const TransportOptions& options) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  TransportRun run;
  run.o_ = options.Resolved();
  const TransportOptions& o = run.o_;
  run.flow_ = FlowParameters{o.s, o.Re, o.theta};
  SPLASH_RETURN_IF_ERROR(run.flow_.Validate());
  // Before any allocation: about 0.5 kB per grain measured (L_x = 1 000 and 10 000 d), 2 kB
  // allowed for neighbour lists and observers in flow.
  {
    const double grains = o.length_x * (1 + 1.05 * o.bed_depth);
    SPLASH_RETURN_IF_ERROR(core::CheckMemory(
        2048 * grains, fmt::format("a bed of {:.3g} grains (domain.length_x = {:g} d, "
                                   "domain.bed_depth = {:g} d)",
                                   grains, o.length_x, o.bed_depth)));
  }
  // Glued row: spheres of diameter d spaced by L_x / round(L_x) at z = 0.
  std::vector<Particle> ps;
  const int n_glue = static_cast<int>(std::lround(o.length_x));
  for (int i = 0; i < n_glue; ++i) {
    ps.push_back({(i + 0.5) * o.length_x / n_glue, 0.0, 0, 0, 0, 1.0, true});
  }
  // Random loose placement on a jittered lattice of spacing d_max + 0.1 d.
  std::unique_ptr<gsl_rng, void (*)(gsl_rng*)> rng(gsl_rng_alloc(gsl_rng_mt19937), gsl_rng_free);
  gsl_rng_set(rng.get(), static_cast<unsigned long>(o.seed));
  const double a = o.d_max + 0.1;
  const int cols = std::max(3, static_cast<int>(std::floor(o.length_x / a)));
  const double ax = o.length_x / cols;
  const long n_mobile = std::lround(1.05 * o.length_x * o.bed_depth);  // model.md 5.2
  for (long k = 0; k < n_mobile; ++k) {
    const long row = k / cols, col = k % cols;
    Particle p;
    p.d = o.d_min + (o.d_max - o.d_min) * gsl_rng_uniform(rng.get());
    p.x = (col + 0.5) * ax + 0.05 * (gsl_rng_uniform(rng.get()) - 0.5);
    p.z = 0.5 + 0.5 * o.d_max + 0.1 + row * a;
    p.vx = 0.01 * (gsl_rng_uniform(rng.get()) - 0.5);
    ps.push_back(p);
  }
  DemOptions d;
  d.length_x = o.length_x;
  d.g_reduced = run.flow_.g_reduced();
  d.contact = o.Contact();
  d.drag_law = o.Drag();
  d.dt = o.dt;
  d.rho_f = run.flow_.rho_f();
  d.nu = run.flow_.nu();
  d.drag = true;
  d.escape_height = o.fluid_height;
  d.skin = o.neighbour_skin;
  d.skin_horizon = o.neighbour_horizon;
  d.threads = o.threads;
  auto sys = DemSystem::Create(std::move(ps), d);
  if (!sys) return tl::unexpected(sys.error());
  run.sys_ = std::make_unique<DemSystem>(std::move(*sys));
  FluidOptions fo;
  fo.height = o.fluid_height;
  SPLASH_RETURN_IF_ERROR(fo.Validate());
  run.column_ = FluidColumn(fo);
  run.f_avg_.assign(run.column_.num_cells(), 0.0);
  run.beta_avg_.assign(run.column_.num_cells(), 0.0);
  const double dt = run.sys_->dt();
  run.settle_steps_ = std::lround(o.settle_time / dt);
  run.spin_steps_ = std::lround(o.spinup_time / dt);
  run.avg_steps_ = std::max(1L, std::lround(o.averaging_time / dt));
  run.total_steps_ = run.settle_steps_ + run.spin_steps_ + run.avg_steps_;
  run.series_every_ = std::max(1L, std::lround(o.series_interval / dt));
  run.snapshot_every_ = std::max(1L, std::lround(o.snapshot_interval / dt));
  const int nbins = static_cast<int>(std::ceil(o.profile_height / o.profile_dz));
  run.acc_mass_.assign(nbins, 0.0);
  run.acc_mvx_.assign(nbins, 0.0);
  run.acc_phi_.assign(run.column_.num_cells(), 0.0);
  run.acc_u_.assign(run.column_.num_cells() + 1, 0.0);
  // Planes from the exclusion zone (glued top + 1.2 d_max, model.md A9) to the profile top.
  const double z_first = run.exclusion_top();
  const int nplanes = static_cast<int>(std::floor((o.profile_height - z_first) / o.plane_dz)) + 1;
  run.planes_ = PlaneStress(z_first, o.plane_dz, std::max(nplanes, 0), o.length_x * kW);
  run.energy_ = EnergyBalance(o.profile_dz, nbins, o.length_x * kW, o.balance_refine);
  return run;
}

core::Status TransportRun::ContinueAt(double theta, double spinup_time, double averaging_time) {
  if (!done()) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "ContinueAt: the run is at step {} of {}; finish it first", step_,
                      total_steps_);
  }
  if (!(theta > 0) || !(spinup_time >= 0) || !(averaging_time > 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "ContinueAt: need theta > 0, spinup >= 0, averaging > 0 (got {}, {}, {})",
                      theta, spinup_time, averaging_time);
  }
  o_.theta = theta;
  o_.theta_ratio = theta / o_.ThetaT();
  flow_ = FlowParameters{o_.s, o_.Re, theta};
  SPLASH_RETURN_IF_ERROR(flow_.Validate());
  const double dt = sys_->dt();
  spin_steps_ = (step_ - settle_steps_) + std::lround(spinup_time / dt);
  avg_steps_ = std::max(1L, std::lround(averaging_time / dt));
  total_steps_ = settle_steps_ + spin_steps_ + avg_steps_;
  o_.spinup_time = (spin_steps_)*dt;
  o_.averaging_time = avg_steps_ * dt;
  series_ = Series{};
  snapshots_.clear();
  samples_ = Samples{};
  last_in_band_.clear();
  passage_.clear();
  passages_ = 0;
  planes_ = PlaneStress(exclusion_top(), o_.plane_dz, static_cast<int>(planes_.heights().size()),
                        o_.length_x * kW);
  energy_ = energy_.Minus(energy_);
  energy_marks_.clear();
  for (auto* v : {&acc_mass_, &acc_mvx_, &acc_phi_, &acc_u_}) std::fill(v->begin(), v->end(), 0.0);
  profile_samples_ = fluid_samples_ = 0;
  return core::Ok();
}

const char* TransportRun::phase() const {
  if (step_ < settle_steps_) return "settle";
  if (step_ < settle_steps_ + spin_steps_) return "spin-up";
  if (step_ < total_steps_) return "averaging";
  return "done";
}

double TransportRun::CurrentBedHeight() const {
  const auto& p = sys_->particles();
  std::vector<double> z, r;
  for (const Particle& q : p) {
    if (q.fixed) continue;
    z.push_back(q.z);
    r.push_back(0.5 * q.d);
  }
  const auto phi = SolidFraction(column_, z, r, o_.length_x, kW);
  std::vector<double> zc(column_.num_cells());
  for (size_t k = 0; k < zc.size(); ++k) zc[k] = 0.5 * (column_.z()[k] + column_.z()[k + 1]);
  auto s = FindBedSurface(zc, phi, z_glue_top());
  return s ? s->z0 : last_bed_;
}

core::Status TransportRun::StartFlow() {
  // Fluid at rest inside the bed: the imposed stress carried by the top 2 d of the bed.
  last_bed_ = CurrentBedHeight();
  double thick = 0;
  for (size_t k = 0; k < column_.num_cells(); ++k) {
    const double zc = 0.5 * (column_.z()[k] + column_.z()[k + 1]);
    if (zc <= last_bed_ && zc > last_bed_ - 2) thick += column_.cell_height(k);
  }
  for (size_t k = 0; k < column_.num_cells(); ++k) {
    const double zc = 0.5 * (column_.z()[k] + column_.z()[k + 1]);
    f_avg_[k] = (zc <= last_bed_ && zc > last_bed_ - 2 && thick > 0) ? flow_.tau() / thick : 0;
  }
  SPLASH_RETURN_IF_ERROR(column_.SolveQuasiSteady(flow_, f_avg_));
  if (o_.fluid_solver != "quasi-steady-explicit") {
    // Drag sensitivity of the grains at rest; the averaged drag keeps the in-bed stress profile
    // above until the grains' own drag takes over.
    const std::vector<double> f0 = f_avg_;
    UpdateFluid(1.0);
    f_avg_ = f0;
  }
  // Seed transport (model.md 5.2): an upward kick to the grains of the top layer.
  if (o_.seed_kick > 0) {
    for (Particle& q : sys_->mutable_particles()) {
      if (!q.fixed && q.z > last_bed_ - 0.5) q.vz += o_.seed_kick;
    }
  }
  return core::Ok();
}

void TransportRun::UpdateFluid(double alpha) {
  const auto& p = sys_->particles();
  if (alpha < 0) {
    alpha = o_.drag_average_time > 0
                ? std::min(1.0, o_.fluid_every * sys_->dt() / o_.drag_average_time)
                : 1.0;
  }
  // The grains' drag per volume (exactly what they feel), averaged, and its sensitivity to the
  // fluid velocity, dF/du ~ beta = |F|/|u_r| per grain, per volume: the implicit solver uses
  // f(u) = f_avg + beta (u - u_now), so the fluid feels exactly the grains' average drag at a
  // steady state while the beta term keeps the coupling stable. One pass over the grains' slices.
  const bool implicit = o_.fluid_solver != "quasi-steady-explicit";
  const size_t nc = column_.num_cells();
  std::vector<double> f(nc, 0.0), beta(nc, 0.0);
  const DemOptions& d = sys_->options();
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].fixed) continue;
    const double fx = sys_->drag_force(i).x;
    double b = 0;
    if (implicit) {
      const double ux = column_.VelocityAt(p[i].z) - p[i].vx, uz = -p[i].vz;
      const double ur = std::sqrt(ux * ux + uz * uz);
      b = ur > 1e-12 ? DragMagnitude(ur, p[i].d, d.rho_f, d.nu, d.drag_law) / ur
                     : M_PI / 8 * d.rho_f * p[i].d * d.nu * d.drag_law.StokesA();
    }
    ForEachSliceWeight(column_.z(), p[i].z, 0.5 * p[i].d, [&](size_t k, double w) {
      f[k] += fx * w;
      beta[k] += b * w;
    });
  }
  for (size_t k = 0; k < nc; ++k) f[k] /= o_.length_x * kW * column_.cell_height(k);
  for (size_t k = 0; k < f.size(); ++k) f_avg_[k] += alpha * (f[k] - f_avg_[k]);
  if (!implicit) return;
  for (size_t k = 0; k < nc; ++k) {
    const double vol = o_.length_x * kW * column_.cell_height(k);
    beta_avg_[k] += alpha * (beta[k] / vol - beta_avg_[k]);
  }
}

core::Status TransportRun::SolveFluid(bool steady) {
  if (o_.fluid_solver == "quasi-steady-explicit") {
    return column_.SolveQuasiSteady(flow_, f_avg_);
  }
  const size_t nc = column_.num_cells();
  std::vector<double> src(nc);
  for (size_t k = 0; k < nc; ++k) {
    src[k] = beta_avg_[k] * 0.5 * (column_.u()[k] + column_.u()[k + 1]) - f_avg_[k];
  }
  const double dt = (o_.fluid_solver == "transient" && !steady) ? o_.fluid_every * sys_->dt() : 0.0;
  return column_.SolveImplicitDrag(flow_, beta_avg_, src, dt);
}

void TransportRun::RecordSeries() {
  const auto& p = sys_->particles();
  const double z0 = CurrentBedHeight();
  last_bed_ = z0;
  double q = 0, m = 0, mm = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].fixed) continue;
    q += sys_->mass(i) * p[i].vx;
    if (p[i].z > z0) {
      m += sys_->mass(i);
      if (p[i].vx * p[i].vx + p[i].vz * p[i].vz > 0.05 * 0.05) mm += sys_->mass(i);
    }
  }
  const double area = o_.length_x * kW;
  // Fluid stress at the bed by interpolation on the nodes.
  const auto& zn = column_.z();
  const auto& tf = column_.tau_f();
  double tau_bed = tf.back();
  for (size_t k = 0; k + 1 < zn.size(); ++k) {
    if (zn[k] <= z0 && z0 < zn[k + 1]) {
      tau_bed = tf[k] + (z0 - zn[k]) / (zn[k + 1] - zn[k]) * (tf[k + 1] - tf[k]);
      break;
    }
  }
  series_.step.push_back(step_);
  series_.time.push_back(sys_->time());
  series_.Q.push_back(q / area);
  series_.M.push_back(m / area);
  series_.M_moving.push_back(mm / area);
  series_.kinetic_energy.push_back(sys_->KineticEnergy() / area);
  series_.tau_f_bed.push_back(tau_bed);
  series_.bed_height.push_back(z0);
}

void TransportRun::SampleProfiles() {
  const auto& p = sys_->particles();
  std::vector<double> z, r;
  for (size_t i = 0; i < p.size(); ++i) {
    if (p[i].fixed) continue;
    const int b = static_cast<int>(std::floor(p[i].z / o_.profile_dz));
    if (b >= 0 && b < static_cast<int>(acc_mass_.size())) {
      acc_mass_[b] += sys_->mass(i);
      acc_mvx_[b] += sys_->mass(i) * p[i].vx;
    }
    const double above = p[i].z - last_bed_;
    if (above > 6 && above < 20) {
      if (last_in_band_.size() != p.size()) {
        last_in_band_.assign(p.size(), -2.0);
        passage_.assign(p.size(), -1.0);
      }
      const double sample = static_cast<double>(profile_samples_);
      if (last_in_band_[i] != sample - 1) passage_[i] = passages_++;
      last_in_band_[i] = sample;
      samples_.particle.push_back(passage_[i]);
      samples_.frame.push_back(static_cast<double>(profile_samples_));
      samples_.t.push_back(sys_->time());
      samples_.x.push_back(p[i].x);
      samples_.z.push_back(p[i].z);
      samples_.vx.push_back(p[i].vx);
      samples_.vz.push_back(p[i].vz);
      samples_.mass.push_back(sys_->mass(i));
    }
    z.push_back(p[i].z);
    r.push_back(0.5 * p[i].d);
  }
  ++profile_samples_;
  energy_.AddKineticSample(*sys_);
  const auto phi = SolidFraction(column_, z, r, o_.length_x, kW);
  for (size_t k = 0; k < phi.size(); ++k) acc_phi_[k] += phi[k];
  for (size_t k = 0; k < column_.u().size(); ++k) acc_u_[k] += column_.u()[k];
  ++fluid_samples_;
}

void TransportRun::TakeSnapshot() {
  Snapshot s;
  s.step = step_;
  s.time = sys_->time();
  for (const Particle& q : sys_->particles()) {
    s.x.push_back(q.x);
    s.z.push_back(q.z);
    s.vx.push_back(q.vx);
    s.vz.push_back(q.vz);
    s.omega.push_back(q.omega);
  }
  snapshots_.push_back(std::move(s));
}

void TransportRun::AddContactTerms() {
  const auto& p = sys_->particles();
  const DemSystem::ContactSlots c = sys_->contact_slots();
  // The touching slots, in pair order.
  touching_.clear();
  for (size_t k = 0; k < c.overlap.size(); ++k) {
    if (c.overlap[k] > 0) touching_.push_back(static_cast<int32_t>(k));
  }
  const size_t nc = touching_.size();
  auto add = [&](int32_t k, int p_lo, int p_hi, int e_lo, int e_hi) {
    planes_.AddContact(c.i[k], c.j[k], c.force(k), p, p_lo, p_hi);
    energy_.AddContact(c.i[k], c.j[k], c.r(k), c.force(k), p, e_lo, e_hi);
  };
  constexpr int kAll = std::numeric_limits<int>::max();
  const int nt = static_cast<int>(std::min<size_t>(sys_->threads(), nc / kContactsPerThread + 1));
  if (nt <= 1) {
    for (const int32_t k : touching_) add(k, -kAll, kAll, -kAll, kAll);
    return;
  }
  // Each thread owns a height range, cut at quantiles of the contacts' lower ends (for balance),
  // and adds every contact's share in its range, in contact order: each sum gets the same terms
  // in the same order as on one thread, so the results do not depend on the thread count.
  contact_z_.resize(nc);
  for (size_t a = 0; a < nc; ++a) {
    contact_z_[a] = std::min(p[c.i[touching_[a]]].z, p[c.j[touching_[a]]].z);
  }
  std::vector<double> cut(nt + 1);
  for (int t = 1; t < nt; ++t) {
    const auto at = contact_z_.begin() + static_cast<long>(t * nc / nt);
    std::nth_element(contact_z_.begin(), at, contact_z_.end());
    cut[t] = *at;
  }
#pragma omp parallel num_threads(nt)
  for (int t = omp_get_thread_num(); t < nt; t += omp_get_num_threads()) {
    const int e_lo = t == 0 ? -kAll : energy_.SubBinOf(cut[t]);
    const int e_hi = t == nt - 1 ? kAll : energy_.SubBinOf(cut[t + 1]);
    const int p_lo = t == 0 ? -kAll : planes_.PlaneAtOrAbove(cut[t]);
    const int p_hi = t == nt - 1 ? kAll : planes_.PlaneAtOrAbove(cut[t + 1]);
    for (const int32_t k : touching_) add(k, p_lo, p_hi, e_lo, e_hi);
  }
}

core::Status TransportRun::Advance(long max_steps,
                                   const std::function<void(const TransportRun&)>& on_progress) {
  const long flow_on = settle_steps_;
  const long avg_on = settle_steps_ + spin_steps_;
  const long progress_every = std::max(1L, total_steps_ / 100);
  auto fluid_u = [this](double z) { return column_.VelocityAt(z); };
  std::vector<double> z_before;
  bool observing = false;
  const long end = std::min(total_steps_, step_ + max_steps);
  while (step_ < end) {
    if (step_ == flow_on) {
      SPLASH_RETURN_IF_ERROR(StartFlow());
      TakeSnapshot();
    }
    const bool flowing = step_ >= flow_on;
    const bool averaging = step_ >= avg_on;
    // The DEM keeps every pair's force only in steps whose contacts are sampled.
    const bool contacts = averaging && (step_ + 1 - avg_on) % o_.contact_every == 0;
    if (contacts != observing) {
      sys_->set_record_contacts(contacts);
      observing = contacts;
    }
    if (averaging) {
      z_before.resize(sys_->particles().size());
      for (size_t i = 0; i < z_before.size(); ++i) z_before[i] = sys_->particles()[i].z;
    }
    auto st = sys_->Step(flowing ? std::function<double(double)>(fluid_u) : nullptr);
    if (!st) {
      sys_->set_record_contacts(false);
      return st;
    }
    ++step_;
    if (averaging) {
      planes_.AddStep(*sys_, z_before, flow_.g_reduced(), contacts);
      if (contacts) {
        AddContactTerms();  // with the velocities at the end of the step
        energy_.EndContactStep();
      }
    }
    if (flowing && (step_ - flow_on) % o_.fluid_every == 0) {
      UpdateFluid();
      auto fs = SolveFluid(false);
      if (!fs) {
        sys_->set_record_contacts(false);
        return core::Fail(core::ErrorCode::kRuntime, "step {}: fluid solve failed: {}", step_,
                          fs.error().message);
      }
      if (averaging) {
        const auto zp = planes_.heights();
        std::vector<double> tf(zp.size());
        const auto& zn = column_.z();
        const auto& t = column_.tau_f();
        size_t k = 0;
        for (size_t e = 0; e < zp.size(); ++e) {
          while (k + 2 < zn.size() && zn[k + 1] < zp[e]) ++k;
          tf[e] = t[k] + (zp[e] - zn[k]) / (zn[k + 1] - zn[k]) * (t[k + 1] - t[k]);
        }
        planes_.AddFluidStress(tf);
      }
    }
    if (flowing && (step_ - flow_on) % series_every_ == 0) RecordSeries();
    if (averaging && (step_ - avg_on) % o_.sample_every == 0) SampleProfiles();
    if (averaging) {
      const long block = std::max(1L, avg_steps_ / kErrorBlocks);
      const long k = static_cast<long>(energy_marks_.size());
      const bool last = k == kErrorBlocks - 1;
      if ((!last && step_ - avg_on == (k + 1) * block) || (last && step_ == total_steps_)) {
        energy_marks_.push_back(energy_.Serialise());
      }
    }
    if (flowing && (step_ - flow_on) % snapshot_every_ == 0) TakeSnapshot();
    if (on_progress && step_ % progress_every == 0) on_progress(*this);
  }
  sys_->set_record_contacts(false);
  return core::Ok();
}

std::vector<EnergyBalance> TransportRun::EnergyBlocks() const {
  std::vector<EnergyBalance> blocks;
  EnergyBalance prev = energy_.Minus(energy_);  // empty, same bins
  for (const auto& m : energy_marks_) {
    EnergyBalance cur;
    SPLASH_CHECK(cur.Deserialise(m));
    blocks.push_back(cur.Minus(prev));
    prev = std::move(cur);
  }
  return blocks;
}

TransportRun::Profiles TransportRun::AveragedProfiles() const {
  Profiles pr;
  const double vol = o_.length_x * kW * o_.profile_dz;
  for (size_t b = 0; b < acc_mass_.size(); ++b) {
    pr.z.push_back((b + 0.5) * o_.profile_dz);
    pr.density.push_back(profile_samples_ ? acc_mass_[b] / (profile_samples_ * vol) : NAN);
    pr.velocity_x.push_back(acc_mass_[b] > 0 ? acc_mvx_[b] / acc_mass_[b] : NAN);
  }
  for (size_t k = 0; k < column_.num_cells(); ++k) {
    pr.fluid_z.push_back(0.5 * (column_.z()[k] + column_.z()[k + 1]));
    pr.solid_fraction.push_back(fluid_samples_ ? acc_phi_[k] / fluid_samples_ : NAN);
  }
  pr.fluid_node_z = column_.z();
  for (size_t k = 0; k < acc_u_.size(); ++k) {
    pr.fluid_u.push_back(fluid_samples_ ? acc_u_[k] / fluid_samples_ : NAN);
  }
  return pr;
}

core::Result<TransportSummary> TransportRun::Summarise() const {
  TransportSummary s;
  s.theta = o_.theta;
  s.theta_t = o_.theta_t;
  s.s = o_.s;
  s.Re = o_.Re;
  long mobile = 0;
  for (const Particle& q : sys_->particles()) mobile += q.fixed ? 0 : 1;
  s.particles = mobile;
  s.steps = step_;
  s.dt = sys_->dt();
  s.time = sys_->time();
  if (profile_samples_ < 2) {
    return core::Fail(core::ErrorCode::kRuntime,
                      "the run has no averaging window yet (step {} of {})", step_, total_steps_);
  }
  const Profiles pr = AveragedProfiles();
  auto bed = FindBedSurface(pr.fluid_z, pr.solid_fraction, z_glue_top());
  if (!bed) return tl::unexpected(bed.error());
  s.z0 = bed->z0;
  s.phi_b = bed->phi_b;
  // Observables over the second half of the run (model.md 5.2: the trend test), means and block
  // errors over the whole averaging window.
  const double t_avg0 = (settle_steps_ + spin_steps_) * sys_->dt();
  const double t_half = 0.5 * (settle_steps_ * sys_->dt() + sys_->time());
  std::vector<double> ta, qa, ma, mma, th, qh, mh;
  for (size_t k = 0; k < series_.time.size(); ++k) {
    if (series_.time[k] >= t_avg0) {
      ta.push_back(series_.time[k]);
      qa.push_back(series_.Q[k]);
      ma.push_back(series_.M[k]);
      mma.push_back(series_.M_moving[k]);
    }
    if (series_.time[k] >= t_half) {
      th.push_back(series_.time[k]);
      qh.push_back(series_.Q[k]);
      mh.push_back(series_.M[k]);
    }
  }
  const TrendTest qa_t = TestTrend(ta, qa), ma_t = TestTrend(ta, ma);
  s.Q = qa_t.mean;
  s.Q_se = qa_t.mean_se;
  s.M = ma_t.mean;
  s.M_se = ma_t.mean_se;
  const TrendTest mm_t = TestTrend(ta, mma);
  s.M_moving = mm_t.mean;
  s.M_moving_se = mm_t.mean_se;
  double m_mean = 0;  // the mobile grains' mean mass
  {
    long n = 0;
    for (size_t i = 0; i < sys_->particles().size(); ++i) {
      if (!sys_->particles()[i].fixed) m_mean += sys_->mass(i), ++n;
    }
    m_mean = n > 0 ? m_mean / static_cast<double>(n) : 1.0;
  }
  s.n_fly = s.M_moving * o_.length_x / m_mean;
  s.Q_trend = TestTrend(th, qh);
  {
    const double interval = static_cast<double>(series_every_) * sys_->dt();
    const SeriesFluctuation f = MeasureFluctuation(
        qa, static_cast<int>(std::max(1L, std::lround(kOscillationLag / interval))));
    s.Q_sd = f.sd;
    s.Q_acf_min = f.acf_min;
    s.Q_acf_min_lag = f.acf_min_lag * interval;
  }
  s.M_trend = TestTrend(th, mh);
  // Transport-layer height: mass-weighted mean height of the grains above the bed.
  double mz = 0, mm = 0;
  for (size_t b = 0; b < pr.z.size(); ++b) {
    if (pr.z[b] > s.z0 && std::isfinite(pr.density[b])) {
      mz += pr.density[b] * (pr.z[b] - s.z0);
      mm += pr.density[b];
    }
  }
  s.transport_height = mm > 0 ? mz / mm : NAN;
  const double excess = s.theta - s.theta_t;
  if (s.theta_t > 0) {
    const double kappa = 0.4, mu = 0.63, cm = 1.7;
    s.M_reference = excess / mu;
    s.n_fly_expected = std::max(0.0, s.M_reference) * o_.length_x / m_mean;
    s.Q_reference = 2 * std::sqrt(s.theta_t) / (kappa * mu) * excess * (1 + cm / mu * excess);
  }
  // Stress closure T3 at planes >= 1 d above the bed surface; T1 above the exclusion zone.
  const auto zp = planes_.heights();
  const auto pzx = planes_.P(0);
  const auto ext = planes_.external(0);
  const auto tf = planes_.tau_f();
  std::vector<double> z3, tf3, tp3;
  const double tau = flow_.tau();
  const auto pzz = planes_.P(1);
  const auto extz = planes_.external(1);
  double pzz_peak = 0;
  for (double v : pzz) pzz_peak = std::max(pzz_peak, std::fabs(v));
  for (size_t k = 0; k < zp.size(); ++k) {
    s.t1_max_error = std::max(s.t1_max_error, std::fabs(pzx[k] + ext[k]) / tau);
    if (pzz_peak > 0) {
      s.t2_max_error = std::max(s.t2_max_error, std::fabs(pzz[k] + extz[k]) / pzz_peak);
    }
    if (zp[k] >= s.z0 + 1) {
      z3.push_back(zp[k]);
      tf3.push_back(tf[k]);
      tp3.push_back(-pzx[k]);
    }
  }
  s.closure = TestStressClosure(z3, tf3, tp3, tau);
  const double g = flow_.g_reduced();
  s.gamma_window_mass =
      energy_.WindowGamma(s.z0 + core::kGammaWindowLo, s.z0 + core::kGammaWindowHi, g, true);
  s.gamma_window_number =
      energy_.WindowGamma(s.z0 + core::kGammaWindowLo, s.z0 + core::kGammaWindowHi, g, false);
  s.p_coll_above_minus4 = energy_.CollisionalFraction(std::max(s.z0 - 4, exclusion_top()), g);
  s.p_coll_all = energy_.CollisionalFraction(exclusion_top(), g);
  const auto eb = energy_.Compute(g, exclusion_top());
  s.e1_residual = eb.e1_residual;
  s.e2_residual = eb.e2_residual;
  s.e2c_residual = eb.e2c_residual;
  {
    // T_xx/T_zz near the bed: ratio of the mass-weighted sums over 0 < z - z0 < 2 d.
    double sx = 0, sz = 0;
    for (size_t b = 0; b < eb.z.size(); ++b) {
      if (eb.z[b] <= s.z0 || eb.z[b] >= s.z0 + 2 || !std::isfinite(eb.T_xx[b])) continue;
      sx += eb.rho[b] * eb.T_xx[b];
      sz += eb.rho[b] * eb.T_zz[b];
    }
    s.anisotropy_near_bed = sz > 0 ? sx / sz : NAN;
  }
  {
    const auto blocks = EnergyBlocks();
    s.energy_blocks = static_cast<int>(blocks.size());
    auto se = [](const std::vector<double>& v) { return StandardErrorOfMean(v); };
    std::vector<double> gm, gn, pc4, pca;
    std::vector<EnergyBalance::Profiles> bp;
    for (const EnergyBalance& b : blocks) {
      gm.push_back(
          b.WindowGamma(s.z0 + core::kGammaWindowLo, s.z0 + core::kGammaWindowHi, g, true));
      gn.push_back(
          b.WindowGamma(s.z0 + core::kGammaWindowLo, s.z0 + core::kGammaWindowHi, g, false));
      pc4.push_back(b.CollisionalFraction(std::max(s.z0 - 4, exclusion_top()), g));
      pca.push_back(b.CollisionalFraction(exclusion_top(), g));
      bp.push_back(b.Compute(g, exclusion_top()));
    }
    s.gamma_window_mass_se = se(gm);
    s.gamma_window_number_se = se(gn);
    s.p_coll_above_minus4_se = se(pc4);
    s.p_coll_all_se = se(pca);
    // Closures beyond 3 block SEs of the residual at each height.
    // which: 1 = E1 (zzz), 2 = E2 (xx, paper's pairing), 3 = E2[c] (xx, the c pairing).
    auto residual = [](const EnergyBalance::Profiles& p, size_t b, int which) {
      if (which == 1) return p.q_t_zzz[b] + p.q_c_zzz[b] - p.e1_rhs[b];
      if (which == 2) return p.q_t_zxx[b] + p.q_c_zxx[b] - p.e2_rhs[b];
      return p.q_t_zxx[b] + p.q_c_zxx_centre[b] - p.e2c_rhs[b];
    };
    auto flux = [](const EnergyBalance::Profiles& p, size_t b, int which) {
      if (which == 1) return p.q_t_zzz[b] + p.q_c_zzz[b];
      if (which == 2) return p.q_t_zxx[b] + p.q_c_zxx[b];
      return p.q_t_zxx[b] + p.q_c_zxx_centre[b];
    };
    auto excess = [&](int which) {
      double peak = 0, worst = 0;
      for (size_t b = 0; b < eb.z.size(); ++b) {
        if (eb.z[b] < exclusion_top()) continue;
        peak = std::max(peak, std::fabs(flux(eb, b, which)));
        std::vector<double> d;
        for (const auto& p : bp) d.push_back(residual(p, b, which));
        const double sd = se(d);
        worst =
            std::max(worst, std::fabs(residual(eb, b, which)) - 3 * (std::isfinite(sd) ? sd : 0.0));
      }
      return peak > 0 ? worst / peak : NAN;
    };
    s.e1_excess = excess(1);
    s.e2_excess = excess(2);
    s.e2c_excess = excess(3);
    s.energy_closed = s.e1_excess <= 0.05 && s.e2_excess <= 0.05 && s.e2c_excess <= 0.05;
  }
  s.steady = s.Q_trend.no_trend && s.M_trend.no_trend && s.closure.closed;
  // Sustained: at least 5 % of the reference flux (model.md 7.3), or (far above threshold, where
  // the reference's quadratic term overshoots and the bed fluidises) a flux 5 se above zero that
  // is not falling. A run whose transport died out fails both.
  const bool above_reference = s.Q_reference > 0 && s.Q > 0.05 * s.Q_reference;
  const bool not_falling = s.Q_trend.no_trend || s.Q_trend.slope > 0;
  s.sustained = above_reference || (s.Q > 5 * s.Q_se && not_falling);
  if (!s.sustained) {
    s.health.push_back("transport not sustained");
    if (s.theta_t > 0 && s.theta > s.theta_t && s.n_fly_expected < kMinFlying) {
      // model.md 5.4 revision 2: a handful of grains dies out by fluctuation.
      s.health.push_back(fmt::format(
          "the transport-load law expects {:.3g} grains in flight on this box (N_fly < {:g}): "
          "here a dying run says nothing about the threshold; L_x >= {:.0f} d would hold {:g}",
          s.n_fly_expected, kMinFlying, LengthXForFlying(o_.length_x, s.n_fly_expected, kMinFlying),
          kMinFlying));
    }
  } else if (!above_reference && s.Q_reference > 0) {
    s.health.push_back(fmt::format(
        "Q is only {:.1f} % of the reference flux (model.md 7.3) though transport is sustained: "
        "far above threshold (Theta/Theta_t = {:.3g}) the bed fluidises and the model's "
        "reference no longer holds",
        100 * s.Q / s.Q_reference, s.theta_t > 0 ? s.theta / s.theta_t : NAN));
  }
  if (!s.Q_trend.no_trend) s.health.push_back("Q has a trend (not steady)");
  if (s.Q_acf_min < kOscillationAcf) {
    s.health.push_back(fmt::format(
        "Q oscillates: autocorrelation {:.2f} at a lag of {:g} d/U (a whole-bed shear oscillation? "
        "spring-only tangential contacts give one, model.md 2.4)",
        s.Q_acf_min, s.Q_acf_min_lag));
  }
  if (!s.M_trend.no_trend) s.health.push_back("M has a trend (not steady)");
  if (!s.closure.closed) {
    s.health.push_back(fmt::format("T3 stress closure off by {:.1f} % (> 2 %)",
                                   100 * s.closure.max_relative_error));
  }
  if (!(s.t1_max_error <= 0.02)) {
    s.health.push_back(
        fmt::format("T1 method of planes off by {:.1f} % (> 2 %)", 100 * s.t1_max_error));
  }
  if (!(s.t2_max_error <= 0.02)) {
    s.health.push_back(
        fmt::format("T2 method of planes (zz) off by {:.1f} % (> 2 %)", 100 * s.t2_max_error));
  }
  if (!(s.e1_excess <= 0.05)) {
    s.health.push_back(fmt::format("E1 residual {:.1f} % beyond 3 se (> 5 % of the peak q_zzz)",
                                   100 * s.e1_excess));
  }
  if (!(s.e2_excess <= 0.05)) {
    s.health.push_back(fmt::format("E2 residual {:.1f} % beyond 3 se (> 5 % of the peak q_zxx)",
                                   100 * s.e2_excess));
  }
  if (!(s.e2c_excess <= 0.05)) {
    s.health.push_back(
        fmt::format("E2[c] residual {:.1f} % beyond 3 se (> 5 % of the peak q_zxx, c pairing)",
                    100 * s.e2c_excess));
  }
  return s;
}

// ---- checkpoints -------------------------------------------------------------------------

namespace {

void PutOptions(CheckpointWriter& w, const TransportOptions& o) {
  for (double v : {o.s,
                   o.Re,
                   o.theta,
                   o.theta_ratio,
                   o.theta_t,
                   o.length_x,
                   o.bed_depth,
                   o.fluid_height,
                   o.d_min,
                   o.d_max,
                   o.stiffness_multiplier,
                   o.mu,
                   o.dt,
                   o.settle_time,
                   o.spinup_time,
                   o.averaging_time,
                   o.drag_average_time,
                   o.seed_kick,
                   o.series_interval,
                   o.snapshot_interval,
                   o.checkpoint_interval,
                   o.profile_dz,
                   o.profile_height,
                   o.plane_dz,
                   o.nu_t_ratio,
                   o.restitution}) {
    w.Put(v);
  }
  w.Put(o.tangential);
  w.Put(o.fluid_solver);
  w.Put(o.drag_law);
  for (int64_t v : {static_cast<int64_t>(o.fluid_every), static_cast<int64_t>(o.sample_every),
                    static_cast<int64_t>(o.seed), static_cast<int64_t>(o.threads),
                    static_cast<int64_t>(o.contact_every)}) {
    w.Put(v);
  }
}

core::Status GetOptions(CheckpointReader& r, TransportOptions& o) {
  for (double* v : {&o.s,
                    &o.Re,
                    &o.theta,
                    &o.theta_ratio,
                    &o.theta_t,
                    &o.length_x,
                    &o.bed_depth,
                    &o.fluid_height,
                    &o.d_min,
                    &o.d_max,
                    &o.stiffness_multiplier,
                    &o.mu,
                    &o.dt,
                    &o.settle_time,
                    &o.spinup_time,
                    &o.averaging_time,
                    &o.drag_average_time,
                    &o.seed_kick,
                    &o.series_interval,
                    &o.snapshot_interval,
                    &o.checkpoint_interval,
                    &o.profile_dz,
                    &o.profile_height,
                    &o.plane_dz,
                    &o.nu_t_ratio,
                    &o.restitution}) {
    auto x = r.GetDouble("options");
    if (!x) return tl::unexpected(x.error());
    *v = *x;
  }
  auto t = r.GetString("options.tangential");
  if (!t) return tl::unexpected(t.error());
  o.tangential = *t;
  auto fsolver = r.GetString("options.fluid_solver");
  if (!fsolver) return tl::unexpected(fsolver.error());
  o.fluid_solver = *fsolver;
  auto dlaw = r.GetString("options.drag_law");
  if (!dlaw) return tl::unexpected(dlaw.error());
  o.drag_law = *dlaw;
  int64_t iv[5];
  for (int64_t& v : iv) {
    auto x = r.GetInt("options");
    if (!x) return tl::unexpected(x.error());
    v = *x;
  }
  o.fluid_every = static_cast<int>(iv[0]);
  o.sample_every = static_cast<int>(iv[1]);
  o.seed = static_cast<uint64_t>(iv[2]);
  o.threads = static_cast<int>(iv[3]);
  o.contact_every = static_cast<int>(iv[4]);
  return core::Ok();
}

}  // namespace

core::Status TransportRun::WriteCheckpoint(const std::filesystem::path& path) const {
  CheckpointWriter w;
  PutOptions(w, o_);
  const DemState st = sys_->SaveState();
  w.Put(static_cast<int64_t>(st.particles.size()));
  w.PutRaw(st.particles.data(), st.particles.size() * sizeof(Particle));
  w.PutRaw(st.force.data(), st.force.size() * sizeof(Vec2));
  w.PutRaw(st.drag.data(), st.drag.size() * sizeof(Vec2));
  w.Put(st.torque);
  w.Put(static_cast<int64_t>(st.springs.size()));
  w.PutRaw(st.springs.data(), st.springs.size() * sizeof(DemState::Spring));
  w.Put(st.dt);
  w.Put(st.time);
  w.Put(static_cast<int64_t>(st.step));
  w.Put(f_avg_);
  w.Put(beta_avg_);
  for (int64_t v : {static_cast<int64_t>(step_), static_cast<int64_t>(settle_steps_),
                    static_cast<int64_t>(spin_steps_), static_cast<int64_t>(avg_steps_),
                    static_cast<int64_t>(profile_samples_), static_cast<int64_t>(fluid_samples_)}) {
    w.Put(v);
  }
  w.Put(last_bed_);
  w.Put(series_.step);
  for (const auto* v : {&series_.time, &series_.Q, &series_.M, &series_.M_moving,
                        &series_.kinetic_energy, &series_.tau_f_bed, &series_.bed_height}) {
    w.Put(*v);
  }
  w.Put(static_cast<int64_t>(snapshots_.size()));
  for (const Snapshot& s : snapshots_) {
    w.Put(s.step);
    w.Put(s.time);
    for (const auto* v : {&s.x, &s.z, &s.vx, &s.vz, &s.omega}) w.Put(*v);
  }
  for (const auto* v : {&samples_.particle, &samples_.frame, &samples_.t, &samples_.x, &samples_.z,
                        &samples_.vx, &samples_.vz, &samples_.mass}) {
    w.Put(*v);
  }
  w.Put(last_in_band_);
  w.Put(passage_);
  w.Put(passages_);
  w.Put(planes_.Serialise());
  w.Put(energy_.Serialise());
  w.Put(static_cast<int64_t>(energy_marks_.size()));
  for (const auto& m : energy_marks_) w.Put(m);
  for (const auto* v : {&acc_mass_, &acc_mvx_, &acc_phi_, &acc_u_}) w.Put(*v);
  w.Put(column_.u());
  w.Put(column_.mixing_length());
  w.Put(column_.tau_f());
  return w.WriteFile(path);
}

core::Result<TransportRun> TransportRun::LoadCheckpoint(const std::filesystem::path& path) {
  auto r = CheckpointReader::Open(path);
  if (!r) return tl::unexpected(r.error());
  TransportOptions o;
  SPLASH_RETURN_IF_ERROR(GetOptions(*r, o));
  auto fail = [&](const std::string& why) {
    return core::Fail(core::ErrorCode::kData, "{}: corrupted checkpoint ({}); not loaded",
                      path.string(), why);
  };
  // Rebuild the run from its options (deterministic), then overwrite the evolving state.
  auto run = Create(o);
  if (!run) return fail("its options are invalid: " + run.error().message);
  DemState st;
  auto n = r->GetInt("particles");
  if (!n) return tl::unexpected(n.error());
  if (*n <= 0 || *n > 100000000) return fail("particle count");
  st.particles.resize(*n);
  st.force.resize(*n);
  st.drag.resize(*n);
  SPLASH_RETURN_IF_ERROR(r->GetRaw(st.particles.data(), *n * sizeof(Particle), "particles"));
  SPLASH_RETURN_IF_ERROR(r->GetRaw(st.force.data(), *n * sizeof(Vec2), "forces"));
  SPLASH_RETURN_IF_ERROR(r->GetRaw(st.drag.data(), *n * sizeof(Vec2), "drag"));
  auto torque = r->GetDoubles("torque");
  if (!torque) return tl::unexpected(torque.error());
  st.torque = std::move(*torque);
  auto ns = r->GetInt("springs");
  if (!ns) return tl::unexpected(ns.error());
  if (*ns < 0 || *ns > 100000000) return fail("spring count");
  st.springs.resize(*ns);
  SPLASH_RETURN_IF_ERROR(r->GetRaw(st.springs.data(), *ns * sizeof(DemState::Spring), "springs"));
  auto dt = r->GetDouble("dt");
  auto time = r->GetDouble("time");
  auto step = r->GetInt("step");
  if (!dt || !time || !step) return fail("time fields");
  st.dt = *dt;
  st.time = *time;
  st.step = *step;
  auto sys = DemSystem::Restore(std::move(st), run->sys_->options());
  if (!sys) return fail(sys.error().message);
  run->sys_ = std::make_unique<DemSystem>(std::move(*sys));
  auto f = r->GetDoubles("fluid drag");
  if (!f) return tl::unexpected(f.error());
  if (f->size() != run->f_avg_.size()) return fail("fluid grid size");
  run->f_avg_ = std::move(*f);
  auto fb = r->GetDoubles("fluid drag coefficients");
  if (!fb || fb->size() != run->f_avg_.size()) return fail("fluid drag coefficients");
  run->beta_avg_ = std::move(*fb);
  long* counters[] = {&run->step_,      &run->settle_steps_,    &run->spin_steps_,
                      &run->avg_steps_, &run->profile_samples_, &run->fluid_samples_};
  for (long* c : counters) {
    auto v = r->GetInt("counters");
    if (!v) return tl::unexpected(v.error());
    *c = static_cast<long>(*v);
  }
  run->total_steps_ = run->settle_steps_ + run->spin_steps_ + run->avg_steps_;
  auto lb = r->GetDouble("bed height");
  if (!lb) return tl::unexpected(lb.error());
  run->last_bed_ = *lb;
  auto ss = r->GetInts("series.step");
  if (!ss) return tl::unexpected(ss.error());
  run->series_.step = std::move(*ss);
  for (auto* v :
       {&run->series_.time, &run->series_.Q, &run->series_.M, &run->series_.M_moving,
        &run->series_.kinetic_energy, &run->series_.tau_f_bed, &run->series_.bed_height}) {
    auto x = r->GetDoubles("series");
    if (!x) return tl::unexpected(x.error());
    *v = std::move(*x);
  }
  auto nsnap = r->GetInt("snapshots");
  if (!nsnap) return tl::unexpected(nsnap.error());
  if (*nsnap < 0 || *nsnap > 1000000) return fail("snapshot count");
  run->snapshots_.resize(*nsnap);
  for (Snapshot& s : run->snapshots_) {
    auto a = r->GetInt("snapshot.step");
    auto b = r->GetDouble("snapshot.time");
    if (!a || !b) return fail("snapshot header");
    s.step = *a;
    s.time = *b;
    for (auto* v : {&s.x, &s.z, &s.vx, &s.vz, &s.omega}) {
      auto x = r->GetDoubles("snapshot");
      if (!x) return tl::unexpected(x.error());
      *v = std::move(*x);
    }
  }
  for (auto* v : {&run->samples_.particle, &run->samples_.frame, &run->samples_.t, &run->samples_.x,
                  &run->samples_.z, &run->samples_.vx, &run->samples_.vz, &run->samples_.mass}) {
    auto x = r->GetDoubles("samples");
    if (!x) return tl::unexpected(x.error());
    *v = std::move(*x);
  }
  auto lib = r->GetDoubles("samples.last_in_band");
  auto pas = r->GetDoubles("samples.passage");
  auto npas = r->GetDouble("samples.passages");
  if (!lib || !pas || !npas) return fail("sample passages");
  run->last_in_band_ = std::move(*lib);
  run->passage_ = std::move(*pas);
  run->passages_ = *npas;
  auto pl = r->GetDoubles("planes");
  if (!pl) return tl::unexpected(pl.error());
  if (!run->planes_.Deserialise(*pl)) return fail("plane accumulators");
  auto en = r->GetDoubles("energy balance");
  if (!en) return tl::unexpected(en.error());
  if (!run->energy_.Deserialise(*en)) return fail("energy-balance accumulators");
  run->o_.balance_refine = run->energy_.refine();  // not in the option list: older checkpoints
  auto nmarks = r->GetInt("energy blocks");
  if (!nmarks || *nmarks < 0 || *nmarks > kErrorBlocks) return fail("energy blocks");
  for (int64_t k = 0; k < *nmarks; ++k) {
    auto m = r->GetDoubles("energy block");
    if (!m) return tl::unexpected(m.error());
    EnergyBalance probe;
    if (!probe.Deserialise(*m)) return fail("energy block");
    run->energy_marks_.push_back(std::move(*m));
  }
  for (auto* v : {&run->acc_mass_, &run->acc_mvx_, &run->acc_phi_, &run->acc_u_}) {
    auto x = r->GetDoubles("profiles");
    if (!x) return tl::unexpected(x.error());
    if (x->size() != v->size()) return fail("profile sizes");
    *v = std::move(*x);
  }
  auto fu = r->GetDoubles("fluid.u");
  auto fl = r->GetDoubles("fluid.l");
  auto ft = r->GetDoubles("fluid.tau_f");
  if (!fu || !fl || !ft) return fail("fluid profile");
  if (!run->column_.SetState(std::move(*fu), std::move(*fl), std::move(*ft))) {
    return fail("fluid profile size");
  }
  if (!r->at_end()) return fail("trailing bytes");
  return run;
}

}  // namespace splash::sim
