// `splash dem run`: a steady sediment-transport run of the 2D DEM + 1D mixing-length fluid
// (sim/transport_run.h), with checkpoints, H5MD / ParaView / JSON output (sim/dem_output.h).
//
//   splash dem run --config dem.toml --output-dir DIR [flags override the file]
//   splash dem run --resume DIR        (continues a killed run from DIR/checkpoint.bin)
//
// Exit codes: 0 ok, 1 runtime failure (physics guard, I/O), 2 bad parameters or usage.
#include <spdlog/spdlog.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/atomic_file.h"
#include "core/provenance.h"
#include "sim/dem_output.h"
#include "sim/transport_run.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

namespace fs = std::filesystem;

class DemCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    sub->require_subcommand(1);
    run_ = sub->add_subcommand("run", "run the DEM to a steady-state average");
    binder_ = std::make_unique<OptionBinder>(run_);
    run_->add_option("--config", config_, "TOML configuration file (see data_samples/dem/)");
    run_->add_option("--output-dir", output_dir_, "directory for dem.h5, checkpoints, ParaView");
    run_->add_option("--resume", resume_, "continue the run in this directory");
    run_->add_option("--max-steps", max_steps_,
                     "stop (with a checkpoint) after this many steps in this invocation");
    sim::TransportOptions& o = o_;
    binder_->Add("flow.s", "--s", &o.s, "density ratio rho_p/rho_f");
    binder_->Add("flow.Re", "--Re", &o.Re, "particle Reynolds number sqrt((s-1)gd) d/nu");
    binder_->Add("flow.theta", "--theta", &o.theta, "Shields number (0: theta_ratio x Theta_t)");
    binder_->Add("flow.theta_ratio", "--theta-ratio", &o.theta_ratio, "Theta/Theta_t");
    binder_->Add("flow.theta_t", "--theta-t", &o.theta_t,
                 "threshold Theta_t (0: the paper's reference, 0.12 at s=2 and 0.004 at s=2000)");
    binder_->Add("domain.length_x", "--length-x", &o.length_x, "periodic length, d (0: auto)");
    binder_->Add("domain.bed_depth", "--bed-depth", &o.bed_depth, "mobile bed depth, d");
    binder_->Add("domain.fluid_height", "--fluid-height", &o.fluid_height,
                 "fluid column height H, d (0: auto)");
    binder_->Add("domain.d_min", "", &o.d_min, "smallest diameter, d");
    binder_->Add("domain.d_max", "", &o.d_max, "largest diameter, d");
    binder_->Add("contact.stiffness_multiplier", "--stiffness", &o.stiffness_multiplier,
                 "k_n multiplier (restitution kept)");
    binder_->Add("contact.tangential", "--tangential", &o.tangential,
                 "coulomb (regularised) or cundall-strack");
    binder_->Add("contact.mu", "", &o.mu, "friction coefficient");
    binder_->Add("time.dt", "--dt", &o.dt, "time step, d/U (0: t_c,min/20)");
    binder_->Add("time.settle_time", "", &o.settle_time, "settling without flow, d/U (0: auto)");
    binder_->Add("time.spinup_time", "--spinup", &o.spinup_time, "spin-up, d/U (0: auto)");
    binder_->Add("time.averaging_time", "--averaging", &o.averaging_time,
                 "averaging window, d/U (0: auto)");
    binder_->Add("fluid.solver", "--fluid-solver", &o.fluid_solver,
                 "quasi-steady (implicit drag, default), quasi-steady-explicit, or transient "
                 "(model.md 3.5)");
    binder_->Add("fluid.fluid_every", "", &o.fluid_every, "DEM steps per fluid update");
    binder_->Add("fluid.drag_average_time", "", &o.drag_average_time,
                 "averaging time of the drag fed to the fluid, d/U");
    binder_->Add("fluid.seed_kick", "", &o.seed_kick, "upward kick of top grains, U (-1: auto)");
    binder_->Add("output.series_interval", "", &o.series_interval, "observables, d/U (0: auto)");
    binder_->Add("output.snapshot_interval", "", &o.snapshot_interval,
                 "particle snapshots, d/U (0: auto)");
    binder_->Add("output.checkpoint_interval", "--checkpoint-interval", &o.checkpoint_interval,
                 "checkpoints, d/U (0: auto)");
    binder_->Add("output.sample_every", "", &o.sample_every, "steps between profile samples");
    binder_->Add("output.profile_dz", "", &o.profile_dz, "profile bin height, d");
    binder_->Add("output.profile_height", "", &o.profile_height, "profile top, d (0: auto)");
    binder_->Add("output.plane_dz", "", &o.plane_dz, "method-of-planes spacing, d");
    binder_->Add("output.paraview", "--paraview", &paraview_, "write .vtp/.pvd snapshots");
    binder_->Add("seed", "--seed", &o.seed, "random seed (placement, diameters)");
    binder_->Add("threads", "--threads", &o.threads, "OpenMP threads (0: all)");
  }

  int Run(const GlobalFlags& global) override {
    if (!run_->parsed()) return 2;
    global_ = global;
    if (!resume_.empty()) return Resume();
    if (output_dir_.empty()) {
      return ReportError({core::ErrorCode::kInvalidArgument, "--output-dir is required"});
    }
    if (auto st = binder_->ApplyConfig(config_); !st) return ReportError(st.error());
    if (auto st = o_.Validate(); !st) return ReportError(st.error());
    const fs::path dir(output_dir_);
    if (fs::exists(dir / "checkpoint.bin")) {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("{} already holds a run; use --resume {} or another "
                                      "--output-dir",
                                      dir.string(), dir.string())});
    }
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) {
      return ReportError({core::ErrorCode::kIo, fmt::format("{}: cannot create directory: {}",
                                                            dir.string(), ec.message())});
    }
    o_ = o_.Resolved();
    config_toml_ = binder_->ResolvedToml();
    if (auto st = core::WriteTextAtomically(dir / "config.toml", config_toml_); !st) {
      return ReportError(st.error());
    }
    auto run = sim::TransportRun::Create(o_);
    if (!run) return ReportError(run.error());
    spdlog::info(
        "dem: s = {}, Re = {}, Theta = {:.4g} ({:.3g} Theta_t), L_x = {} d, {} grains, "
        "dt = {:.3g}, {} steps",
        o_.s, o_.Re, o_.theta, o_.theta / o_.theta_t, o_.length_x, run->system().particles().size(),
        run->system().dt(), run->total_steps());
    return Drive(*run, dir);
  }

 private:
  int Resume() {
    const fs::path dir(resume_);
    auto run = sim::TransportRun::LoadCheckpoint(dir / "checkpoint.bin");
    if (!run) return ReportError(run.error());
    std::ifstream in(dir / "config.toml");
    std::stringstream ss;
    ss << in.rdbuf();
    config_toml_ = ss.str();
    paraview_ = config_toml_.find("paraview = false") == std::string::npos;
    spdlog::info("dem: resuming {} at step {} of {} ({})", dir.string(), run->step(),
                 run->total_steps(), run->phase());
    return Drive(*run, dir);
  }

  int Drive(sim::TransportRun& run, const fs::path& dir) {
    core::Provenance prov = core::Provenance::Current(global_.command_line, config_toml_);
    prov.seeds["placement"] = run.options().seed;
    const long chunk =
        std::max(1L, std::lround(run.options().checkpoint_interval / run.system().dt()));
    const auto t0 = std::chrono::steady_clock::now();
    const long step0 = run.step();
    auto progress = [&](const sim::TransportRun& r) {
      const double el =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      const double rate = (r.step() - step0) / std::max(el, 1e-9);
      const double eta = (r.total_steps() - r.step()) / std::max(rate, 1e-9);
      const auto& s = r.series();
      spdlog::info("dem: {:5.1f} % ({}) t = {:.4g}  Q = {:.4g}  M = {:.4g}  ETA {:.0f} s",
                   100.0 * r.step() / r.total_steps(), r.phase(), r.system().time(),
                   s.Q.empty() ? 0.0 : s.Q.back(), s.M.empty() ? 0.0 : s.M.back(), eta);
    };
    long budget = max_steps_ > 0 ? max_steps_ : run.total_steps();
    while (!run.done() && budget > 0) {
      const long n = std::min(chunk - run.step() % chunk, budget);
      auto st = run.Advance(n, progress);
      if (!st) {
        spdlog::error("dem: stopped; the last checkpoint in {} stays readable", dir.string());
        return ReportError(st.error());
      }
      budget -= n;
      if (auto c = run.WriteCheckpoint(dir / "checkpoint.bin"); !c) return ReportError(c.error());
      if (auto w = sim::WriteH5md(dir / "dem.h5", run, std::nullopt, prov); !w) {
        return ReportError(w.error());
      }
    }
    if (!run.done()) {
      fmt::print("stopped at step {} of {}; continue with: splash dem run --resume {}\n",
                 run.step(), run.total_steps(), dir.string());
      return 0;
    }
    auto summary = run.Summarise();
    if (!summary) return ReportError(summary.error());
    if (auto w = sim::WriteH5md(dir / "dem.h5", run, *summary, prov); !w) {
      return ReportError(w.error());
    }
    if (paraview_) {
      if (auto w = sim::WriteParaView(dir, run); !w) return ReportError(w.error());
    }
    if (auto w = sim::WriteSummaryJson(dir / "summary.json", *summary, prov); !w) {
      return ReportError(w.error());
    }
    if (auto w = sim::WriteDemSamples(dir / "samples.h5", run, summary->z0, prov); !w) {
      return ReportError(w.error());
    }
    fmt::print(
        "{}wrote {}/dem.h5, summary.json, samples.h5 ({} samples 6-20 d above the bed; "
        "intervals: splash gamma {}/samples.h5){}\n",
        sim::FormatSummary(*summary), dir.string(), run.samples().z.size(), dir.string(),
        paraview_ ? ", dem.pvd" : "");
    return 0;
  }

  CLI::App* run_ = nullptr;
  std::unique_ptr<OptionBinder> binder_;
  std::string config_, output_dir_, resume_, config_toml_;
  long max_steps_ = 0;
  bool paraview_ = true;
  GlobalFlags global_;
  sim::TransportOptions o_;
};

}  // namespace

std::unique_ptr<Command> MakeDemCommand() { return std::make_unique<DemCommand>(); }

}  // namespace splash::tools
