// `splash gamma SAMPLES... --output-dir DIR`: gamma(13d +- 5d) with cluster-bootstrap intervals
// and vertical profiles, for each samples file and (with several) their pooled value.
#include <spdlog/spdlog.h>

#include <set>

#include "compare/gamma_estimator.h"
#include "compare/gamma_report.h"
#include "compare/profiles.h"
#include "core/provenance.h"
#include "core/samples.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

core::Status ParseWindow(const std::string& s, double* lo, double* hi) {
  const size_t colon = s.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    size_t used_lo = 0, used_hi = 0;
    *lo = std::stod(s.substr(0, colon), &used_lo);
    *hi = std::stod(s.substr(colon + 1), &used_hi);
    if (used_lo != colon || used_hi != s.size() - colon - 1) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    return core::Fail(core::ErrorCode::kInvalidArgument,
                      "--window (gamma.window) must be LO:HI in grain diameters, got '{}'", s);
  }
  return core::Ok();
}

class GammaCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    binder_ = std::make_unique<OptionBinder>(sub);
    sub->add_option("samples", inputs_, "samples tables (.h5 or .csv, docs/formats/samples.md)")
        ->required()
        ->check(CLI::ExistingFile);
    sub->add_option("--config", config_, "TOML configuration file");
    binder_->Add("output_dir", "-o,--output-dir", &output_dir_, "folder for gamma.json, gamma.h5");
    binder_->Add("gamma.window", "--window", &window_, "height window LO:HI in d (open)");
    binder_->Add("gamma.weights", "--weights", &weights_, "number | mass");
    binder_->Add("gamma.confidence", "--confidence", &opts_.confidence, "interval level");
    binder_->Add("gamma.drop_nan", "--drop-nan", &opts_.drop_nan,
                 "reject and count NaN rows instead of failing");
    binder_->Add("gamma.noise_correction", "--noise-correction", &opts_.noise_correction,
                 "subtract sigma_vz^2 from the denominator");
    binder_->Add("bootstrap.resamples", "--resamples", &opts_.resamples, "B (>= 1999)");
    binder_->Add("bootstrap.seed", "--seed", &opts_.seed, "random seed");
    binder_->Add("bootstrap.block_length", "--block-length", &opts_.block_length,
                 "frames per time block (0: Politis-White rule)");
    binder_->Add("bootstrap.block_se_lags", "--block-se-lags", &opts_.block_se_lags,
                 "lags of block autocorrelation added to the time-block SE (0: none)");
    binder_->Add("bootstrap.bca", "--bca", &opts_.bca, "also report BCa");
    binder_->Add("bootstrap.threads", "--threads", &opts_.threads, "threads (0: all cores)");
    binder_->Add("profile.enabled", "", &profiles_enabled_, "compute profiles");
    binder_->Add("profile.bin_width", "--bin-width", &profile_.bin_width, "profile bin width, d");
    binder_->Add("profile.z_max", "--profile-z-max", &profile_.z_max, "top of profiles, d");
    binder_->Add("profile.resamples", "--profile-resamples", &profile_.resamples,
                 "bootstrap resamples for profile intervals");
  }

  int Run(const GlobalFlags& global) override {
    if (auto st = binder_->ApplyConfig(config_); !st) return ReportError(st.error());
    if (output_dir_.empty()) {
      return ReportError({core::ErrorCode::kInvalidArgument, "--output-dir is required"});
    }
    if (auto st = ParseWindow(window_, &opts_.z_lo, &opts_.z_hi); !st) {
      return ReportError(st.error());
    }
    bool ok = false;
    opts_.weighting = compare::ParseWeighting(weights_, &ok);
    if (!ok) {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--weights must be number or mass, got '{}'", weights_)});
    }
    if (auto st = opts_.Validate(); !st) return ReportError(st.error());
    profile_.weighting = opts_.weighting;
    profile_.seed = opts_.seed;
    profile_.threads = opts_.threads;
    profile_.confidence = opts_.confidence;
    if (auto st = profile_.Validate(); !st) return ReportError(st.error());

    std::vector<core::SamplesFile> files;
    std::vector<compare::GammaEntry> entries;
    std::set<std::string> labels = {"pooled"};
    for (const std::string& path : inputs_) {
      auto s = core::ReadSamples(path);
      if (!s) return ReportError(s.error());
      files.push_back(std::move(*s));
      // Labels name the runs in the outputs: the file stem, made unique.
      std::string label = std::filesystem::path(path).stem().string();
      for (int k = 2; labels.count(label); ++k) {
        label = std::filesystem::path(path).stem().string() + "_" + std::to_string(k);
      }
      labels.insert(label);
      auto e = Estimate(files.back(), label, path);
      if (!e) return ReportError(e.error().WithContext(path));
      entries.push_back(std::move(*e));
    }
    if (files.size() > 1) {
      auto pooled = compare::PoolSamples(files);
      if (!pooled) {
        spdlog::warn("no pooled value: {}", pooled.error().message);
      } else {
        std::string all;
        for (const std::string& p : inputs_) all += (all.empty() ? "" : ";") + p;
        auto e = Estimate(*pooled, "pooled", all);
        if (!e) return ReportError(e.error().WithContext("pooled"));
        entries.push_back(std::move(*e));
      }
    }
    core::Provenance prov = core::Provenance::Current(global.command_line, binder_->ResolvedToml());
    prov.seeds = entries.front().result.seeds;
    fmt::print("{}", compare::FormatGammaSummary(entries));
    if (auto st = compare::WriteGammaOutputs(output_dir_, entries, prov); !st) {
      return ReportError(st.error());
    }
    spdlog::info("wrote {}/gamma.json and {}/gamma.h5", output_dir_, output_dir_);
    return 0;
  }

 private:
  core::Result<compare::GammaEntry> Estimate(const core::SamplesFile& s, const std::string& label,
                                             const std::string& source) {
    compare::GammaEntry e;
    e.label = label;
    e.source = source;
    e.calibration = s.calibration;
    auto r = compare::EstimateGamma(s, opts_);
    if (!r) return tl::unexpected(r.error());
    e.result = std::move(*r);
    if (profiles_enabled_) {
      compare::ProfileOptions po = profile_;
      po.block_length = e.result.block_length;
      auto p = compare::ComputeProfiles(s, po);
      if (!p) return tl::unexpected(p.error());
      e.profiles = std::move(*p);
    }
    return e;
  }

  std::unique_ptr<OptionBinder> binder_;
  std::vector<std::string> inputs_;
  std::string config_;
  std::string output_dir_;
  std::string window_ = "8:18";
  std::string weights_ = "number";
  bool profiles_enabled_ = true;
  compare::GammaOptions opts_;
  compare::ProfileOptions profile_;
};

}  // namespace

std::unique_ptr<Command> MakeGammaCommand() { return std::make_unique<GammaCommand>(); }

}  // namespace splash::tools
