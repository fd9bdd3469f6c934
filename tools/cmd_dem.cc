// `splash dem run`: a steady sediment-transport run of the 2D DEM + 1D mixing-length fluid
// (sim/transport_run.h), with checkpoints, H5MD / ParaView / JSON output (sim/run_case.h).
// `splash dem sweep`: many such runs from a sweep file (sim/sweep.h), several at once, resumable,
// one case per Slurm array task with --task-index, and a summary table (compare/dem_cases.h).
//
//   splash dem run --config dem.toml --output-dir DIR [flags override the file]
//   splash dem run --resume DIR        (continues a killed run from DIR/checkpoint.bin)
//   splash dem sweep SWEEP.toml [--output-dir DIR] [--jobs N] [--task-index I] [--list]
//
// Exit codes: 0 ok, 1 runtime failure (physics guard, I/O, a failed case), 2 bad parameters.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <functional>
#include <map>

#include "compare/dem_cases.h"
#include "core/atomic_file.h"
#include "core/provenance.h"
#include "sim/dem_output.h"
#include "sim/run_case.h"
#include "sim/sweep.h"
#include "sim/threshold.h"
#include "sim/transport_run.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

namespace fs = std::filesystem;

// Binds every TransportOptions field to its TOML key and, when `flags`, the main ones to their
// command-line flags.
void BindTransport(OptionBinder& b, sim::TransportOptions& o, bool flags) {
  static const std::map<std::string, std::string> kFlags = {
      {"flow.s", "--s"},
      {"flow.Re", "--Re"},
      {"flow.theta", "--theta"},
      {"flow.theta_ratio", "--theta-ratio"},
      {"flow.theta_t", "--theta-t"},
      {"domain.length_x", "--length-x"},
      {"domain.bed_depth", "--bed-depth"},
      {"domain.fluid_height", "--fluid-height"},
      {"contact.stiffness_multiplier", "--stiffness"},
      {"contact.tangential", "--tangential"},
      {"time.dt", "--dt"},
      {"time.spinup_time", "--spinup"},
      {"time.averaging_time", "--averaging"},
      {"fluid.solver", "--fluid-solver"},
      {"output.checkpoint_interval", "--checkpoint-interval"},
      {"seed", "--seed"},
      {"threads", "--threads"},
  };
  for (const sim::TransportOptions::Field& f : o.Fields()) {
    const auto it = kFlags.find(f.key);
    const std::string flag = flags && it != kFlags.end() ? it->second : std::string();
    std::visit([&](auto* target) { b.Add(f.key, flag, target, f.help); }, f.target);
  }
}

class DemCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    sub->require_subcommand(1);
    run_ = sub->add_subcommand("run", "run the DEM to a steady-state average");
    binder_ = std::make_unique<OptionBinder>(run_);
    run_->add_option("--config", config_, "TOML configuration file (see data_samples/dem/)");
    run_->add_option("--output-dir", output_dir_, "directory for dem.h5, checkpoints, ParaView");
    run_->add_option("--resume", resume_,
                     "continue the run in this directory (with --threads: on that many threads; "
                     "the results do not depend on it)");
    run_->add_option("--max-steps", max_steps_,
                     "stop (with a checkpoint) after this many steps in this invocation");
    BindTransport(*binder_, o_, true);
    binder_->Add("output.paraview", "--paraview", &paraview_, "write .vtp/.pvd snapshots");

    sweep_ = sub->add_subcommand(
        "sweep",
        "run every case of a sweep file (grid and/or list of cases), several at once, resumable");
    sweep_->add_option("sweep", sweep_file_, "sweep file (TOML; see data_samples/dem/sweep_*.toml)")
        ->required();
    sweep_->add_option("--output-dir", output_dir_,
                       "folder of the case folders and the summary (default: the file's "
                       "output_dir, else sweep_<file stem>)");
    sweep_->add_option("--jobs", jobs_, "cases at once (0: the file's jobs, else one per core)");
    sweep_->add_option("--task-index", task_index_,
                       "run only case I (0-based; Slurm: $SLURM_ARRAY_TASK_ID)");
    sweep_->add_flag("--list", list_, "print the cases and their folders, run nothing");
    sweep_->add_flag("--summary-only", summary_only_,
                     "run nothing; write the summary of the finished cases");
    sweep_->add_option("--max-steps", max_steps_,
                       "per case: stop (with a checkpoint) after this many steps");
    sweep_->add_flag("--paraview", sweep_paraview_, "write ParaView snapshots for every case");
    sweep_->add_option("--resamples", resamples_, "bootstrap resamples for the gamma intervals");

    thr_ = sub->add_subcommand(
        "threshold",
        "find Theta_t: a descending Theta ladder from a transporting state, extrapolated to zero "
        "transport and confirmed by a rung that dies out");
    thr_binder_ = std::make_unique<OptionBinder>(thr_);
    thr_->add_option("--config", thr_config_, "base TOML configuration (as for dem run)");
    thr_->add_option("--output-dir", output_dir_, "folder for threshold.json, rungs CSV, figure")
        ->required();
    BindTransport(*thr_binder_, thr_base_, true);
    thr_->add_option("--ladder", thr_o_.thetas,
                     "Shields numbers of the ladder, descending (comma-separated)")
        ->delimiter(',');
    thr_->add_option("--ratios", thr_o_.ratios,
                     "ladder as multiples of --theta-guess (or of the paper's Theta_t)")
        ->delimiter(',')
        ->capture_default_str();
    thr_->add_option("--theta-guess", thr_o_.theta_guess, "scale of --ratios (0: paper's Theta_t)");
    thr_->add_option("--rung-spinup", thr_o_.spinup_time,
                     "spin-up of each continued rung, d/U (0: half the base spin-up)");
    thr_->add_option("--rung-averaging", thr_o_.averaging_time,
                     "averaging of each rung, d/U (0: the base averaging time)");
    thr_->add_option("--fit", thr_o_.fit, "load fitted against Theta: Q or M_moving")
        ->capture_default_str();
    thr_->add_option("--fit-rungs", thr_o_.fit_rungs,
                     "fit the lowest N sustained rungs (0: all; a line holds near threshold)")
        ->capture_default_str();
    thr_->add_flag("--refit", thr_refit_,
                   "refit the rungs of a finished ladder (OUTPUT_DIR/threshold_rungs.csv) with "
                   "--fit and --fit-rungs instead of running it");
    thr_->add_flag("--overwrite", thr_overwrite_,
                   "run a new ladder in a folder that holds an earlier one (its files are "
                   "removed first)");
    thr_->add_option("--min-flying", thr_o_.min_flying,
                     "rungs with fewer grains in flight (N_fly = M_moving L_x / m_mean) are left "
                     "out of the fit, and a rung that dies after one proves nothing")
        ->capture_default_str();
    thr_->add_option("--dead-fraction", thr_o_.dead_fraction,
                     "a rung is dead when Q(last quarter) < this x Q of the first rung")
        ->capture_default_str();
  }

  // `dem run`'s keys (the Python module's splash.dem.run).
  std::vector<std::string> ConfigKeys() const override { return binder_->Keys(); }

  int Run(const GlobalFlags& global) override {
    global_ = global;
    if (sweep_->parsed()) return Sweep();
    if (thr_->parsed()) return Threshold();
    if (!run_->parsed()) return 2;
    if (const int rc = CheckMaxSteps(run_); rc != 0) return rc;
    if (!resume_.empty()) {
      // A resumed run continues with its own options: a changed one would be silently ignored.
      for (const CLI::Option* opt : run_->get_options()) {
        const std::string name = opt->get_name();
        if (opt->count() == 0 || name == "--resume" || name == "--max-steps" ||
            name == "--threads" || name == "--help") {
          continue;
        }
        return ReportError(
            {core::ErrorCode::kInvalidArgument,
             fmt::format("{} cannot be given with --resume: a resumed run continues with the "
                         "options in {}/config.toml (only --max-steps and --threads may change); "
                         "start a new run in another --output-dir to change them",
                         name, resume_)});
      }
      sim::CaseOptions co;
      co.dir = resume_;
      auto folder = FolderOptions(co.dir);
      if (!folder) return ReportError(folder.error());
      co.expected = folder->options;
      co.command_line = global_.command_line;
      co.max_steps = max_steps_;
      co.paraview = folder->paraview;
      if (run_->count("--threads") > 0) co.threads = o_.threads;  // results do not depend on it
      return Report(sim::ResumeCase(co), co.dir);
    }
    if (output_dir_.empty()) {
      return ReportError({core::ErrorCode::kInvalidArgument, "--output-dir is required"});
    }
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
    if (auto st = o_.Validate(); !st) return ReportError(st.error());
    o_ = o_.Resolved();
    sim::CaseOptions co;
    co.dir = output_dir_;
    co.config_toml = binder_->ResolvedToml();
    co.command_line = global_.command_line;
    co.max_steps = max_steps_;
    co.paraview = paraview_;
    return Report(sim::RunCase(o_, co), co.dir);
  }

 private:
  // --max-steps, where given, must leave something to run (0 is not "no limit": leave it out).
  int CheckMaxSteps(const CLI::App* sub) const {
    if (sub->count("--max-steps") == 0 || max_steps_ >= 1) return 0;
    return ReportError({core::ErrorCode::kInvalidArgument,
                        fmt::format("--max-steps must be >= 1, got {} (leave it out to run to "
                                    "the end)",
                                    max_steps_)});
  }

  // A case's options from TOML sources, bound as `dem run` binds them: `load` applies the files
  // or texts in order onto `init`; then validated (`on_invalid` puts the error in context) and
  // resolved, with the resolved options as TOML.
  struct BoundCase {
    sim::TransportOptions options;
    bool paraview = true;
    std::string toml;
  };
  static core::Result<BoundCase> BindCase(
      BoundCase init, const std::function<core::Status(OptionBinder&)>& load,
      const std::function<core::Error(const core::Error&)>& on_invalid) {
    CLI::App dummy;
    OptionBinder b(&dummy);
    BindTransport(b, init.options, false);
    b.Add("output.paraview", "", &init.paraview, "");
    SPLASH_RETURN_IF_ERROR(load(b));
    SPLASH_RETURN_IF_ERROR(init.options.Validate().map_error(on_invalid));
    init.options = init.options.Resolved();
    init.toml = b.ResolvedToml();  // the binder points at init.options: the resolved values
    return init;
  }

  // The resolved options of a run folder's config.toml (as `dem run` wrote it); an invalid value
  // there is a bad data file.
  static core::Result<BoundCase> FolderOptions(const fs::path& dir) {
    const fs::path cfg = dir / "config.toml";
    if (!fs::exists(cfg)) {
      return core::Fail(core::ErrorCode::kIo, "{}: no config.toml: not a dem run folder",
                        dir.string());
    }
    return BindCase(
        BoundCase{}, [&](OptionBinder& b) { return b.ApplyConfig(cfg.string()); },
        [&](const core::Error& e) {
          return core::Error{core::ErrorCode::kData, cfg.string() + ": " + e.message};
        });
  }

  int Report(const core::Result<sim::CaseOutcome>& out, const fs::path& dir) {
    if (!out) return ReportError(out.error());
    if (!out->finished) {
      fmt::print(Out(), "stopped at step {} of {}; continue with: splash dem run --resume {}\n",
                 out->step, out->total_steps, dir.string());
      return 0;
    }
    fmt::print(Out(),
               "{}wrote {}/dem.h5, summary.json, samples.h5 ({} samples 6-20 d above the bed; "
               "intervals: splash gamma {}/samples.h5){}\n",
               sim::FormatSummary(*out->summary), dir.string(), out->samples, dir.string(),
               fs::exists(dir / "dem.pvd") ? ", dem.pvd" : "");
    return 0;
  }

  // Options of one sweep case: base file, then the case overlay; one thread per case.
  core::Result<sim::SweepCaseConfig> CaseOptionsFor(const sim::SweepSpec& spec,
                                                    const sim::SweepCase& c) {
    BoundCase init;
    init.options.threads = 1;
    init.paraview = sweep_paraview_;
    const std::string where = fmt::format("{} (case {})", spec.source.string(), c.name);
    auto bound = BindCase(
        init,
        [&](OptionBinder& b) -> core::Status {
          if (!spec.base.empty()) SPLASH_RETURN_IF_ERROR(b.ApplyConfig(spec.base.string()));
          return b.ApplyConfigText(c.overlay, where);
        },
        [&](const core::Error& e) { return e.WithContext(where); });
    if (!bound) return tl::unexpected(bound.error());
    return sim::SweepCaseConfig{bound->options, bound->toml};
  }

  int Sweep() {
    if (const int rc = CheckMaxSteps(sweep_); rc != 0) return rc;
    auto spec = sim::LoadSweep(sweep_file_);
    if (!spec) return ReportError(spec.error());
    const fs::path out = !output_dir_.empty() ? fs::path(output_dir_)
                         : !spec->output_dir.empty()
                             ? spec->output_dir
                             : fs::path("sweep_" + fs::path(sweep_file_).stem().string());
    const int n = static_cast<int>(spec->cases.size());
    if (list_) {
      for (const auto& c : spec->cases) {
        std::string keys;
        for (const auto& [k, v] : c.keys) keys += " " + k + "=" + v;
        const fs::path dir = out / c.name;
        const char* state = fs::exists(sim::SummaryPath(dir))      ? "finished"
                            : fs::exists(sim::CheckpointPath(dir)) ? "started"
                                                                   : "pending";
        fmt::print(Out(), "{:3d}  {:<40s} {:<9s}{}\n", c.index, dir.string(), state, keys);
      }
      return 0;
    }
    if (task_index_ >= n) {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--task-index {} is out of range: {} has {} cases (0-{})",
                                      task_index_, sweep_file_, n, n - 1)});
    }
    // Check every case's options before running any.
    std::vector<sim::SweepCaseConfig> configs;
    for (const auto& c : spec->cases) {
      auto o = CaseOptionsFor(*spec, c);
      if (!o) return ReportError(o.error());
      configs.push_back(std::move(*o));
    }
    sim::SweepRunOptions ro;
    ro.output_dir = out;
    ro.jobs = jobs_;
    ro.task_index = task_index_;
    ro.max_steps = max_steps_;
    ro.paraview = sweep_paraview_;
    ro.run_cases = !summary_only_;
    ro.command_line = global_.command_line;
    auto failed = sim::RunSweep(*spec, configs, ro);
    if (!failed) return ReportError(failed.error());
    return SweepSummary(*spec, out, *failed);
  }

  // The summary of every finished case of a sweep (compare/dem_cases.h: tables and figures),
  // printed; exit 1 when `failed` cases (or a summary) failed.
  int SweepSummary(const sim::SweepSpec& spec, const fs::path& out, int failed) {
    compare::GammaOptions g;
    g.resamples = resamples_;
    g.threads = 0;
    std::vector<compare::DemCaseRow> rows;
    std::vector<std::string> pending;
    for (const auto& c : spec.cases) {
      const fs::path dir = out / c.name;
      if (!fs::exists(sim::SummaryPath(dir))) {
        pending.push_back(c.name);
        continue;
      }
      auto row = compare::ReadDemCase(dir, g);
      if (!row) {
        spdlog::error("sweep: {}", row.error().message);
        ++failed;
        continue;
      }
      rows.push_back(std::move(*row));
    }
    if (!rows.empty()) {
      std::error_code ec;
      fs::create_directories(out, ec);
      core::Provenance prov = core::Provenance::Current(
          global_.command_line, core::ReadWholeFile(spec.source).value_or(""));
      if (auto st = compare::WriteDemCaseTables(rows, out / "sweep_summary.csv",
                                                out / "sweep_summary.h5", prov);
          !st) {
        return ReportError(st.error());
      }
      fmt::print(Out(), "{:<34s} {:>6s} {:>5s} {:>8s} {:>9s} {:>9s} {:>7s} {:>24s} {:>6s} {:>7s}\n",
                 "case", "s", "Th/Tt", "Q", "M", "P^coll all", "Txx/Tzz", "gamma(13d) mass [95%]",
                 "steady", "closure");
      for (const auto& r : rows) {
        fmt::print(
            Out(),
            "{:<34s} {:>6g} {:>5.2f} {:>8.3g} {:>9.3g} {:>9.3f} {:>7.2f} {:>9.3g} [{:.3g}, {:.3g}] "
            "{:>6s} {:>7s}\n",
            r.name, r.s, r.theta_ratio, r.Q, r.M, r.p_coll_all, r.anisotropy_near_bed, r.gamma_mass,
            r.gamma_mass_lo, r.gamma_mass_hi, r.steady ? "yes" : "NO",
            r.closure_ok ? "ok" : "FAILED");
      }
      if (auto st = compare::WriteDemCaseFigures(rows, out / "figures"); !st) {
        return ReportError(st.error());
      }
      fmt::print(
          Out(),
          "wrote {}/sweep_summary.csv, sweep_summary.h5 and figures/ ({} finished case(s))\n",
          out.string(), rows.size());
    }
    if (!pending.empty()) {
      fmt::print(Out(), "{} case(s) not finished: {}; rerun the same command to continue\n",
                 pending.size(), fmt::join(pending, ", "));
    }
    if (failed > 0) {
      return ReportError({core::ErrorCode::kRuntime,
                          fmt::format("{} case(s) failed (see the log above)", failed)});
    }
    return 0;
  }

  int Threshold() {
    if (auto st = ApplyConfigs(thr_binder_.get(), thr_config_, global_); !st)
      return ReportError(st.error());
    sim::ThresholdStudyOptions so;
    so.ladder = thr_o_;
    so.ladder.base = thr_base_;
    if (so.ladder.base.threads == 0) so.ladder.base.threads = 1;
    so.output_dir = output_dir_;
    so.refit = thr_refit_;
    so.overwrite = thr_overwrite_;
    so.config_toml = thr_binder_->ResolvedToml();
    so.command_line = global_.command_line;
    sim::ThresholdProgress progress;
    progress.started = [] { fmt::print(Out(), "{}", sim::ThresholdRungHeader()); };
    progress.rung = [&](const sim::ThresholdRung& r) {
      fmt::print(Out(), "{}", sim::FormatThresholdRung(r, so.ladder.min_flying));
      std::fflush(stdout);
    };
    auto res = sim::RunThresholdStudy(so, progress);
    if (!res) return ReportError(res.error());
    fmt::print(Out(), "{}", sim::FormatThresholdResult(*res, so));
    return 0;
  }

  CLI::App* run_ = nullptr;
  CLI::App* sweep_ = nullptr;
  CLI::App* thr_ = nullptr;
  std::unique_ptr<OptionBinder> thr_binder_;
  std::string thr_config_;
  sim::TransportOptions thr_base_;
  sim::ThresholdOptions thr_o_;
  bool thr_refit_ = false;
  bool thr_overwrite_ = false;
  std::unique_ptr<OptionBinder> binder_;
  std::string config_, output_dir_, resume_, sweep_file_;
  long max_steps_ = 0;
  bool paraview_ = true, sweep_paraview_ = false, list_ = false, summary_only_ = false;
  int jobs_ = 0, task_index_ = -1, resamples_ = 9999;
  GlobalFlags global_;
  sim::TransportOptions o_;
};

}  // namespace

std::unique_ptr<Command> MakeDemCommand() { return std::make_unique<DemCommand>(); }

}  // namespace splash::tools
