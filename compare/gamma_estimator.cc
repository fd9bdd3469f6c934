#include "compare/gamma_estimator.h"

#include <gsl/gsl_cdf.h>

#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "compare/block_length.h"
#include "compare/ratio_bootstrap.h"
#include "core/check.h"

namespace splash::compare {
namespace {

using core::ErrorCode;
using core::Fail;

constexpr uint64_t kStreamTimeBlock = 1;
constexpr uint64_t kStreamTrajectory = 2;

struct Track {
  ClusterTotal total;
  int64_t first_frame = INT64_MAX;
  int64_t last_frame = INT64_MIN;
};

struct Window {
  std::vector<ClusterTotal> samples;  // per sample (iid clusters)
  std::vector<int64_t> frame;         // per sample
  std::vector<Track> tracks;
  double sum_w = 0;
  double sum_sigma2 = 0;
  size_t n_sigma = 0;
};

core::Result<Window> SelectWindow(const core::SamplesFile& in, const GammaOptions& o,
                                  GammaResult* res) {
  const core::Table& t = in.table;
  const double d = in.calibration.d;
  const auto& particle = t.Get("particle").values;
  const auto& frame = t.Get("frame").values;
  const auto& z = t.Get("z").values;
  const auto& vz = t.Get("vz").values;
  const core::Column* mass = t.Find("mass");
  const core::Column* sigma = t.Find("sigma_vz");
  if (o.weighting == Weighting::kMass && mass == nullptr) {
    return Fail(ErrorCode::kData, "mass weighting needs a 'mass' column in the samples table");
  }
  const core::Column* extra = o.weight_column.empty() ? nullptr : t.Find(o.weight_column);
  if (!o.weight_column.empty() && extra == nullptr) {
    return Fail(ErrorCode::kData, "no '{}' column (the weight column) in the samples table",
                o.weight_column);
  }
  if (o.noise_correction && sigma == nullptr) {
    return Fail(ErrorCode::kData, "noise correction needs a 'sigma_vz' column");
  }
  Window w;
  std::unordered_map<int64_t, size_t> track_index;
  size_t first_nan_row = SIZE_MAX;
  res->n_rows = t.num_rows();
  for (size_t i = 0; i < t.num_rows(); ++i) {
    const double weight = (o.weighting == Weighting::kMass ? mass->values[i] : 1.0) *
                          (extra ? extra->values[i] : 1.0);
    const double s = sigma ? sigma->values[i] : 0.0;
    if (!std::isfinite(z[i]) || !std::isfinite(vz[i]) || !std::isfinite(weight) ||
        !std::isfinite(particle[i]) || !std::isfinite(frame[i]) ||
        (o.noise_correction && !std::isfinite(s))) {
      ++res->n_rejected_nan;
      first_nan_row = std::min(first_nan_row, i);
      continue;
    }
    const double zd = z[i] / d;
    if (!(zd > o.z_lo && zd < o.z_hi)) continue;  // open window
    const double v2 = vz[i] * vz[i];
    ClusterTotal c{weight * v2, weight * v2 * vz[i]};
    if (o.noise_correction) c.x -= weight * s * s;
    if (sigma && std::isfinite(s)) {
      w.sum_sigma2 += s * s;
      ++w.n_sigma;
    }
    w.samples.push_back(c);
    const int64_t f = static_cast<int64_t>(frame[i]);
    w.frame.push_back(f);
    w.sum_w += weight;
    auto [it, inserted] =
        track_index.try_emplace(static_cast<int64_t>(particle[i]), w.tracks.size());
    if (inserted) w.tracks.emplace_back();
    Track& tr = w.tracks[it->second];
    tr.total.x += c.x;
    tr.total.y += c.y;
    tr.first_frame = std::min(tr.first_frame, f);
    tr.last_frame = std::max(tr.last_frame, f);
  }
  if (res->n_rejected_nan > 0 && !o.drop_nan) {
    return Fail(ErrorCode::kData,
                "{} of {} rows have NaN or infinite values (first at row {}); fix the input or "
                "pass --drop-nan to reject and count them",
                res->n_rejected_nan, t.num_rows(), first_nan_row);
  }
  return w;
}

Interval BootstrapT(const BootstrapDraws& draws, double r_hat, double se_hat, double c,
                    double alpha) {
  // In gamma space: gamma = c R (c < 0 flips the order), se_gamma = |c| se_R.
  std::vector<double> t;
  t.reserve(draws.ratio.size());
  for (size_t b = 0; b < draws.ratio.size(); ++b) {
    if (draws.se[b] > 0 && std::isfinite(draws.ratio[b])) {
      t.push_back(c * (draws.ratio[b] - r_hat) / (std::fabs(c) * draws.se[b]));
    }
  }
  Interval iv;
  if (t.size() < 2 || !(se_hat > 0)) return iv;
  std::sort(t.begin(), t.end());
  const double g_hat = c * r_hat, se = std::fabs(c) * se_hat;
  iv.lo = g_hat - QuantileSorted(t, 1 - alpha / 2) * se;
  iv.hi = g_hat - QuantileSorted(t, alpha / 2) * se;
  iv.available = true;
  return iv;
}

Interval Percentile(const BootstrapDraws& draws, double c, double alpha) {
  std::vector<double> g;
  g.reserve(draws.ratio.size());
  for (double r : draws.ratio) {
    if (std::isfinite(r)) g.push_back(c * r);
  }
  Interval iv;
  if (g.size() < 2) return iv;
  std::sort(g.begin(), g.end());
  iv.lo = QuantileSorted(g, alpha / 2);
  iv.hi = QuantileSorted(g, 1 - alpha / 2);
  iv.available = true;
  return iv;
}

// BCa (Efron 1987) with the cluster-level jackknife in closed form.
Interval Bca(const BootstrapDraws& draws, std::span<const ClusterTotal> clusters, double r_hat,
             double c, double alpha, std::vector<std::string>* warnings) {
  Interval iv;
  std::vector<double> g;
  for (double r : draws.ratio) {
    if (std::isfinite(r)) g.push_back(c * r);
  }
  const double g_hat = c * r_hat;
  size_t below = 0;
  for (double v : g) below += v < g_hat;
  if (below == 0 || below == g.size()) {
    warnings->push_back("BCa undefined: every bootstrap value lies on one side of the estimate");
    return iv;
  }
  const double z0 = gsl_cdf_ugaussian_Pinv(static_cast<double>(below) / g.size());
  double sx = 0, sy = 0;
  for (const ClusterTotal& cl : clusters) {
    sx += cl.x;
    sy += cl.y;
  }
  std::vector<double> jack;
  for (const ClusterTotal& cl : clusters) {
    if (sx - cl.x != 0) jack.push_back(c * (sy - cl.y) / (sx - cl.x));
  }
  double mean = 0;
  for (double v : jack) mean += v;
  mean /= jack.size();
  double s2 = 0, s3 = 0;
  for (double v : jack) {
    s2 += (mean - v) * (mean - v);
    s3 += (mean - v) * (mean - v) * (mean - v);
  }
  if (!(s2 > 0)) {
    warnings->push_back("BCa undefined: jackknife values are all equal");
    return iv;
  }
  const double a = s3 / (6 * std::pow(s2, 1.5));
  auto adj = [&](double p) {
    const double zp = gsl_cdf_ugaussian_Pinv(p);
    return gsl_cdf_ugaussian_P(z0 + (z0 + zp) / (1 - a * (z0 + zp)));
  };
  std::sort(g.begin(), g.end());
  iv.lo = QuantileSorted(g, adj(alpha / 2));
  iv.hi = QuantileSorted(g, adj(1 - alpha / 2));
  iv.available = std::isfinite(iv.lo) && std::isfinite(iv.hi);
  return iv;
}

}  // namespace

namespace {

// The refusals before any estimate: an empty window, fewer than 2 tracks.
core::Status CheckWindow(const GammaOptions& options, const GammaResult& res) {
  if (res.n_samples == 0) {
    return Fail(ErrorCode::kData,
                "no samples in the window {} < z/d < {} ({} rows read, {} rejected as NaN)",
                options.z_lo, options.z_hi, res.n_rows, res.n_rejected_nan);
  }
  if (res.n_tracks < 2) {
    return Fail(ErrorCode::kData,
                "{} track(s) in the window {} < z/d < {} ({} samples): need at least 2",
                res.n_tracks, options.z_lo, options.z_hi, res.n_samples);
  }
  return {};
}

// The ratio R = sum w v_z^3 / sum w v_z^2 and gamma = -(g~/2) R with its scales and moments.
core::Status PointEstimate(const Window& w, const core::Calibration& cal,
                           const GammaOptions& options, GammaResult* res) {
  double sx = 0, sy = 0;
  for (const ClusterTotal& c : w.samples) {
    sx += c.x;
    sy += c.y;
  }
  if (!(sx > 0)) {
    return Fail(ErrorCode::kData,
                "zero (or negative) denominator sum w v_z^2 = {} over {} samples in the window", sx,
                res->n_samples);
  }
  const double c = -cal.g_reduced() / 2;
  const double r_hat = sy / sx;
  res->g_reduced = cal.g_reduced();
  res->gamma = c * r_hat;
  res->gamma_scale = cal.g_reduced() * cal.velocity_scale();
  res->gamma_dimensionless = res->gamma / res->gamma_scale;
  res->sum_w_vz2 = sx;
  res->sum_w_vz3 = sy;
  res->sum_w = w.sum_w;
  res->mean_vz2 = sx / w.sum_w;
  res->mean_vz3 = sy / w.sum_w;
  res->noise_corrected = options.noise_correction;
  if (w.n_sigma > 0) res->sigma_vz_rms = std::sqrt(w.sum_sigma2 / w.n_sigma);
  return {};
}

// The window's samples grouped into the clusters each interval resamples.
struct Clusters {
  std::vector<ClusterTotal> frames_nonempty;  // per frame with a sample
  std::vector<ClusterTotal> tracks;           // per track
  std::vector<ClusterTotal> blocks_all;       // per time block of block_length frames, empty too
  std::vector<ClusterTotal> blocks;           // the non-empty time blocks
};

// Per-frame totals, the Politis-White block length of u_t = Y_t - R X_t (at least the longest
// track, unless options.block_length is given) and the time blocks, each track in the block of
// its first frame. Sets n_frames, longest_track, block_length(_pw) and n_blocks.
Clusters BuildClusters(const Window& w, double r_hat, const GammaOptions& options,
                       GammaResult* res) {
  int64_t fmin = INT64_MAX, fmax = INT64_MIN;
  for (int64_t f : w.frame) {
    fmin = std::min(fmin, f);
    fmax = std::max(fmax, f);
  }
  res->n_frames = static_cast<size_t>(fmax - fmin + 1);
  std::vector<ClusterTotal> per_frame(res->n_frames);
  for (size_t i = 0; i < w.samples.size(); ++i) {
    ClusterTotal& pf = per_frame[w.frame[i] - fmin];
    pf.x += w.samples[i].x;
    pf.y += w.samples[i].y;
  }
  std::vector<double> u(res->n_frames);
  for (size_t t = 0; t < res->n_frames; ++t) u[t] = per_frame[t].y - r_hat * per_frame[t].x;
  Clusters cl;
  for (const ClusterTotal& pf : per_frame) {
    if (pf.x != 0 || pf.y != 0) cl.frames_nonempty.push_back(pf);
  }
  cl.tracks.reserve(w.tracks.size());
  for (const Track& tr : w.tracks) {
    cl.tracks.push_back(tr.total);
    res->longest_track =
        std::max(res->longest_track, static_cast<int>(tr.last_frame - tr.first_frame + 1));
  }
  res->block_length_pw = PolitisWhiteBlockLength(u).circular;
  res->block_length =
      options.block_length > 0
          ? options.block_length
          : std::max(static_cast<int>(std::ceil(res->block_length_pw)), res->longest_track);
  cl.blocks_all.resize((res->n_frames + res->block_length - 1) / res->block_length);
  for (const Track& tr : w.tracks) {
    ClusterTotal& b = cl.blocks_all[(tr.first_frame - fmin) / res->block_length];
    b.x += tr.total.x;
    b.y += tr.total.y;
  }
  for (const ClusterTotal& b : cl.blocks_all) {
    if (b.x != 0 || b.y != 0) cl.blocks.push_back(b);
  }
  res->n_blocks = cl.blocks.size();
  return cl;
}

// Adjacent blocks in time (empty ones included, as zeros) share slow forcing; the resampling
// treats them as independent. From the autocovariances of the influence totals
// e_b = Y_b - R X_b up to options.block_se_lags: block_lag1 and the factor that inflates the
// time-block SE (never below 1).
void BlockSeInflation(const std::vector<ClusterTotal>& blocks_all, double r_hat,
                      const GammaOptions& options, GammaResult* res) {
  const int lags = options.block_se_lags;
  std::vector<double> e(blocks_all.size());
  for (size_t b = 0; b < blocks_all.size(); ++b) e[b] = blocks_all[b].y - r_hat * blocks_all[b].x;
  double s0 = 0, sk = 0, s1 = 0;
  for (size_t b = 0; b < e.size(); ++b) {
    s0 += e[b] * e[b];
    for (int k = 1; k <= lags; ++k) {
      if (b + k < e.size()) sk += e[b] * e[b + k];
    }
    if (b + 1 < e.size()) s1 += e[b] * e[b + 1];
  }
  res->block_lag1 = s0 > 0 ? s1 / s0 : NAN;
  if (lags > 0 && s0 > 0) {
    res->block_se_factor = std::sqrt(std::max(1.0, 1 + 2 * sk / s0));
  }
}

// Delta-method standard errors of gamma per clustering, the two-way SE and the iid normal
// interval.
void StandardErrors(const Window& w, const Clusters& cl, double ac, const GammaOptions& options,
                    GammaResult* res) {
  res->se_iid = ac * DeltaSe(w.samples);
  res->se_trajectory = ac * DeltaSe(cl.tracks);
  res->se_frame = ac * DeltaSe(cl.frames_nonempty);
  res->se_time_block = ac * DeltaSe(cl.blocks);
  res->se_time_block *= res->block_se_factor;
  const double v2 = res->se_trajectory * res->se_trajectory + res->se_frame * res->se_frame -
                    res->se_iid * res->se_iid;
  res->se_two_way = v2 > 0 ? std::sqrt(v2) : std::max(res->se_trajectory, res->se_frame);
  const double alpha = 1 - options.confidence;
  const double zq = gsl_cdf_ugaussian_Pinv(1 - alpha / 2);
  if (std::isfinite(res->se_iid)) {
    res->iid_normal = {res->gamma - zq * res->se_iid, res->gamma + zq * res->se_iid, true};
  }
}

// Bootstrap intervals, one random stream per method: trajectory (always) and time block (with
// more than 3 blocks; otherwise a warning).
void BootstrapIntervals(const Clusters& cl, double r_hat, double c, const GammaOptions& options,
                        GammaResult* res) {
  const double ac = std::fabs(c);
  const double alpha = 1 - options.confidence;
  const uint64_t seed_tb = MixSeed(options.seed, kStreamTimeBlock, 0);
  const uint64_t seed_tr = MixSeed(options.seed, kStreamTrajectory, 0);
  res->seeds["master"] = options.seed;
  res->seeds["time_block"] = seed_tb;
  res->seeds["trajectory"] = seed_tr;
  {
    BootstrapDraws d =
        ResampleRatio(cl.tracks, options.resamples, seed_tr, kStreamTrajectory, options.threads);
    res->trajectory_t = BootstrapT(d, r_hat, res->se_trajectory / ac, c, alpha);
    res->trajectory_percentile = Percentile(d, c, alpha);
  }
  if (res->n_blocks > 3) {
    BootstrapDraws d =
        ResampleRatio(cl.blocks, options.resamples, seed_tb, kStreamTimeBlock, options.threads);
    res->time_block_t = BootstrapT(d, r_hat, res->se_time_block / ac, c, alpha);
    res->time_block_percentile = Percentile(d, c, alpha);
    if (options.bca) res->time_block_bca = Bca(d, cl.blocks, r_hat, c, alpha, &res->warnings);
  } else {
    res->warnings.push_back(fmt::format(
        "only {} time block(s) of {} frames: no time-block interval is reported (need > 3); "
        "use the trajectory interval with care",
        res->n_blocks, res->block_length));
  }
}

// Warnings on a thin sample: few blocks, few tracks, rejected rows.
void SampleSizeWarnings(const GammaOptions& options, GammaResult* res) {
  if (res->n_blocks < static_cast<size_t>(options.min_blocks_warn)) {
    res->warnings.push_back(
        fmt::format("{} time blocks (< {}): intervals are likely too narrow; record longer",
                    res->n_blocks, options.min_blocks_warn));
  }
  if (res->n_tracks < static_cast<size_t>(options.min_tracks_warn)) {
    res->warnings.push_back(fmt::format("{} tracks (< {}): intervals are likely too narrow",
                                        res->n_tracks, options.min_tracks_warn));
  }
  if (res->n_rejected_nan > 0) {
    res->warnings.push_back(
        fmt::format("{} rows with NaN values were rejected", res->n_rejected_nan));
  }
}

}  // namespace

core::Result<GammaResult> EstimateGamma(const core::SamplesFile& samples,
                                        const GammaOptions& options) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  SPLASH_RETURN_IF_ERROR(samples.calibration.Validate());
  SPLASH_RETURN_IF_ERROR(core::ValidateSamples(samples.table, samples.calibration, "samples"));
  GammaResult res;
  res.options = options;
  auto win = SelectWindow(samples, options, &res);
  if (!win) return tl::unexpected(win.error());
  const Window& w = *win;
  res.n_samples = w.samples.size();
  res.n_tracks = w.tracks.size();
  SPLASH_RETURN_IF_ERROR(CheckWindow(options, res));
  SPLASH_RETURN_IF_ERROR(PointEstimate(w, samples.calibration, options, &res));
  const double c = -samples.calibration.g_reduced() / 2;
  const double r_hat = res.sum_w_vz3 / res.sum_w_vz2;
  const Clusters cl = BuildClusters(w, r_hat, options, &res);
  BlockSeInflation(cl.blocks_all, r_hat, options, &res);
  StandardErrors(w, cl, std::fabs(c), options, &res);
  BootstrapIntervals(cl, r_hat, c, options, &res);
  SampleSizeWarnings(options, &res);
  return res;
}

