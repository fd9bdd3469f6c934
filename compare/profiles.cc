#include "compare/profiles.h"

#include <gsl/gsl_rng.h>
#include <omp.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "compare/ratio_bootstrap.h"

namespace splash::compare {
namespace {

// Weighted sums per (block, bin).
struct Sums {
  double n = 0, w = 0, wvx = 0, wvx2 = 0, wvz = 0, wvz2 = 0, wvz3 = 0;
  void Add(const Sums& o) {
    n += o.n;
    w += o.w;
    wvx += o.wvx;
    wvx2 += o.wvx2;
    wvz += o.wvz;
    wvz2 += o.wvz2;
    wvz3 += o.wvz3;
  }
};

constexpr int kQuantities = 7;
const std::array<const char*, kQuantities> kNames = {"number_density", "vx_mean",  "T_xx", "T_zz",
                                                     "vz2_mean",       "vz3_mean", "gamma"};

std::array<double, kQuantities> Stats(const Sums& s, double frames, double dz, double g_red) {
  std::array<double, kQuantities> q;
  q.fill(NAN);
  q[0] = s.n / (frames * dz);
  if (s.w > 0) {
    const double vx = s.wvx / s.w, vz = s.wvz / s.w;
    q[1] = vx;
    q[2] = s.wvx2 / s.w - vx * vx;
    q[3] = s.wvz2 / s.w - vz * vz;
    q[4] = s.wvz2 / s.w;
    q[5] = s.wvz3 / s.w;
    q[6] = s.wvz2 > 0 ? -g_red / 2 * s.wvz3 / s.wvz2 : NAN;
  }
  return q;
}

}  // namespace

core::Status ProfileOptions::Validate() const {
  using core::ErrorCode;
  if (!(bin_width > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "profile.bin_width must be > 0, got {}",
                      bin_width);
  }
  if (!(z_max > z_min)) {
    return core::Fail(ErrorCode::kInvalidArgument, "profile: need z_max > z_min, got {} and {}",
                      z_max, z_min);
  }
  if (resamples < 200) {
    return core::Fail(ErrorCode::kInvalidArgument, "profile.resamples must be >= 200, got {}",
                      resamples);
  }
  if (block_length < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "profile.block_length must be >= 0");
  }
  return core::Ok();
}

