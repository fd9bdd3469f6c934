#include "compare/gamma_report.h"

#include <nlohmann/json.hpp>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"

namespace splash::compare {
namespace {

nlohmann::json IntervalJson(const Interval& iv) {
  if (!iv.available) return nullptr;
  return {{"lo", iv.lo}, {"hi", iv.hi}};
}

nlohmann::json EntryJson(const GammaEntry& e) {
  const GammaResult& r = e.result;
  const GammaOptions& o = r.options;
  nlohmann::json j;
  j["label"] = e.label;
  j["source"] = e.source;
  j["window_d"] = {o.z_lo, o.z_hi};
  j["weighting"] = WeightingName(o.weighting);
  j["unit"] = e.calibration.gamma_unit();
  j["gamma"] = r.gamma;
  j["gamma_dimensionless"] = r.gamma_dimensionless;
  j["gamma_scale"] = r.gamma_scale;
  j["g_reduced"] = r.g_reduced;
  j["mean_vz2"] = r.mean_vz2;
  j["mean_vz3"] = r.mean_vz3;
  j["confidence"] = o.confidence;
  j["interval_default"] = "time_block_bootstrap_t";
  j["intervals"] = {{"time_block_bootstrap_t", IntervalJson(r.time_block_t)},
                    {"trajectory_bootstrap_t", IntervalJson(r.trajectory_t)},
                    {"time_block_percentile", IntervalJson(r.time_block_percentile)},
                    {"trajectory_percentile", IntervalJson(r.trajectory_percentile)},
                    {"time_block_bca", IntervalJson(r.time_block_bca)},
                    {"iid_normal", IntervalJson(r.iid_normal)}};
  j["se"] = {{"iid", r.se_iid},
             {"trajectory", r.se_trajectory},
             {"frame", r.se_frame},
             {"two_way", r.se_two_way},
             {"time_block", r.se_time_block}};
  j["counts"] = {
      {"rows", r.n_rows},     {"samples", r.n_samples}, {"rejected_nan", r.n_rejected_nan},
      {"tracks", r.n_tracks}, {"blocks", r.n_blocks},   {"frames", r.n_frames}};
  j["block_length"] = r.block_length;
  j["block_length_politis_white"] = r.block_length_pw;
  j["longest_track"] = r.longest_track;
  j["block_se_lags"] = o.block_se_lags;
  j["block_lag1_correlation"] =
      std::isfinite(r.block_lag1) ? nlohmann::json(r.block_lag1) : nullptr;
  j["block_se_factor"] = r.block_se_factor;
  j["resamples"] = o.resamples;
  j["seeds"] = r.seeds;
  j["sigma_vz_rms"] = std::isfinite(r.sigma_vz_rms) ? nlohmann::json(r.sigma_vz_rms) : nullptr;
  j["noise_corrected"] = r.noise_corrected;
  j["warnings"] = r.warnings;
  return j;
}

std::string Fmt(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "-"; }
std::string FmtIv(const Interval& iv) {
  return iv.available ? fmt::format("[{:.4g}, {:.4g}]", iv.lo, iv.hi) : "-";
}

}  // namespace

std::string FormatGammaSummary(const std::vector<GammaEntry>& entries) {
  std::string s = fmt::format("{:<16} {:>8} {:>6} {:>6} {:>4} {:>11} {:>24} {:>24} {:>10}\n", "run",
                              "samples", "tracks", "blocks", "L", "gamma", "95% time-block t",
                              "95% trajectory t", "gamma*");
  for (const GammaEntry& e : entries) {
    const GammaResult& r = e.result;
    s += fmt::format("{:<16} {:>8} {:>6} {:>6} {:>4} {:>11} {:>24} {:>24} {:>10}\n", e.label,
                     r.n_samples, r.n_tracks, r.n_blocks, r.block_length, Fmt(r.gamma),
                     FmtIv(r.time_block_t), FmtIv(r.trajectory_t), Fmt(r.gamma_dimensionless));
  }
  if (!entries.empty()) {
    s += fmt::format(
        "gamma in {}; gamma* = gamma / (g~ sqrt((s-1) g d)); window {} < z/d < {}, {}-weighted, "
        "B = {}, seed {}\n",
        entries[0].calibration.gamma_unit(), entries[0].result.options.z_lo,
        entries[0].result.options.z_hi, WeightingName(entries[0].result.options.weighting),
        entries[0].result.options.resamples, entries[0].result.options.seed);
  }
  for (const GammaEntry& e : entries) {
    for (const std::string& w : e.result.warnings)
      s += fmt::format("warning [{}]: {}\n", e.label, w);
  }
  return s;
}

std::string GammaJson(const std::vector<GammaEntry>& entries, const core::Provenance& p) {
  nlohmann::json j;
  j["splash_format"] = "gamma";
  j["runs"] = nlohmann::json::array();
  for (const GammaEntry& e : entries) j["runs"].push_back(EntryJson(e));
  j["provenance"] = nlohmann::json::parse(p.ToJson());
  return j.dump(2) + "\n";
}

core::Status WriteGammaOutputs(const std::filesystem::path& dir,
                               const std::vector<GammaEntry>& entries, const core::Provenance& p) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) {
    return core::Fail(core::ErrorCode::kIo, "{}: cannot create output folder: {}", dir.string(),
                      ec.message());
  }
  for (const GammaEntry& e : entries) {
    if (e.profiles.num_columns() == 0) continue;
    SPLASH_RETURN_IF_ERROR(
        core::WriteCsv(e.profiles, dir / ("profiles_" + e.label + ".csv"), p.ToCsvComments()));
  }
  SPLASH_RETURN_IF_ERROR(core::WriteAtomically(
      dir / "gamma.h5", [&](const std::filesystem::path& tmp) -> core::Status {
        auto f = core::H5File::Create(tmp);
        if (!f) return tl::unexpected(f.error());
        SPLASH_RETURN_IF_ERROR(f->root().SetAttribute("splash_format", "gamma"));
        auto runs = f->root().CreateGroup("runs");
        if (!runs) return tl::unexpected(runs.error());
        for (const GammaEntry& e : entries) {
          auto g = runs->CreateGroup(e.label);
          if (!g) return tl::unexpected(g.error());
          const GammaResult& r = e.result;
          const std::string u = e.calibration.gamma_unit();
          SPLASH_RETURN_IF_ERROR(g->SetAttribute("source", e.source));
          SPLASH_RETURN_IF_ERROR(g->SetAttribute("summary_json", EntryJson(e).dump()));
          SPLASH_RETURN_IF_ERROR(g->WriteScalar("gamma", r.gamma, u));
          SPLASH_RETURN_IF_ERROR(g->WriteScalar("gamma_dimensionless", r.gamma_dimensionless, "1"));
          const double iv[2] = {r.time_block_t.lo, r.time_block_t.hi};
          SPLASH_RETURN_IF_ERROR(g->WriteColumn("interval_time_block_t", iv, u));
          const double ivt[2] = {r.trajectory_t.lo, r.trajectory_t.hi};
          SPLASH_RETURN_IF_ERROR(g->WriteColumn("interval_trajectory_t", ivt, u));
          SPLASH_RETURN_IF_ERROR(g->WriteScalar("se_time_block", r.se_time_block, u));
          SPLASH_RETURN_IF_ERROR(g->WriteScalar("se_trajectory", r.se_trajectory, u));
          SPLASH_RETURN_IF_ERROR(g->WriteScalar("se_iid", r.se_iid, u));
          if (e.profiles.num_columns() > 0) {
            SPLASH_RETURN_IF_ERROR(g->WriteTable("profiles", e.profiles));
          }
        }
        SPLASH_RETURN_IF_ERROR(core::WriteProvenance(f->root(), p));
        return f->Close();
      }));
  // Last: the file that marks the folder complete.
  return core::WriteTextAtomically(dir / "gamma.json", GammaJson(entries, p));
}

const std::vector<std::string>& GammaOutputs() {
  static const std::vector<std::string> kOutputs = {"gamma.json", "gamma.h5", "profiles_*.csv"};
  return kOutputs;
}

}  // namespace splash::compare
