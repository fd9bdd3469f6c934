#include "sim/transport_run.h"

#include <omp.h>

#include "core/check.h"
#include "core/memory.h"

#include <gsl/gsl_rng.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "sim/bed_surface.h"
#include "sim/fluid_coupling.h"

namespace splash::sim {
namespace {

constexpr double kW = 1.0;  // out-of-plane thickness W = d (Ambiguity A6)

}  // namespace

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

}  // namespace splash::sim
