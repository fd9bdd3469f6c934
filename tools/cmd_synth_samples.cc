// `splash synth-samples --output FILE`: a synthetic samples table with exactly known gamma
// (compare/synthetic_samples.h): correlated PTV-like data for testing `splash gamma`.
#include <spdlog/spdlog.h>

#include "compare/synthetic_samples.h"
#include "core/provenance.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

class SynthSamplesCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    binder_ = std::make_unique<OptionBinder>(sub);
    sub->add_option("--config", config_, "TOML configuration file");
    binder_->Add("output", "-o,--output", &output_, "output file (.h5 or .csv)");
    binder_->Add("tracks", "--tracks", &o_.tracks, "number of tracks");
    binder_->Add("frames", "--frames", &o_.frames, "number of frames");
    binder_->Add("min_track", "--min-track", &o_.min_track, "shortest track, in-window frames");
    binder_->Add("max_track", "--max-track", &o_.max_track, "longest track, in-window frames");
    binder_->Add("mu", "--mu", &o_.mu, "mean vertical velocity, m/s");
    binder_->Add("sigma_track", "--sigma-track", &o_.sigma_track,
                 "sd of the skewed trajectory effect, m/s");
    binder_->Add("sigma_ar", "--sigma-ar", &o_.sigma_ar, "sd of the AR(1) term, m/s");
    binder_->Add("phi", "--phi", &o_.phi, "AR(1) coefficient along tracks");
    binder_->Add("sigma_frame", "--sigma-frame", &o_.sigma_frame, "sd of frame-wide forcing");
    binder_->Add("sigma_gust", "--sigma-gust", &o_.sigma_gust, "sd of the slow gust");
    binder_->Add("phi_gust", "--phi-gust", &o_.phi_gust, "AR(1) coefficient of the gust");
    binder_->Add("seed", "--seed", &o_.seed, "random seed");
  }

  int Run(const GlobalFlags& global) override {
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
    if (output_.empty()) {
      return ReportError({core::ErrorCode::kInvalidArgument, "--output is required"});
    }
    const std::string ext = std::filesystem::path(output_).extension().string();
    if (ext != ".h5" && ext != ".hdf5" && ext != ".csv") {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--output {}: the name must end in .h5, .hdf5 (HDF5) or "
                                      ".csv (CSV), which chooses the format",
                                      output_)});
    }
    auto s = compare::GenerateSyntheticSamples(o_);
    if (!s) return ReportError(s.error());
    core::Provenance prov = core::Provenance::Current(global.command_line, binder_->ResolvedToml());
    prov.seeds["synthetic"] = o_.seed;
    std::filesystem::path out(output_);
    auto st = out.extension() == ".csv" ? core::WriteSamplesCsv(out, *s, prov)
                                        : core::WriteSamplesHdf5(out, *s, prov);
    if (!st) return ReportError(st.error());
    fmt::print(Out(), "wrote {} ({} rows); true gamma = {:.6g} m^2/s^3\n", output_,
               s->table.num_rows(), compare::SyntheticTrueGamma(o_));
    return 0;
  }

 private:
  std::unique_ptr<OptionBinder> binder_;
  std::string config_;
  std::string output_;
  compare::SyntheticSamplesOptions o_;
};

}  // namespace

std::unique_ptr<Command> MakeSynthSamplesCommand() {
  return std::make_unique<SynthSamplesCommand>();
}

}  // namespace splash::tools
