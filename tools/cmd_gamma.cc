// `splash gamma SAMPLES... --output-dir DIR`: gamma(13d +- 5d) with cluster-bootstrap intervals
// and vertical profiles, for each samples file and (with several) their pooled value.
#include <spdlog/spdlog.h>

#include <algorithm>
#include <set>

#include "compare/gamma_estimator.h"
#include "compare/gamma_report.h"
#include "compare/profiles.h"
#include "compare/selection_weights.h"
#include "core/output_folder.h"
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

// Rows with the same (particle, frame) are a tracker's or a concatenation's error: counted twice.
void WarnDuplicateRows(const core::SamplesFile& s, const std::string& path) {
  const auto& particle = s.table.Get("particle").values;
  const auto& frame = s.table.Get("frame").values;
  std::vector<std::pair<double, double>> keys(particle.size());
  for (size_t i = 0; i < keys.size(); ++i) keys[i] = {particle[i], frame[i]};
  std::sort(keys.begin(), keys.end());
  size_t dup = 0;
  for (size_t i = 1; i < keys.size(); ++i) dup += keys[i] == keys[i - 1];
  if (dup > 0) {
    const auto it = std::adjacent_find(keys.begin(), keys.end());
    spdlog::warn(
        "{}: {} row(s) repeat a (particle, frame) pair, e.g. particle {} frame {}: they "
        "are counted as often as they appear",
        path, dup, it->first, it->second);
  }
}

bool SameRows(const core::Table& a, const core::Table& b) {
  if (a.num_rows() != b.num_rows() || a.num_columns() != b.num_columns()) return false;
  for (const std::string& c : core::RequiredSampleColumns()) {
    if (a.Get(c).values != b.Get(c).values) return false;
  }
  return true;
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
    sub->add_flag("--overwrite", overwrite_,
                  "write into a folder that holds an earlier run (its files are removed first)");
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
    binder_->Add("selection.file", "--selection", &selection_,
                 "selection.h5 of `splash track --selection` for the one input: also report the "
                 "selection-weighted gamma");
    binder_->Add("selection.min_probability", "", &selection_opts_.min_probability,
                 "lowest selection probability a weight is taken from");
    binder_->Add("selection.injection_draws", "", &selection_opts_.injection_draws,
                 "redraws of the selection for its own uncertainty");
    binder_->Add("profile.enabled", "", &profiles_enabled_, "compute profiles");
    binder_->Add("profile.bin_width", "--bin-width", &profile_.bin_width, "profile bin width, d");
    binder_->Add("profile.z_max", "--profile-z-max", &profile_.z_max, "top of profiles, d");
    binder_->Add("profile.resamples", "--profile-resamples", &profile_.resamples,
                 "bootstrap resamples for profile intervals");
  }

  std::vector<std::string> ConfigKeys() const override { return binder_->Keys(); }

  int Run(const GlobalFlags& global) override {
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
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
    if (!selection_.empty()) {
      if (inputs_.size() != 1) {
        return ReportError({core::ErrorCode::kInvalidArgument,
                            fmt::format("--selection weighs one recording: give one input, got {}",
                                        inputs_.size())});
      }
      if (auto st = selection_opts_.Validate(); !st) return ReportError(st.error());
    }
    // The same file twice would be pooled as two independent runs (intervals too narrow).
    for (size_t i = 0; i < inputs_.size(); ++i) {
      for (size_t j = 0; j < i; ++j) {
        std::error_code ec;
        if (std::filesystem::equivalent(inputs_[i], inputs_[j], ec)) {
          return ReportError(
              {core::ErrorCode::kInvalidArgument,
               fmt::format("{} is given twice (arguments {} and {}): pooling a file with itself "
                           "would count its samples as two independent runs",
                           inputs_[i], j + 1, i + 1)});
        }
      }
    }
    core::OutputFolderOptions folder;
    folder.overwrite = overwrite_;
    // Refused before the work; the earlier run's files (with --overwrite) removed just before
    // writing.
    if (auto st = core::CheckOutputFolder(output_dir_, compare::GammaOutputs(), folder); !st) {
      return ReportError(st.error());
    }

    std::vector<core::SamplesFile> files;
    std::vector<compare::GammaEntry> entries;
    std::set<std::string> labels = {"pooled"};
    for (const std::string& path : inputs_) {
      auto s = core::ReadSamples(path);
      if (!s) return ReportError(s.error());
      WarnDuplicateRows(*s, path);
      for (size_t j = 0; j < files.size(); ++j) {
        if (SameRows(files[j].table, s->table)) {
          spdlog::warn(
              "{} holds the same rows as {}: pooling copies of one run counts its samples "
              "twice",
              path, inputs_[j]);
        }
      }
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
      if (!selection_.empty()) {
        auto m = compare::ReadSelectionModel(selection_, opts_.z_lo, opts_.z_hi, selection_opts_);
        if (!m) return ReportError(m.error());
        auto wg = compare::EstimateWeightedGamma(files.back(), *m, opts_);
        if (!wg) return ReportError(wg.error().WithContext(path));
        compare::GammaEntry we = entries.back();
        we.label = label + "_weighted";
        we.source = path + " (weights: " + selection_ + ")";
        we.result = std::move(wg->result);
        labels.insert(we.label);
        entries.push_back(std::move(we));
      }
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
    fmt::print(Out(), "{}", compare::FormatGammaSummary(entries));
    if (auto st = core::PrepareOutputFolder(output_dir_, compare::GammaOutputs(), folder); !st) {
      return ReportError(st.error());
    }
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
  std::string selection_;
  compare::SelectionWeightOptions selection_opts_;
  bool overwrite_ = false;
  bool profiles_enabled_ = true;
  compare::GammaOptions opts_;
  compare::ProfileOptions profile_;
};

}  // namespace

std::unique_ptr<Command> MakeGammaCommand() { return std::make_unique<GammaCommand>(); }

}  // namespace splash::tools
