// TransportRun's checkpoints (sim/checkpoint.h framing): the resolved options as TOML, then the
// run's parts, each written and read back by one pair of functions below.
#include <array>

#include "sim/checkpoint.h"
#include "sim/transport_run.h"

namespace splash::sim {

struct TransportRunParts {
  using Save = void (*)(const TransportRun&, CheckpointWriter&);
  using Restore = core::Status (*)(TransportRun&, CheckpointReader&);
  struct Part {
    const char* name;
    Save save;
    Restore restore;
  };

  // The integrator: the DEM's complete state (DemState), restored with the run's DEM options.
  static void SaveIntegrator(const TransportRun& run, CheckpointWriter& w) {
    const DemState st = run.sys_->SaveState();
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
  }
  static core::Status RestoreIntegrator(TransportRun& run, CheckpointReader& r) {
    DemState st;
    int64_t n = 0, ns = 0;
    SPLASH_RETURN_IF_ERROR(r.Read("particles", &n));
    if (n <= 0 || n > 100000000) return tl::unexpected(r.Corrupt("particle count"));
    st.particles.resize(n);
    st.force.resize(n);
    st.drag.resize(n);
    SPLASH_RETURN_IF_ERROR(r.GetRaw(st.particles.data(), n * sizeof(Particle), "particles"));
    SPLASH_RETURN_IF_ERROR(r.GetRaw(st.force.data(), n * sizeof(Vec2), "forces"));
    SPLASH_RETURN_IF_ERROR(r.GetRaw(st.drag.data(), n * sizeof(Vec2), "drag"));
    SPLASH_RETURN_IF_ERROR(r.Read("torque", &st.torque));
    SPLASH_RETURN_IF_ERROR(r.Read("springs", &ns));
    if (ns < 0 || ns > 100000000) return tl::unexpected(r.Corrupt("spring count"));
    st.springs.resize(ns);
    SPLASH_RETURN_IF_ERROR(r.GetRaw(st.springs.data(), ns * sizeof(DemState::Spring), "springs"));
    SPLASH_RETURN_IF_ERROR(r.Read("dt", &st.dt));
    SPLASH_RETURN_IF_ERROR(r.Read("time", &st.time));
    SPLASH_RETURN_IF_ERROR(r.Read("step", &st.step));
    auto sys = DemSystem::Restore(std::move(st), run.sys_->options());
    if (!sys) return tl::unexpected(r.Corrupt(sys.error().message));
    run.sys_ = std::make_unique<DemSystem>(std::move(*sys));
    return core::Ok();
  }

  // The fluid-coupling updater: the averaged drag and its coefficients, and the fluid column.
  static void SaveFluid(const TransportRun& run, CheckpointWriter& w) {
    w.Put(run.f_avg_);
    w.Put(run.beta_avg_);
    w.Put(run.column_.u());
    w.Put(run.column_.mixing_length());
    w.Put(run.column_.tau_f());
  }
  static core::Status RestoreFluid(TransportRun& run, CheckpointReader& r) {
    std::vector<double> f, beta, u, l, tau_f;
    SPLASH_RETURN_IF_ERROR(r.Read("fluid drag", &f));
    SPLASH_RETURN_IF_ERROR(r.Read("fluid drag coefficients", &beta));
    if (f.size() != run.f_avg_.size()) return tl::unexpected(r.Corrupt("fluid grid size"));
    if (beta.size() != f.size()) return tl::unexpected(r.Corrupt("fluid drag coefficients"));
    run.f_avg_ = std::move(f);
    run.beta_avg_ = std::move(beta);
    SPLASH_RETURN_IF_ERROR(r.Read("fluid.u", &u));
    SPLASH_RETURN_IF_ERROR(r.Read("fluid.l", &l));
    SPLASH_RETURN_IF_ERROR(r.Read("fluid.tau_f", &tau_f));
    if (!run.column_.SetState(std::move(u), std::move(l), std::move(tau_f))) {
      return tl::unexpected(r.Corrupt("fluid profile size"));
    }
    return core::Ok();
  }

  // The run's clock: the step and the phase lengths (ContinueAt changes them).
  static void SaveClock(const TransportRun& run, CheckpointWriter& w) {
    for (long v : {run.step_, run.settle_steps_, run.spin_steps_, run.avg_steps_}) w.Put(v);
  }
  static core::Status RestoreClock(TransportRun& run, CheckpointReader& r) {
    for (long* v : {&run.step_, &run.settle_steps_, &run.spin_steps_, &run.avg_steps_}) {
      SPLASH_RETURN_IF_ERROR(r.Read("clock", v));
    }
    run.total_steps_ = run.settle_steps_ + run.spin_steps_ + run.avg_steps_;
    return core::Ok();
  }