namespace {

// The samples' weighted sums per (time block, height bin), sums[block * n_bins + bin].
struct Binned {
  int n_bins = 0;
  size_t n_frames = 0, n_blocks = 0;
  std::vector<Sums> sums;
};

// Rows with a non-finite z, vx, vz, weight or frame, or outside [z_min, z_max) d, are left out;
// time blocks are o.block_length frames from the first frame.
core::Result<Binned> BinSamples(const core::SamplesFile& samples, const ProfileOptions& o) {
  const core::Table& t = samples.table;
  const core::Column* mass = t.Find("mass");
  if (o.weighting == Weighting::kMass && mass == nullptr) {
    return core::Fail(core::ErrorCode::kData, "mass-weighted profiles need a 'mass' column");
  }
  const auto& frame = t.Get("frame").values;
  const auto& z = t.Get("z").values;
  const auto& vx = t.Get("vx").values;
  const auto& vz = t.Get("vz").values;
  const double d = samples.calibration.d;
  Binned b;
  b.n_bins = static_cast<int>(std::ceil((o.z_max - o.z_min) / o.bin_width - 1e-9));
  double fmin = INFINITY, fmax = -INFINITY;
  for (size_t i = 0; i < t.num_rows(); ++i) {
    if (std::isfinite(frame[i])) {
      fmin = std::min(fmin, frame[i]);
      fmax = std::max(fmax, frame[i]);
    }
  }
  if (!std::isfinite(fmin)) return core::Fail(core::ErrorCode::kData, "no samples for profiles");
  const int L = std::max(1, o.block_length);
  b.n_frames = static_cast<size_t>(fmax - fmin + 1);
  b.n_blocks = (b.n_frames + L - 1) / L;
  b.sums.resize(b.n_blocks * b.n_bins);
  for (size_t i = 0; i < t.num_rows(); ++i) {
    const double w = o.weighting == Weighting::kMass ? mass->values[i] : 1.0;
    if (!std::isfinite(z[i]) || !std::isfinite(vx[i]) || !std::isfinite(vz[i]) ||
        !std::isfinite(w) || !std::isfinite(frame[i])) {
      continue;
    }
    const double zd = z[i] / d;
    if (zd < o.z_min || zd >= o.z_max) continue;
    const int bin = std::min(b.n_bins - 1, static_cast<int>((zd - o.z_min) / o.bin_width));
    const size_t block = static_cast<size_t>(frame[i] - fmin) / L;
    Sums& s = b.sums[block * b.n_bins + bin];
    s.n += 1;
    s.w += w;
    s.wvx += w * vx[i];
    s.wvx2 += w * vx[i] * vx[i];
    s.wvz += w * vz[i];
    s.wvz2 += w * vz[i] * vz[i];
    s.wvz3 += w * vz[i] * vz[i] * vz[i];
  }
  return b;
}

// Block-bootstrap draws of every quantity in every bin, draws[(r * n_bins + k) * kQuantities + q];
// one random stream per chunk of 64 resamples, so the draws do not depend on the thread count.
std::vector<double> BootstrapProfiles(const Binned& b, const ProfileOptions& o, double g_red) {
  const int n_bins = b.n_bins;
  std::vector<double> draws(static_cast<size_t>(o.resamples) * n_bins * kQuantities, NAN);
  const int nthreads = o.threads > 0 ? o.threads : omp_get_max_threads();
  constexpr int kChunk = 64;
  const int n_chunks = (o.resamples + kChunk - 1) / kChunk;
#pragma omp parallel num_threads(nthreads)
  {
    gsl_rng* rng = gsl_rng_alloc(gsl_rng_mt19937);
    std::vector<Sums> acc(n_bins);
#pragma omp for schedule(static)
    for (int chunk = 0; chunk < n_chunks; ++chunk) {
      gsl_rng_set(rng, MixSeed(o.seed, 3, static_cast<uint64_t>(chunk)));
      for (int r = chunk * kChunk; r < std::min(o.resamples, (chunk + 1) * kChunk); ++r) {
        std::fill(acc.begin(), acc.end(), Sums{});
        for (size_t j = 0; j < b.n_blocks; ++j) {
          const size_t blk = gsl_rng_uniform_int(rng, b.n_blocks);
          for (int k = 0; k < n_bins; ++k) acc[k].Add(b.sums[blk * n_bins + k]);
        }
        for (int k = 0; k < n_bins; ++k) {
          auto q = Stats(acc[k], static_cast<double>(b.n_frames), o.bin_width, g_red);
          std::copy(q.begin(), q.end(),
                    draws.begin() + (static_cast<size_t>(r) * n_bins + k) * kQuantities);
        }
      }
    }
    gsl_rng_free(rng);
  }
  return draws;
}

// The output table: bin edges, sample counts, and each quantity with its percentile interval
// (NaN in an empty bin or with fewer than 2 finite draws).
core::Table ProfileTable(const core::SamplesFile& samples, const ProfileOptions& o, const Binned& b,
                         const std::vector<double>& draws, double g_red) {
  const int n_bins = b.n_bins;
  std::vector<Sums> total(n_bins);
  for (size_t blk = 0; blk < b.n_blocks; ++blk) {
    for (int k = 0; k < n_bins; ++k) total[k].Add(b.sums[blk * n_bins + k]);
  }
  core::Table out;
  auto& zlo = out.AddColumn("z_lo", "d").values;
  auto& zhi = out.AddColumn("z_hi", "d").values;
  auto& zmid = out.AddColumn("z_mid", "d").values;
  auto& nsamp = out.AddColumn("n_samples", "1", true).values;
  const std::string vu = samples.calibration.velocity_unit();
  const std::array<std::string, kQuantities> units = {"1/(frame d)",
                                                      vu,
                                                      vu + "^2",
                                                      vu + "^2",
                                                      vu + "^2",
                                                      vu + "^3",
                                                      samples.calibration.gamma_unit()};
  std::vector<std::array<std::vector<double>*, 3>> cols;
  for (int q = 0; q < kQuantities; ++q) {
    cols.push_back({&out.AddColumn(kNames[q], units[q]).values,
                    &out.AddColumn(std::string(kNames[q]) + "_lo", units[q]).values,
                    &out.AddColumn(std::string(kNames[q]) + "_hi", units[q]).values});
  }
  const double alpha = 1 - o.confidence;
  std::vector<double> v;
  for (int k = 0; k < n_bins; ++k) {
    zlo.push_back(o.z_min + k * o.bin_width);
    zhi.push_back(o.z_min + (k + 1) * o.bin_width);
    zmid.push_back(o.z_min + (k + 0.5) * o.bin_width);
    nsamp.push_back(total[k].n);
    auto q_hat = Stats(total[k], static_cast<double>(b.n_frames), o.bin_width, g_red);
    for (int q = 0; q < kQuantities; ++q) {
      v.clear();
      for (int r = 0; r < o.resamples; ++r) {
        double x = draws[(static_cast<size_t>(r) * n_bins + k) * kQuantities + q];
        if (std::isfinite(x)) v.push_back(x);
      }
      cols[q][0]->push_back(total[k].n > 0 || q == 0 ? q_hat[q] : NAN);
      if (v.size() < 2 || total[k].n == 0) {
        cols[q][1]->push_back(NAN);
        cols[q][2]->push_back(NAN);
      } else {
        std::sort(v.begin(), v.end());
        cols[q][1]->push_back(QuantileSorted(v, alpha / 2));
        cols[q][2]->push_back(QuantileSorted(v, 1 - alpha / 2));
      }
    }
  }
  return out;
}

}  // namespace

core::Result<core::Table> ComputeProfiles(const core::SamplesFile& samples,
                                          const ProfileOptions& o) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  auto binned = BinSamples(samples, o);
  if (!binned) return tl::unexpected(binned.error());
  const double g_red = samples.calibration.g_reduced();
  const std::vector<double> draws = BootstrapProfiles(*binned, o, g_red);
  return ProfileTable(samples, o, *binned, draws, g_red);
}

}  // namespace splash::compare
