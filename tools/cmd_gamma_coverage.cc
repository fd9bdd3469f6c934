// `splash gamma-coverage`: runs the coverage study of the gamma intervals
// (compare/coverage_study.h) and writes a Markdown table (and CSV) of coverage per method.
#include <spdlog/spdlog.h>

#include "compare/coverage_study.h"
#include "core/atomic_file.h"
#include "core/provenance.h"
#include "core/table.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

class GammaCoverageCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    binder_ = std::make_unique<OptionBinder>(sub);
    sub->add_option("--config", config_, "TOML configuration file");
    binder_->Add("output", "-o,--output", &output_, "Markdown report (a .csv is written beside)");
    binder_->Add("replications", "--replications", &o_.replications, "replications per cell");
    binder_->Add("resamples", "--resamples", &o_.resamples, "bootstrap resamples B");
    binder_->Add("seed", "--seed", &o_.seed, "random seed");
    binder_->Add("threads", "--threads", &o_.threads, "threads (0: all cores)");
    binder_->Add("block_se_lags", "--block-se-lags", &o_.block_se_lags,
                 "lags added to the time-block SE (0: none; default 2)");
    binder_->Add("scenario", "--scenario", &o_.scenario_filter,
                 "run only cells whose scenario contains this text (\"\": all)");
    binder_->Add("min_tracks", "--min-tracks", &o_.min_tracks,
                 "run only cells with >= this many tracks");
  }

  int Run(const GlobalFlags& global) override {
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
    if (o_.replications < 10 || o_.resamples < 1999) {
      return ReportError(
          {core::ErrorCode::kInvalidArgument, "need --replications >= 10 and --resamples >= 1999"});
    }
    if (!output_.empty() && std::filesystem::path(output_).extension() != ".md") {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--output {}: the report is Markdown and its name must end "
                                      "in .md (the table is written beside it as .csv)",
                                      output_)});
    }
    if (o_.threads < 0) {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--threads must be >= 0, got {}", o_.threads)});
    }
    auto rows = compare::RunCoverageStudy(o_);
    const std::string md = compare::CoverageMarkdown(rows);
    fmt::print(Out(), "{}", md);
    if (output_.empty()) return 0;
    core::Provenance prov = core::Provenance::Current(global.command_line, binder_->ResolvedToml());
    prov.seeds["coverage"] = o_.seed;
    std::string doc = "# Coverage of nominal 95 % intervals for gamma(13d +- 5d)\n\n";
    for (const std::string& c : prov.ToCsvComments()) doc += "    " + c + "\n";
    doc += "\n" + md;
    if (auto st = core::WriteTextAtomically(output_, doc); !st) return ReportError(st.error());
    core::Table t;
    auto add = [&](const char* name, const char* unit, auto get) {
      auto& v = t.AddColumn(name, unit).values;
      for (const auto& r : rows) v.push_back(get(r));
    };
    add("tracks", "1", [](const auto& r) { return r.tracks; });
    add("frames", "frame", [](const auto& r) { return r.frames; });
    add("mean_samples", "1", [](const auto& r) { return r.mean_samples; });
    add("mean_blocks", "1", [](const auto& r) { return r.mean_blocks; });
    add("cover_time_block_t", "1", [](const auto& r) { return r.cover_time_block_t; });
    add("cover_trajectory_t", "1", [](const auto& r) { return r.cover_trajectory_t; });
    add("cover_time_block_percentile", "1",
        [](const auto& r) { return r.cover_time_block_percentile; });
    add("cover_iid", "1", [](const auto& r) { return r.cover_iid; });
    std::vector<std::string> comments = prov.ToCsvComments();
    std::string scen = "scenarios:";
    for (const auto& r : rows) scen += " " + r.scenario;
    comments.push_back(scen);
    auto csv = std::filesystem::path(output_).replace_extension(".csv");
    if (auto st = core::WriteCsv(t, csv, comments); !st) return ReportError(st.error());
    spdlog::info("wrote {} and {}", output_, csv.string());
    return 0;
  }

 private:
  std::unique_ptr<OptionBinder> binder_;
  std::string config_;
  std::string output_;
  compare::CoverageOptions o_;
};

}  // namespace

std::unique_ptr<Command> MakeGammaCoverageCommand() {
  return std::make_unique<GammaCoverageCommand>();
}

}  // namespace splash::tools
