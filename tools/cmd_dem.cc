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

#include <atomic>
#include <filesystem>
#include <functional>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "compare/dem_cases.h"
#include "core/atomic_file.h"
#include "core/output_folder.h"
#include "core/plot.h"
#include "core/provenance.h"
#include "core/table.h"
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

// Binds every TransportOptions field to its TOML key and, when `flags`, to its command-line flag.
void BindTransport(OptionBinder& b, sim::TransportOptions& o, bool flags) {
  auto f = [flags](const char* flag) { return flags ? std::string(flag) : std::string(); };
  b.Add("flow.s", f("--s"), &o.s, "density ratio rho_p/rho_f");
  b.Add("flow.Re", f("--Re"), &o.Re, "particle Reynolds number sqrt((s-1)gd) d/nu");
  b.Add("flow.theta", f("--theta"), &o.theta, "Shields number (0: theta_ratio x Theta_t)");
  b.Add("flow.theta_ratio", f("--theta-ratio"), &o.theta_ratio, "Theta/Theta_t");
  b.Add("flow.theta_t", f("--theta-t"), &o.theta_t,
        "threshold Theta_t (0: the paper's reference, 0.12 at s=2 and 0.004 at s=2000)");
  b.Add("domain.length_x", f("--length-x"), &o.length_x, "periodic length, d (0: auto)");
  b.Add("domain.bed_depth", f("--bed-depth"), &o.bed_depth, "mobile bed depth, d");
  b.Add("domain.fluid_height", f("--fluid-height"), &o.fluid_height,
        "fluid column height H, d (0: auto)");
  b.Add("domain.d_min", "", &o.d_min, "smallest diameter, d");
  b.Add("domain.d_max", "", &o.d_max, "largest diameter, d");
  b.Add("contact.stiffness_multiplier", f("--stiffness"), &o.stiffness_multiplier,
        "k_n multiplier (restitution kept)");
  b.Add("contact.tangential", f("--tangential"), &o.tangential,
        "coulomb (regularised) or cundall-strack");
  b.Add("contact.mu", "", &o.mu, "friction coefficient");
  b.Add("contact.nu_t_ratio", "", &o.nu_t_ratio,
        "tangential damping nu_t / nu_n (both laws; Cundall-Strack's dashpot; 0: spring only)");
  b.Add("contact.restitution", "", &o.restitution,
        "normal restitution: 0 = the cited constants (e = 0.82-0.90 by pair), or one e in (0, 1) "
        "for every pair");
  b.Add("drag.law", "", &o.drag_law,
        "drag law: sphere (model.md 4.2) or natural (Ferguson & Church 2004, C1 = 18, C2 = 1)");
  b.Add("contact.neighbour_skin", "", &o.neighbour_skin,
        "Verlet-list skin of the neighbour search, d (0: 0.5 saltation, 0.2 bedload; speed "
        "only: the results do not depend on it)");
  b.Add("contact.neighbour_horizon", "", &o.neighbour_horizon,
        "growth of a fast grain's half-skin per unit speed, d/U (negative: automatic, 0: off; "
        "speed only)");
  b.Add("time.dt", f("--dt"), &o.dt, "time step, d/U (0: t_c,min/20)");
  b.Add("time.settle_time", "", &o.settle_time, "settling without flow, d/U (0: auto)");
  b.Add("time.spinup_time", f("--spinup"), &o.spinup_time, "spin-up, d/U (0: auto)");
  b.Add("time.averaging_time", f("--averaging"), &o.averaging_time,
        "averaging window, d/U (0: auto)");
  b.Add("fluid.solver", f("--fluid-solver"), &o.fluid_solver,
        "quasi-steady (implicit drag, default), quasi-steady-explicit, or transient "
        "(model.md 3.5)");
  b.Add("fluid.fluid_every", "", &o.fluid_every, "DEM steps per fluid update");
  b.Add("fluid.drag_average_time", "", &o.drag_average_time,
        "averaging time of the drag fed to the fluid, d/U");
  b.Add("fluid.seed_kick", "", &o.seed_kick, "upward kick of top grains, U (-1: auto)");
  b.Add("output.series_interval", "", &o.series_interval, "observables, d/U (0: auto)");
  b.Add("output.snapshot_interval", "", &o.snapshot_interval, "particle snapshots, d/U (0: auto)");
  b.Add("output.checkpoint_interval", f("--checkpoint-interval"), &o.checkpoint_interval,
        "checkpoints, d/U (0: auto)");
  b.Add("output.sample_every", "", &o.sample_every, "steps between profile samples");
  b.Add("output.contact_every", "", &o.contact_every,
        "steps between samples of the contact terms (energy balance, plane stresses)");
  b.Add("output.profile_dz", "", &o.profile_dz, "profile bin height, d");
  b.Add("output.balance_refine", "", &o.balance_refine,
        "energy-balance sub-bins per profile bin (model.md 6.9; 0: 4 bedload, 1 saltation)");
  b.Add("output.profile_height", "", &o.profile_height, "profile top, d (0: auto)");
  b.Add("output.plane_dz", "", &o.plane_dz, "method-of-planes spacing, d");
  b.Add("seed", f("--seed"), &o.seed, "random seed (placement, diameters)");
  b.Add("threads", f("--threads"), &o.threads,
        "OpenMP threads (0: automatic, one per 2 500 grains up to all cores)");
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
    if (auto st = binder_->ApplyConfig(config_); !st) return ReportError(st.error());
    if (auto st = ApplyKeywordConfig(binder_.get(), global); !st) return ReportError(st.error());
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
  core::Result<std::pair<sim::TransportOptions, std::string>> CaseOptionsFor(
      const sim::SweepSpec& spec, const sim::SweepCase& c) {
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
    return std::make_pair(bound->options, bound->toml);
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
    std::vector<std::pair<sim::TransportOptions, std::string>> opts;
    for (const auto& c : spec->cases) {
      auto o = CaseOptionsFor(*spec, c);
      if (!o) return ReportError(o.error());
      opts.push_back(std::move(*o));
    }
    std::vector<int> todo;
    for (int i = 0; i < n; ++i) {
      if (task_index_ >= 0 && i != task_index_) continue;
      if (fs::exists(sim::SummaryPath(out / spec->cases[i].name))) {
        spdlog::info("sweep: {} finished already, skipped", spec->cases[i].name);
        continue;
      }
      todo.push_back(i);
    }
    int failed = 0;
    if (!summary_only_ && !todo.empty()) {
      int jobs = jobs_ > 0        ? jobs_
                 : spec->jobs > 0 ? spec->jobs
                                  : static_cast<int>(std::thread::hardware_concurrency());
      jobs = std::max(1, std::min(jobs, static_cast<int>(todo.size())));
      spdlog::info("sweep: {} case(s) to run in {}, {} at once", todo.size(), out.string(), jobs);
      std::atomic<size_t> next{0};
      std::atomic<int> nfail{0};
      std::mutex log_mu;
      auto worker = [&] {
        for (size_t k; (k = next.fetch_add(1)) < todo.size();) {
          const sim::SweepCase& c = spec->cases[todo[k]];
          sim::CaseOptions co;
          co.dir = out / c.name;
          co.config_toml = opts[todo[k]].second;
          co.command_line = global_.command_line;
          co.max_steps = max_steps_;
          co.paraview = sweep_paraview_;
          co.log_name = c.name;
          auto r = fs::exists(sim::CheckpointPath(co.dir)) ? sim::ResumeCase(co)
                                                           : sim::RunCase(opts[todo[k]].first, co);
          if (!r) {
            std::lock_guard<std::mutex> lock(log_mu);
            spdlog::error("sweep: case {} failed: {}", c.name, r.error().message);
            ++nfail;
          }
        }
      };
      std::vector<std::thread> pool;
      for (int j = 0; j < jobs; ++j) pool.emplace_back(worker);
      for (auto& t : pool) t.join();
      failed = nfail.load();
    }
    // Summary of every finished case.
    compare::GammaOptions g;
    g.resamples = resamples_;
    g.threads = 0;
    std::vector<compare::DemCaseRow> rows;
    std::vector<std::string> pending;
    for (const auto& c : spec->cases) {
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
          global_.command_line, core::ReadWholeFile(spec->source).value_or(""));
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
    if (auto st = thr_binder_->ApplyConfig(thr_config_); !st) return ReportError(st.error());
    if (auto st = ApplyKeywordConfig(thr_binder_.get(), global_); !st)
      return ReportError(st.error());
    thr_o_.base = thr_base_;
    if (thr_o_.base.threads == 0) thr_o_.base.threads = 1;
    if (auto st = thr_o_.Validate(); !st) return ReportError(st.error());
    const fs::path dir(output_dir_);
    if (!thr_refit_) {  // a new ladder never mixes with an earlier one's files
      core::OutputFolderOptions folder;
      folder.overwrite = thr_overwrite_;
      if (auto st = core::PrepareOutputFolder(
              dir, {"threshold_rungs.csv", "threshold.json", "threshold.png", "threshold.svg"},
              folder);
          !st) {
        return ReportError(st.error());
      }
    }
    if (thr_refit_ && !fs::exists(dir / "threshold_rungs.csv")) {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--refit: {} not found (no finished ladder in this folder)",
                                      (dir / "threshold_rungs.csv").string())});
    }
    fmt::print(Out(), "{:>10s} {:>8s} {:>10s} {:>10s} {:>12s} {:>8s} {:>6s}\n", "Theta",
               "Th/Tt_ref", "Q", "M_moving", "Q(last 1/4)", "N_fly", "alive");
    std::vector<sim::ThresholdRung> rungs;
    auto print_rung = [&](const sim::ThresholdRung& r) {
      fmt::print(
          Out(), "{:>10.4g} {:>8.3g} {:>10.4g} {:>10.4g} {:>12.4g} {:>8.3g} {:>6s}{}\n", r.theta,
          r.theta_ratio, r.Q, r.M_moving, r.Q_last_quarter, r.n_fly, r.alive ? "yes" : "DEAD",
          r.alive && r.n_fly < thr_o_.min_flying ? "  (few grains in flight: not fitted)" : "");
      std::fflush(stdout);
    };
    core::Result<sim::ThresholdResult> res;
    if (thr_refit_) {
      // The rungs of a finished ladder, refitted.
      const fs::path csv = dir / "threshold_rungs.csv";
      auto t = core::ReadCsv(csv);
      if (!t) return ReportError(t.error());
      sim::ThresholdResult r0;
      for (const char* c :
           {"theta", "Q", "Q_se", "M_moving", "M_moving_se", "Q_last_quarter", "alive"}) {
        if (auto col = t->Require(c, csv.string()); !col) return ReportError(col.error());
      }
      const double tt = sim::ReferenceThetaT(thr_o_.base.s, thr_o_.base.Re);
      // Ladders written before N_fly was recorded: from M_moving, this base's L_x and the mean
      // mass of its uniform diameters.
      const sim::TransportOptions base = thr_o_.base.Resolved();
      const double d4 = std::pow(base.d_max, 4) - std::pow(base.d_min, 4);
      const double m_mean = base.d_max > base.d_min
                                ? M_PI / 6 * d4 / (4 * (base.d_max - base.d_min))
                                : sim::SphereMass(base.d_min);
      const bool has_n_fly = t->Find("N_fly") != nullptr && t->Find("length_x") != nullptr;
      for (size_t i = 0; i < t->num_rows(); ++i) {
        sim::ThresholdRung r;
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
        r0.rungs.push_back(r);
        rungs.push_back(r);
        print_rung(r);
      }
      if (auto st = sim::FitThreshold(thr_o_, &r0); !st) {
        res = tl::unexpected(st.error());
      } else {
        res = std::move(r0);
      }
    } else {
      res = sim::FindThreshold(thr_o_, [&](const sim::ThresholdRung& r) {
        rungs.push_back(r);
        print_rung(r);
      });
    }
    core::Provenance prov =
        core::Provenance::Current(global_.command_line, thr_binder_->ResolvedToml());
    prov.seeds["placement"] = thr_o_.base.seed;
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
    if (!thr_refit_) {  // a refit keeps the ladder's own table and its provenance
      if (auto st = core::WriteCsv(t, dir / "threshold_rungs.csv", prov.ToCsvComments()); !st) {
        return ReportError(st.error());
      }
    }
    if (!res) return ReportError(res.error());
    nlohmann::json j;
    j["theta_t"] = res->theta_t;
    j["theta_t_se"] = res->theta_t_se;
    j["theta_t_reference_paper"] = sim::ReferenceThetaT(thr_o_.base.s, thr_o_.base.Re);
    j["fit"] = {{"load", res->fit},
                {"intercept", res->intercept},
                {"slope", res->slope},
                {"rungs", res->fitted_rungs},
                {"lowest_rungs_option", thr_o_.fit_rungs},
                {"refit_of_a_finished_ladder", thr_refit_}};
    auto load_json = [](const sim::LoadFit& f) {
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
    };
    j["theta_t_Q"] = load_json(res->q);
    j["theta_t_M_moving"] = load_json(res->m_moving);
    j["theta_t_systematic"] = std::isfinite(res->theta_t_systematic)
                                  ? nlohmann::json(res->theta_t_systematic)
                                  : nlohmann::json();
    j["min_flying"] = thr_o_.min_flying;
    j["small_box_rungs"] = res->small_box_rungs;
    j["length_x_for_min_flying"] = res->length_x_for_min_flying;
    j["lowest_sustained_theta"] = res->lowest_alive;
    j["highest_dead_theta"] = res->highest_dead;
    j["died_on_a_small_box"] = res->died_on_small_box;
    j["confirmed_by_a_dead_rung"] = res->confirmed;
    j["s"] = thr_o_.base.s;
    j["Re"] = thr_o_.base.Re;
    j["provenance"] = nlohmann::json::parse(prov.ToJson());
    if (auto st = core::WriteTextAtomically(dir / "threshold.json", j.dump(2) + "\n"); !st) {
      return ReportError(st.error());
    }
    // Figure: the load against Theta with the fit and the extrapolated threshold.
    core::PlotPanel p;
    p.title = fmt::format("s = {:g}, Re = {:g}: #gH#dt#u = {:.4g} ± {:.2g}", thr_o_.base.s,
                          thr_o_.base.Re, res->theta_t, 2 * res->theta_t_se);
    p.x_label = "#gH";
    p.y_label = res->fit == "Q" ? "Q (#gr#dp#u d U)" : "M#dmoving#u (#gr#dp#u d)";
    p.y_zero_lines = {0};
    p.x_zero_lines = {res->theta_t};
    core::PlotSeries pts;
    pts.label = "rungs (hollow: died out)";
    pts.style = core::PlotSeries::Style::kPoints;
    for (const auto& r : rungs) {
      const double v = res->fit == "Q" ? r.Q : r.M_moving;
      const double e = res->fit == "Q" ? r.Q_se : r.M_moving_se;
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
    double fit_top = res->theta_t;  // the highest fitted rung
    {
      size_t end = 0;
      while (end < rungs.size() && rungs[end].alive) ++end;
      if (end >= static_cast<size_t>(res->fitted_rungs) && res->fitted_rungs > 0) {
        fit_top = rungs[end - static_cast<size_t>(res->fitted_rungs)].theta;
      }
    }
    for (double x : {res->theta_t, fit_top}) {
      line.x.push_back(x);
      line.y.push_back(res->intercept + res->slope * x);
    }
    p.series = {pts, line};
    p.legend_position = core::LegendPosition::kTopLeft;
    core::FigureOptions fo;
    if (auto st = core::WriteFigure(dir / "threshold", fo, std::span(&p, 1)); !st) {
      return ReportError(st.error());
    }
    const sim::LoadFit& other = res->fit == "Q" ? res->m_moving : res->q;
    fmt::print(
        Out(),
        "Theta_t = {:.4g} +- {:.2g} (2 se; linear extrapolation of {} over the lowest {} sustained "
        "rungs with N_fly >= {:g}); {}; lowest sustained rung {:.4g}, {} (paper: {:g})\n{}"
        "wrote {}/threshold.json, threshold_rungs.csv, threshold.png\n",
        res->theta_t, 2 * res->theta_t_se, res->fit, res->fitted_rungs, thr_o_.min_flying,
        other.ok ? fmt::format("{} gives {:.4g} +- {:.2g}: systematic error {:.2g}",
                               res->fit == "Q" ? "M_moving" : "Q", other.theta_t,
                               2 * other.theta_t_se, res->theta_t_systematic)
                 : fmt::format("{} does not extrapolate ({})", res->fit == "Q" ? "M_moving" : "Q",
                               other.error),
        res->lowest_alive,
        res->highest_dead > 0
            ? (res->died_on_small_box
                   ? fmt::format("first dead rung {:.4g} died after a rung with few grains in "
                                 "flight: evidence of nothing",
                                 res->highest_dead)
                   : fmt::format("first dead rung {:.4g}{}", res->highest_dead,
                                 res->confirmed ? " (consistent with it within 2 se)"
                                                : " (far ABOVE the extrapolation: check)"))
            : std::string("NO rung died out: not confirmed, extend the ladder down"),
        sim::ReferenceThetaT(thr_o_.base.s, thr_o_.base.Re),
        res->small_box_rungs > 0
            ? fmt::format("{} sustained rung(s) had N_fly < {:g} and were left out: L_x >= {:.0f} "
                          "d would give {:g}\n",
                          res->small_box_rungs, thr_o_.min_flying, res->length_x_for_min_flying,
                          thr_o_.min_flying)
            : std::string(),
        dir.string());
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