  // The series analyzer, with the bed height of its last record (the seeding and the samples'
  // band use it too).
  static void SaveSeries(const TransportRun& run, CheckpointWriter& w) {
    const TransportRun::Series& s = run.series_;
    w.Put(run.last_bed_);
    w.Put(s.step);
    for (const auto* v :
         {&s.time, &s.Q, &s.M, &s.M_moving, &s.kinetic_energy, &s.tau_f_bed, &s.bed_height}) {
      w.Put(*v);
    }
  }
  static core::Status RestoreSeries(TransportRun& run, CheckpointReader& r) {
    TransportRun::Series& s = run.series_;
    SPLASH_RETURN_IF_ERROR(r.Read("bed height", &run.last_bed_));
    SPLASH_RETURN_IF_ERROR(r.Read("series.step", &s.step));
    for (auto* v :
         {&s.time, &s.Q, &s.M, &s.M_moving, &s.kinetic_energy, &s.tau_f_bed, &s.bed_height}) {
      SPLASH_RETURN_IF_ERROR(r.Read("series", v));
    }
    return core::Ok();
  }

  // The snapshot analyzer.
  static void SaveSnapshots(const TransportRun& run, CheckpointWriter& w) {
    w.Put(static_cast<int64_t>(run.snapshots_.size()));
    for (const TransportRun::Snapshot& s : run.snapshots_) {
      w.Put(s.step);
      w.Put(s.time);
      for (const auto* v : {&s.x, &s.z, &s.vx, &s.vz, &s.omega}) w.Put(*v);
    }
  }
  static core::Status RestoreSnapshots(TransportRun& run, CheckpointReader& r) {
    int64_t n = 0;
    SPLASH_RETURN_IF_ERROR(r.Read("snapshots", &n));
    if (n < 0 || n > 1000000) return tl::unexpected(r.Corrupt("snapshot count"));
    run.snapshots_.resize(n);
    for (TransportRun::Snapshot& s : run.snapshots_) {
      SPLASH_RETURN_IF_ERROR(r.Read("snapshot.step", &s.step));
      SPLASH_RETURN_IF_ERROR(r.Read("snapshot.time", &s.time));
      for (auto* v : {&s.x, &s.z, &s.vx, &s.vz, &s.omega}) {
        SPLASH_RETURN_IF_ERROR(r.Read("snapshot", v));
      }
    }
    return core::Ok();
  }

  // The profile analyzer: its sample counts and accumulators (sizes fixed by the options).
  static void SaveProfiles(const TransportRun& run, CheckpointWriter& w) {
    w.Put(static_cast<int64_t>(run.profile_samples_));
    w.Put(static_cast<int64_t>(run.fluid_samples_));
    for (const auto* v : {&run.acc_mass_, &run.acc_mvx_, &run.acc_phi_, &run.acc_u_}) w.Put(*v);
  }
  static core::Status RestoreProfiles(TransportRun& run, CheckpointReader& r) {
    SPLASH_RETURN_IF_ERROR(r.Read("profile samples", &run.profile_samples_));
    SPLASH_RETURN_IF_ERROR(r.Read("fluid samples", &run.fluid_samples_));
    for (auto* v : {&run.acc_mass_, &run.acc_mvx_, &run.acc_phi_, &run.acc_u_}) {
      std::vector<double> x;
      SPLASH_RETURN_IF_ERROR(r.Read("profiles", &x));
      if (x.size() != v->size()) return tl::unexpected(r.Corrupt("profile sizes"));
      *v = std::move(x);
    }
    return core::Ok();
  }

