#include "sim/run_case.h"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>

#include "core/atomic_file.h"
#include "sim/dem_figures.h"
#include "sim/dem_output.h"

namespace splash::sim {
namespace {

namespace fs = std::filesystem;

core::Result<CaseOutcome> Drive(TransportRun& run, const CaseOptions& co,
                                const std::string& config_toml) {
  const fs::path& dir = co.dir;
  const std::string name = co.log_name.empty() ? "dem" : co.log_name;
  core::Provenance prov = core::Provenance::Current(co.command_line, config_toml);
  prov.seeds["placement"] = run.options().seed;
  const long chunk =
      std::max(1L, std::lround(run.options().checkpoint_interval / run.system().dt()));
  const auto t0 = std::chrono::steady_clock::now();
  const long step0 = run.step(), rebuilds0 = run.system().neighbour_rebuilds();
  auto progress = [&](const TransportRun& r) {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const double rate = (r.step() - step0) / std::max(el, 1e-9);
    const double eta = (r.total_steps() - r.step()) / std::max(rate, 1e-9);
    const auto& s = r.series();
    spdlog::info("{}: {:5.1f} % ({}) t = {:.4g}  Q = {:.4g}  M = {:.4g}  ETA {:.0f} s", name,
                 100.0 * r.step() / r.total_steps(), r.phase(), r.system().time(),
                 s.Q.empty() ? 0.0 : s.Q.back(), s.M.empty() ? 0.0 : s.M.back(), eta);
  };
  long budget = co.max_steps > 0 ? co.max_steps : run.total_steps();
  while (!run.done() && budget > 0) {
    const long n = std::min(chunk - run.step() % chunk, budget);
    const long from = run.step();  // where the last checkpoint (if any) was written
    auto st = run.Advance(n, progress);
    if (!st) {
      if (fs::exists(CheckpointPath(dir))) {
        spdlog::error("{}: stopped; the last checkpoint in {} stays readable (step {})", name,
                      CheckpointPath(dir).string(), from);
      } else {
        spdlog::error("{}: stopped before the first checkpoint: {} holds no resumable state", name,
                      dir.string());
      }
      return tl::unexpected(st.error());
    }
    budget -= n;
    SPLASH_RETURN_IF_ERROR(run.WriteCheckpoint(CheckpointPath(dir)));
    SPLASH_RETURN_IF_ERROR(WriteH5md(dir / "dem.h5", run, std::nullopt, prov));
  }
  {
    const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const long steps = run.step() - step0;
    const long rebuilds = run.system().neighbour_rebuilds() - rebuilds0;
    spdlog::info(
        "{}: {} steps in {:.1f} s ({:.3g} ms per step); neighbour list rebuilt every {:.1f} "
        "steps",
        name, steps, el, 1e3 * el / std::max(steps, 1L),
        static_cast<double>(steps) / std::max(rebuilds, 1L));
  }
  CaseOutcome out;
  out.step = run.step();
  out.total_steps = run.total_steps();
  if (!run.done()) return out;
  auto summary = run.Summarise();
  if (!summary) return tl::unexpected(summary.error());
  for (const std::string& h : summary->health) spdlog::warn("{}: flagged: {}", name, h);
  SPLASH_RETURN_IF_ERROR(WriteH5md(dir / "dem.h5", run, *summary, prov));
  if (co.paraview) SPLASH_RETURN_IF_ERROR(WriteParaView(dir, run));
  if (co.figures && run.energy().kinetic_samples() > 0) {
    const TransportOptions& o = run.options();
    ProfileFigureOptions fo;
    fo.saltation = o.saltation();
    fo.title =
        fmt::format("{}, s = {:g}, Re = {:g}, #gH/#gH#dt#u = {:.3g}",
                    o.saltation() ? "saltation" : "bedload", o.s, o.Re, o.Theta() / o.ThetaT());
    const ProfileCurve curve = RunProfileCurve(run, *summary, "");
    std::error_code ec;
    std::filesystem::create_directories(dir / "figures", ec);
    SPLASH_RETURN_IF_ERROR(WriteProfileFigures(dir / "figures", std::span(&curve, 1), fo));
  }
  SPLASH_RETURN_IF_ERROR(WriteDemSamples(dir / "samples.h5", run, summary->z0, prov));
  // Last: summary.json marks the case finished.
  SPLASH_RETURN_IF_ERROR(WriteSummaryJson(SummaryPath(dir), *summary, prov));
  out.finished = true;
  out.summary = *summary;
  out.samples = run.samples().z.size();
  return out;
}

core::Status CheckSameRun(const TransportOptions& config, const TransportOptions& checkpoint,
                          const fs::path& dir) {
  auto differs = [](double a, double b) {
    return !(std::fabs(a - b) <= 1e-9 * std::max(std::fabs(a), std::fabs(b)));
  };
  auto fail = [&](const char* key, const std::string& a, const std::string& b) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: the checkpoint is not this folder's run: {} is {} in {} but {} in the "
                      "checkpoint (copied from another run?); not resumed",
                      CheckpointPath(dir).string(), key, a, (dir / "config.toml").string(), b);
  };
  if (config.seed != checkpoint.seed) {
    return fail("seed", std::to_string(config.seed), std::to_string(checkpoint.seed));
  }
  const std::pair<const char*, std::string TransportOptions::*> words[] = {
      {"contact.tangential", &TransportOptions::tangential},
      {"fluid.solver", &TransportOptions::fluid_solver},
      {"drag.law", &TransportOptions::drag_law}};
  for (const auto& [key, field] : words) {
    if (config.*field != checkpoint.*field) return fail(key, config.*field, checkpoint.*field);
  }
  const std::pair<const char*, double TransportOptions::*> fields[] = {
      {"flow.s", &TransportOptions::s},
      {"flow.Re", &TransportOptions::Re},
      {"flow.theta", &TransportOptions::theta},
      {"flow.theta_ratio", &TransportOptions::theta_ratio},
      {"flow.theta_t", &TransportOptions::theta_t},
      {"domain.length_x", &TransportOptions::length_x},
      {"domain.bed_depth", &TransportOptions::bed_depth},
      {"domain.fluid_height", &TransportOptions::fluid_height},
      {"contact.stiffness_multiplier", &TransportOptions::stiffness_multiplier},
      {"contact.mu", &TransportOptions::mu},
      {"contact.nu_t_ratio", &TransportOptions::nu_t_ratio},
      {"contact.restitution", &TransportOptions::restitution},
      {"time.dt", &TransportOptions::dt},
      {"time.spinup_time", &TransportOptions::spinup_time},
      {"time.averaging_time", &TransportOptions::averaging_time}};
  for (const auto& [key, field] : fields) {
    if (differs(config.*field, checkpoint.*field)) {
      return fail(key, fmt::format("{}", config.*field), fmt::format("{}", checkpoint.*field));
    }
  }
  return core::Ok();
}

}  // namespace