core::Result<core::SamplesFile> PoolSamples(const std::vector<core::SamplesFile>& files) {
  if (files.empty()) return Fail(ErrorCode::kInvalidArgument, "nothing to pool");
  core::SamplesFile out;
  out.calibration = files[0].calibration;
  // The columns every file has (the required ones at least).
  std::vector<std::string> names;
  for (const core::Column& c : files[0].table.columns()) {
    bool everywhere = true;
    for (const core::SamplesFile& f : files) everywhere = everywhere && f.table.Has(c.name);
    if (!everywhere) continue;
    out.table.AddColumn(c.name, c.unit, c.integer);
    names.push_back(c.name);
  }
  double particle_offset = 0, frame_offset = 0;
  for (size_t k = 0; k < files.size(); ++k) {
    const core::SamplesFile& f = files[k];
    const core::Calibration& a = f.calibration;
    const core::Calibration& b = out.calibration;
    if (a.unit_system != b.unit_system || a.d != b.d || a.g != b.g || a.rho_p != b.rho_p ||
        a.rho_f != b.rho_f) {
      return Fail(ErrorCode::kData,
                  "file {} has a different calibration (d, g, rho_p, rho_f) from file 0: pool "
                  "only runs of the same sand and units",
                  k);
    }
    double pmax = 0, fmax = 0;
    for (const std::string& n : names) {
      const core::Column* src = f.table.Find(n);
      core::Column& dst = out.table.Get(n);
      for (double v : src->values) {
        if (n == "particle") {
          dst.values.push_back(v + particle_offset);
          pmax = std::max(pmax, v + 1);
        } else if (n == "frame") {
          dst.values.push_back(v + frame_offset);
          fmax = std::max(fmax, v + 1);
        } else {
          dst.values.push_back(v);
        }
      }
    }
    particle_offset += pmax;
    // Contiguous frames: a time block may straddle two recordings, which only merges two
    // independent pieces; a gap of empty frames would distort the block-length rule.
    frame_offset += fmax;
  }
  return out;
}

}  // namespace splash::compare