  // The particle samples for gamma and their passage ids.
  static void SaveSamples(const TransportRun& run, CheckpointWriter& w) {
    const TransportRun::Samples& s = run.samples_;
    for (const auto* v : {&s.particle, &s.frame, &s.t, &s.x, &s.z, &s.vx, &s.vz, &s.mass}) {
      w.Put(*v);
    }
    w.Put(run.last_in_band_);
    w.Put(run.passage_);
    w.Put(run.passages_);
  }
  static core::Status RestoreSamples(TransportRun& run, CheckpointReader& r) {
    TransportRun::Samples& s = run.samples_;
    for (auto* v : {&s.particle, &s.frame, &s.t, &s.x, &s.z, &s.vx, &s.vz, &s.mass}) {
      SPLASH_RETURN_IF_ERROR(r.Read("samples", v));
    }
    SPLASH_RETURN_IF_ERROR(r.Read("samples.last_in_band", &run.last_in_band_));
    SPLASH_RETURN_IF_ERROR(r.Read("samples.passage", &run.passage_));
    SPLASH_RETURN_IF_ERROR(r.Read("samples.passages", &run.passages_));
    return core::Ok();
  }

  // The PlaneStress analyzer.
  static void SavePlanes(const TransportRun& run, CheckpointWriter& w) {
    w.Put(run.planes_.Serialise());
  }
  static core::Status RestorePlanes(TransportRun& run, CheckpointReader& r) {
    std::vector<double> v;
    SPLASH_RETURN_IF_ERROR(r.Read("planes", &v));
    if (!run.planes_.Deserialise(v)) return tl::unexpected(r.Corrupt("plane accumulators"));
    return core::Ok();
  }

  // The EnergyBalance analyzer and its marks at the error blocks' ends.
  static void SaveEnergy(const TransportRun& run, CheckpointWriter& w) {
    w.Put(run.energy_.Serialise());
    w.Put(static_cast<int64_t>(run.energy_marks_.size()));
    for (const auto& m : run.energy_marks_) w.Put(m);
  }
  static core::Status RestoreEnergy(TransportRun& run, CheckpointReader& r) {
    std::vector<double> v;
    SPLASH_RETURN_IF_ERROR(r.Read("energy balance", &v));
    if (!run.energy_.Deserialise(v)) {
      return tl::unexpected(r.Corrupt("energy-balance accumulators"));
    }
    run.o_.balance_refine = run.energy_.refine();
    int64_t n = 0;
    SPLASH_RETURN_IF_ERROR(r.Read("energy blocks", &n));
    if (n < 0 || n > TransportRun::kErrorBlocks) return tl::unexpected(r.Corrupt("energy blocks"));
    run.energy_marks_.clear();
    for (int64_t k = 0; k < n; ++k) {
      std::vector<double> m;
      SPLASH_RETURN_IF_ERROR(r.Read("energy block", &m));
      EnergyBalance probe;
      if (!probe.Deserialise(m)) return tl::unexpected(r.Corrupt("energy block"));
      run.energy_marks_.push_back(std::move(m));
    }
    return core::Ok();
  }

  static constexpr std::array<Part, 9> kParts = {{
      {"integrator", &SaveIntegrator, &RestoreIntegrator},
      {"fluid coupling", &SaveFluid, &RestoreFluid},
      {"clock", &SaveClock, &RestoreClock},
      {"series", &SaveSeries, &RestoreSeries},
      {"snapshots", &SaveSnapshots, &RestoreSnapshots},
      {"profiles", &SaveProfiles, &RestoreProfiles},
      {"samples", &SaveSamples, &RestoreSamples},
      {"planes", &SavePlanes, &RestorePlanes},
      {"energy balance", &SaveEnergy, &RestoreEnergy},
  }};
};

core::Status TransportRun::WriteCheckpoint(const std::filesystem::path& path) const {
  CheckpointWriter w;
  w.Put(o_.CheckpointToml());
  for (const TransportRunParts::Part& part : TransportRunParts::kParts) part.save(*this, w);
  return w.WriteFile(path);
}

core::Result<TransportRun> TransportRun::LoadCheckpoint(const std::filesystem::path& path) {
  auto r = CheckpointReader::Open(path);
  if (!r) return tl::unexpected(r.error());
  std::string toml;
  SPLASH_RETURN_IF_ERROR(r->Read("options", &toml));
  auto o = TransportOptions::FromCheckpointToml(toml, "options");
  if (!o) return tl::unexpected(r->Corrupt(o.error().message));
  // Rebuild the run from its options (deterministic), then overwrite the evolving state.
  auto run = Create(*o);
  if (!run) return tl::unexpected(r->Corrupt("its options are invalid: " + run.error().message));
  for (const TransportRunParts::Part& part : TransportRunParts::kParts) {
    SPLASH_RETURN_IF_ERROR(part.restore(*run, *r));
  }
  if (!r->at_end()) return tl::unexpected(r->Corrupt("trailing bytes"));
  return run;
}

}  // namespace splash::sim