core::Result<CaseOutcome> RunCase(const TransportOptions& resolved, const CaseOptions& options) {
  const fs::path& dir = options.dir;
  if (fs::exists(CheckpointPath(dir))) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "{} already holds a run; use --resume {} or another --output-dir",
                      dir.string(), dir.string());
  }
  auto run = TransportRun::Create(resolved);  // first: an impossible size leaves no folder
  if (!run) return tl::unexpected(run.error());
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) {
    return core::Fail(core::ErrorCode::kIo, "{}: cannot create directory: {}", dir.string(),
                      ec.message());
  }
  SPLASH_RETURN_IF_ERROR(core::WriteTextAtomically(dir / "config.toml", options.config_toml));
  const TransportOptions& o = run->options();
  spdlog::info(
      "{}: s = {}, Re = {}, Theta = {:.4g} ({:.3g} Theta_t), L_x = {} d, {} grains, dt = {:.3g}, "
      "{} steps",
      options.log_name.empty() ? "dem" : options.log_name, o.s, o.Re, o.Theta(),
      o.Theta() / o.ThetaT(), o.length_x, run->system().particles().size(), run->system().dt(),
      run->total_steps());
  return Drive(*run, options, options.config_toml);
}

core::Result<CaseOutcome> ResumeCase(const CaseOptions& options) {
  const fs::path& dir = options.dir;
  auto run = TransportRun::LoadCheckpoint(CheckpointPath(dir));
  if (!run) return tl::unexpected(run.error());
  if (options.expected)
    SPLASH_RETURN_IF_ERROR(CheckSameRun(*options.expected, run->options(), dir));
  if (options.threads >= 0) run->set_threads(options.threads);
  spdlog::info("{}: resuming {} at step {} of {} ({}), {} thread(s)",
               options.log_name.empty() ? "dem" : options.log_name, dir.string(), run->step(),
               run->total_steps(), run->phase(), run->system().threads());
  return Drive(*run, options, core::ReadWholeFile(dir / "config.toml").value_or(""));
}

}  // namespace splash::sim
