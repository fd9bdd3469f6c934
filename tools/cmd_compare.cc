// `splash compare CAMPAIGN.toml --output-dir DIR`: gamma(13d +- 5d) against Theta/Theta_t for
// every experiment run and DEM case of a campaign (compare/campaign.h), with the report
// (compare/comparison.h). Runs given as frames are tracked first, into DIR/cache/<run>/ (reused
// while newer than their frames and calibration).
//
// Exit codes: 0 ok, 1 data or I/O error (naming the run, file or case), 2 bad campaign file.
#include <spdlog/spdlog.h>

#include <filesystem>

#include "compare/campaign.h"
#include "compare/comparison.h"
#include "core/atomic_file.h"
#include "core/calibration_file.h"
#include "core/provenance.h"
#include "tools/command.h"
#include "tracking/track_pipeline.h"

namespace splash::tools {
namespace {

namespace fs = std::filesystem;

fs::file_time_type Newest(const fs::path& p) {
  std::error_code ec;
  if (fs::is_directory(p, ec)) {
    fs::file_time_type t = fs::last_write_time(p, ec);
    for (const auto& e : fs::directory_iterator(p, ec)) t = std::max(t, e.last_write_time(ec));
    return t;
  }
  return fs::exists(p, ec) ? fs::last_write_time(p, ec) : fs::file_time_type::min();
}

class CompareCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    sub->add_option("campaign", campaign_,
                    "campaign file (TOML; see data_samples/campaign_demo.toml)")
        ->required();
    sub->add_option("--output-dir", output_dir_, "folder for the figures, tables and report")
        ->required();
    sub->add_option("--resamples", gamma_.resamples, "bootstrap resamples B (>= 1999)")
        ->capture_default_str();
    sub->add_option("--seed", gamma_.seed, "bootstrap seed")->capture_default_str();
  }

  int Run(const GlobalFlags& global) override {
    if (auto st = gamma_.Validate(); !st) return ReportError(st.error());
    auto c = compare::LoadCampaign(campaign_);
    if (!c) return ReportError(c.error());
    const fs::path out(output_dir_);
    core::Provenance prov =
        core::Provenance::Current(global.command_line, core::ReadWholeFile(campaign_).value_or(""));
    prov.seeds["bootstrap"] = gamma_.seed;
    std::vector<compare::ExperimentInput> inputs;
    for (const compare::CampaignRun& r : c->runs) {
      compare::ExperimentInput in;
      in.run = r;
      if (!r.frames.empty()) {
        auto cal = core::ReadCalibrationFile(r.calibration);
        if (!cal) return ReportError(cal.error());
        if (in.run.u_star <= 0) in.run.u_star = cal->u_star;
        const fs::path cache = out / "cache" / r.name;
        in.samples = cache / "track.h5";
        in.track_summary = cache / "summary.json";
        const bool fresh = fs::exists(in.samples) &&
                           fs::last_write_time(in.samples) > Newest(r.frames) &&
                           fs::last_write_time(in.samples) > Newest(r.calibration);
        if (fresh) {
          spdlog::info("compare: {}: tracked already ({}), reused", r.name, in.samples.string());
        } else {
          spdlog::info("compare: {}: tracking {}", r.name, r.frames.string());
          tracking::TrackOptions to;
          to.overwrite = true;  // the cache of a stale tracking
          auto s = tracking::RunTracking(r.frames, *cal, to, cache, prov, !global.quiet);
          if (!s) {
            return ReportError(
                {s.error().code, fmt::format("run '{}': {}", r.name, s.error().message)});
          }
        }
      } else {
        in.samples = r.samples;
        const fs::path summary = r.samples.parent_path() / "summary.json";
        if (fs::exists(summary)) in.track_summary = summary;
      }
      if (!(in.run.u_star > 0)) {
        return ReportError({core::ErrorCode::kConfig,
                            fmt::format("{}:{}: run '{}' has no u_star (give u_star = ... in m/s)",
                                        campaign_, r.line, r.name)});
      }
      inputs.push_back(std::move(in));
    }
    auto cmp = compare::BuildComparison(inputs, c->dem_cases, gamma_);
    if (!cmp) return ReportError(cmp.error());
    if (auto st = compare::WriteComparison(out, c->title, *cmp, prov); !st) {
      return ReportError(st.error());
    }
    fmt::print(Out(), "{:<24s} {:<22s} {:>7s} {:>30s} {}\n", "series", "run / case", "Th/Tt",
               "gamma/(g~ U) [95 %]", "flag");
    for (const auto& p : cmp->points) {
      fmt::print(Out(), "{:<24s} {:<22s} {:>7.3g} {:>10.4g} [{:.4g}, {:.4g}] {}\n", p.series,
                 p.name, p.theta_ratio, p.gamma_dimensionless, p.lo_dimensionless,
                 p.hi_dimensionless, p.flagged ? "FLAGGED: " + p.note : "");
    }
    fmt::print(
        Out(),
        "wrote {}/report.html (open it in a browser), report.md, gamma_vs_theta.png/.svg/.pdf, "
        "compare_points.csv/.h5\n",
        out.string());
    return 0;
  }

 private:
  std::string campaign_, output_dir_;
  compare::GammaOptions gamma_;
};

}  // namespace

std::unique_ptr<Command> MakeCompareCommand() { return std::make_unique<CompareCommand>(); }

}  // namespace splash::tools
