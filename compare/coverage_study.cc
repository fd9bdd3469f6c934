#include "compare/coverage_study.h"

#include <omp.h>

#include <cmath>

#include "compare/gamma_estimator.h"
#include "compare/ratio_bootstrap.h"

namespace splash::compare {

std::vector<CoverageCell> DefaultCoverageCells() {
  std::vector<CoverageCell> cells;
  // About 7 in-window samples per track: n ~ 200, 2 000 and 20 000 samples, 0.2 to 2 grains
  // per frame in the window.
  const struct { int tracks, frames; } sizes[] = {{29, 1000}, {286, 3000}, {2857, 10000}};
  auto add = [&](const char* scenario, bool stress, int tracks, int frames, auto&& configure) {
    CoverageCell c;
    c.scenario = scenario;
    c.stress = stress;
    c.data.tracks = tracks;
    c.data.frames = frames;
    configure(c.data);
    cells.push_back(c);
  };
  for (const auto& s : sizes) {
    add("trajectory", false, s.tracks, s.frames, [](SyntheticSamplesOptions&) {});
  }
  for (const auto& s : sizes) {
    add("frame", false, s.tracks, s.frames,
        [](SyntheticSamplesOptions& d) { d.sigma_frame = 0.12; });
  }
  for (const auto& s : sizes) {
    add("gust", false, s.tracks, s.frames, [](SyntheticSamplesOptions& d) {
      d.sigma_gust = 0.08;
      d.phi_gust = 0.95;
    });
  }
  // Stress cells, reported but outside the 93-97 % target: a more skewed (Gamma(4)) and an
  // exponential (heavy-tailed) trajectory effect, and a strong slow gust (correlation time ~33
  // frames).
  for (int k = 1; k < 3; ++k) {
    add("stress: skewed (k=4)", true, sizes[k].tracks, sizes[k].frames,
        [](SyntheticSamplesOptions& d) { d.track_shape = 4; });
  }
  for (int k = 1; k < 3; ++k) {
    add("stress: heavy tail (k=1)", true, sizes[k].tracks, sizes[k].frames,
        [](SyntheticSamplesOptions& d) { d.track_shape = 1; });
  }
  for (int k = 1; k < 3; ++k) {
    add("stress: strong gust", true, sizes[k].tracks, sizes[k].frames,
        [](SyntheticSamplesOptions& d) {
          d.sigma_gust = 0.12;
          d.phi_gust = 0.97;
        });
  }
  return cells;
}

std::vector<CoverageRow> RunCoverageStudy(const CoverageOptions& options) {
  const std::vector<CoverageCell> cells =
      options.cells.empty() ? DefaultCoverageCells() : options.cells;
  std::vector<CoverageRow> rows;
  const int nthreads = options.threads > 0 ? options.threads : omp_get_max_threads();
  for (size_t ci = 0; ci < cells.size(); ++ci) {
    const CoverageCell& cell = cells[ci];
    if (cell.scenario.find(options.scenario_filter) == std::string::npos) continue;
    if (cell.data.tracks < options.min_tracks) continue;
    const double truth = SyntheticTrueGamma(cell.data);
    // Cells below 5 000 samples are cheap: run 2.5x the replications there (tighter figures).
    const int reps =
        cell.data.tracks * 7 < 5000 ? options.replications * 5 / 2 : options.replications;
    std::vector<GammaResult> results(reps);
    std::vector<char> ok(reps, 0);
#pragma omp parallel for num_threads(nthreads) schedule(dynamic)
    for (int r = 0; r < reps; ++r) {
      SyntheticSamplesOptions d = cell.data;
      d.seed = MixSeed(options.seed, ci, static_cast<uint64_t>(r));
      auto samples = GenerateSyntheticSamples(d);
      if (!samples) continue;
      GammaOptions g;
      g.resamples = options.resamples;
      g.seed = MixSeed(options.seed + 1, ci, static_cast<uint64_t>(r));
      g.threads = 1;
      g.block_se_lags = options.block_se_lags;
      auto res = EstimateGamma(*samples, g);
      if (!res) continue;
      results[r] = std::move(*res);
      ok[r] = 1;
    }
    CoverageRow row;
    row.scenario = cell.scenario;
    row.stress = cell.stress;
    row.tracks = cell.data.tracks;
    row.frames = cell.data.frames;
    row.true_gamma = truth;
    int n = 0, n_tb = 0;
    for (int r = 0; r < reps; ++r) {
      if (!ok[r]) continue;
      const GammaResult& g = results[r];
      ++n;
      row.mean_samples += g.n_samples;
      row.mean_blocks += g.n_blocks;
      row.mean_block_length += g.block_length;
      row.cover_trajectory_t += g.trajectory_t.Contains(truth);
      row.cover_iid += g.iid_normal.Contains(truth);
      row.mean_width_iid += g.iid_normal.hi - g.iid_normal.lo;
      if (g.time_block_t.available) {
        ++n_tb;
        row.cover_time_block_t += g.time_block_t.Contains(truth);
        row.cover_time_block_percentile += g.time_block_percentile.Contains(truth);
        row.mean_width_time_block_t += g.time_block_t.hi - g.time_block_t.lo;
      }
    }
    row.replications = n;
    if (n > 0) {
      row.mean_samples /= n;
      row.mean_blocks /= n;
      row.mean_block_length /= n;
      row.cover_trajectory_t /= n;
      row.cover_iid /= n;
      row.mean_width_iid /= n;
    }
    if (n_tb > 0) {
      row.cover_time_block_t /= n_tb;
      row.cover_time_block_percentile /= n_tb;
      row.mean_width_time_block_t /= n_tb;
    } else {
      row.cover_time_block_t = row.cover_time_block_percentile = NAN;
    }
    row.cover_se = n > 0 ? std::sqrt(0.95 * 0.05 / n) : NAN;
    rows.push_back(row);
  }
  return rows;
}

std::string CoverageMarkdown(const std::vector<CoverageRow>& rows) {
  std::string s =
      "| scenario | tracks | frames | mean n | mean blocks | mean L | reps | time-block t | "
      "trajectory t | time-block pct | iid | width tb-t / iid |\n"
      "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const CoverageRow& r : rows) {
    s += fmt::format(
        "| {} | {} | {} | {:.0f} | {:.1f} | {:.1f} | {} | {:.1f} % | {:.1f} % | {:.1f} % | "
        "{:.1f} % | {:.2f} |\n",
        r.scenario, r.tracks, r.frames, r.mean_samples, r.mean_blocks, r.mean_block_length,
        r.replications, 100 * r.cover_time_block_t, 100 * r.cover_trajectory_t,
        100 * r.cover_time_block_percentile, 100 * r.cover_iid,
        r.mean_width_time_block_t / r.mean_width_iid);
  }
  return s;
}

}  // namespace splash::compare
