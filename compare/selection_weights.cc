#include "compare/selection_weights.h"

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include <Eigen/Dense>

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>

#include "core/hdf5_file.h"

namespace splash::compare {

using core::ErrorCode;
using core::Fail;

core::Status SelectionWeightOptions::Validate() const {
  if (!(min_probability > 0 && min_probability < 1)) {
    return Fail(ErrorCode::kInvalidArgument, "selection.min_probability must be in (0, 1)");
  }
  if (injection_draws < 20) {
    return Fail(ErrorCode::kInvalidArgument, "selection.injection_draws must be >= 20");
  }
  return core::Ok();
}

void SelectionModel::Terms(double vx, double vz, double flux, double* phi, bool* outside) const {
  bool out = false;
  auto scaled = [&](double v, double lo, double hi) {
    double x = hi > lo ? 2 * (v - lo) / (hi - lo) - 1 : 0.0;
    if (!(x >= -1 && x <= 1)) out = true;
    return std::clamp(std::isfinite(x) ? x : 0.0, -1.0, 1.0);
  };
  const double t = scaled(vz, -vz_max, vz_max);
  const double u = scaled(vx, vx_lo, vx_hi);
  const double f = scaled(flux > 0 ? std::log(flux) : -1e300, std::log(flux_lo), std::log(flux_hi));
  const double v[kTerms] = {1, t,     t * t, t * t * t, u,     u * u,
                            f, f * f, t * f, t * t * f, u * f, t * u};
  std::copy(v, v + kTerms, phi);
  if (outside) *outside = out;
}

double SelectionModel::FluxScale(double speed) const {
  if (scale_speed.empty()) return 1;
  if (speed <= scale_speed.front()) return scale_ratio.front();
  for (size_t k = 1; k < scale_speed.size(); ++k) {
    if (speed <= scale_speed[k]) {
      const double f = (speed - scale_speed[k - 1]) / (scale_speed[k] - scale_speed[k - 1]);
      return scale_ratio[k - 1] + f * (scale_ratio[k] - scale_ratio[k - 1]);
    }
  }
  return scale_ratio.back();
}

double SelectionModel::Probability(const double* phi, const double* b) const {
  if (!b) b = beta.data();
  double eta = 0;
  for (int k = 0; k < kTerms; ++k) eta += b[k] * phi[k];
  return 1 / (1 + std::exp(-eta));
}

core::Result<SelectionModel> BuildSelectionModel(const core::Table& injected, double z_lo,
                                                 double z_hi, double vz_max, double vx_lo,
                                                 double vx_hi, double flux_lo, double flux_hi,
                                                 const SelectionWeightOptions& o) {
  constexpr int K = SelectionModel::kTerms;
  SelectionModel m;
  m.vz_max = vz_max;
  m.vx_lo = vx_lo;
  m.vx_hi = vx_hi;
  m.flux_lo = flux_lo;
  m.flux_hi = flux_hi;
  m.options = o;
  const auto& zd = injected.Get("z_over_d").values;
  const auto& vx = injected.Get("vx").values;
  const auto& vz = injected.Get("vz").values;
  const auto& flux = injected.Get("flux").values;
  const auto& found = injected.Get("found").values;
  const core::Column* measured = injected.Find("measured_flux");
  std::vector<std::pair<double, double>> ratios;  // (speed, measured / true flux)
  std::vector<std::array<double, K>> phi;
  std::vector<double> y;
  for (size_t i = 0; i < zd.size(); ++i) {
    if (!(zd[i] > z_lo && zd[i] < z_hi)) continue;
    if (measured && found[i] > 0 && measured->values[i] > 0 && flux[i] > 0) {
      ratios.emplace_back(std::hypot(vx[i], vz[i]), measured->values[i] / flux[i]);
    }
    phi.emplace_back();
    m.Terms(vx[i], vz[i], flux[i], phi.back().data());
    y.push_back(found[i] > 0 ? 1.0 : 0.0);
    ++m.injected_in_window;
    m.found_in_window += found[i] > 0;
  }
  if (ratios.size() >= 60) {
    std::sort(ratios.begin(), ratios.end());
    constexpr int kParts = 6;
    for (int k = 0; k < kParts; ++k) {
      const size_t a = ratios.size() * k / kParts, b = ratios.size() * (k + 1) / kParts;
      std::vector<double> sp, r;
      for (size_t i = a; i < b; ++i) {
        sp.push_back(ratios[i].first);
        r.push_back(ratios[i].second);
      }
      std::nth_element(sp.begin(), sp.begin() + sp.size() / 2, sp.end());
      std::nth_element(r.begin(), r.begin() + r.size() / 2, r.end());
      m.scale_speed.push_back(sp[sp.size() / 2]);
      m.scale_ratio.push_back(r[r.size() / 2]);
    }
  }
  if (m.injected_in_window < 100) {
    return Fail(ErrorCode::kData,
                "{} injected grain-frames in the window {} < z/d < {}: too few for the selection "
                "model (at least 100; inject more: selection.per_frame, or a longer recording)",
                m.injected_in_window, z_lo, z_hi);
  }
  // Iteratively reweighted least squares (Newton on the log-likelihood), a tiny ridge for
  // terms the injection does not vary.
  Eigen::VectorXd b = Eigen::VectorXd::Zero(K);
  Eigen::MatrixXd info(K, K);
  bool converged = false;
  for (int it = 0; it < 50 && !converged; ++it) {
    info.setZero();
    Eigen::VectorXd grad = Eigen::VectorXd::Zero(K);
    for (size_t i = 0; i < phi.size(); ++i) {
      const Eigen::Map<const Eigen::VectorXd> x(phi[i].data(), K);
      const double p = 1 / (1 + std::exp(-b.dot(x)));
      grad += (y[i] - p) * x;
      info.noalias() += (p * (1 - p)) * x * x.transpose();
    }
    info.diagonal().array() += 1e-6 * phi.size();
    grad -= 1e-6 * phi.size() * b;
    const Eigen::VectorXd step = info.ldlt().solve(grad);
    if (!step.allFinite()) break;
    b += step;
    converged = step.cwiseAbs().maxCoeff() < 1e-8 * (1 + b.cwiseAbs().maxCoeff());
  }
  if (!converged || !b.allFinite()) {
    return Fail(ErrorCode::kData,
                "the selection model (logistic regression of {} injected grain-frames) did not "
                "converge",
                m.injected_in_window);
  }
  const Eigen::MatrixXd cov = info.inverse();
  m.beta.assign(b.data(), b.data() + K);
  m.covariance.resize(K * K);
  for (int r = 0; r < K; ++r) {
    for (int c = 0; c < K; ++c) m.covariance[r * K + c] = cov(r, c);
  }
  return m;
}

core::Result<SelectionModel> ReadSelectionModel(const std::filesystem::path& path, double z_lo,
                                                double z_hi, const SelectionWeightOptions& o) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  auto f = core::H5File::Open(path);
  if (!f) return tl::unexpected(f.error());
  const core::H5Group& root = f->root();
  auto format = root.GetStringAttribute("splash_format");
  if (!format || *format != "selection") {
    return Fail(ErrorCode::kData, "{}: not a selection file (splash track --selection)",
                path.string());
  }
  auto t = root.ReadTable("injected");
  if (!t) return tl::unexpected(t.error().WithContext(path.string()));
  for (const char* c : {"z_over_d", "vx", "vz", "flux", "found"}) {
    if (!t->Has(c)) {
      return Fail(ErrorCode::kData, "{}: /injected has no column '{}'", path.string(), c);
    }
  }
  double box[5];
  const char* names[5] = {"vz_max_m_s", "vx_lo_m_s", "vx_hi_m_s", "flux_lo_counts",
                          "flux_hi_counts"};
  for (int k = 0; k < 5; ++k) {
    auto v = root.GetDoubleAttribute(names[k]);
    if (!v) return Fail(ErrorCode::kData, "{}: attribute '{}' missing", path.string(), names[k]);
    box[k] = *v;
  }
  auto m = BuildSelectionModel(*t, z_lo, z_hi, box[0], box[1], box[2], box[3], box[4], o);
  if (!m) return tl::unexpected(m.error().WithContext(path.string()));
  return m;
}

core::Result<WeightedGamma> EstimateWeightedGamma(const core::SamplesFile& samples,
                                                  const SelectionModel& model,
                                                  const GammaOptions& options) {
  const core::Table& t = samples.table;
  auto cols = core::ReadFluxSamples(samples, "the selection weighting");
  if (!cols) return tl::unexpected(cols.error());
  const auto& [z, vx, vz, flux, d] = *cols;
  constexpr int K = SelectionModel::kTerms;
  WeightedGamma out;
  core::SamplesFile weighted = samples;
  std::vector<double> w(t.num_rows(), 1.0);
  std::vector<std::array<double, K>> phi;  // of the window samples
  std::vector<double> x2, x3;              // their vz^2 (noise-corrected as asked) and vz^3
  const core::Column* sigma = t.Find("sigma_vz");
  for (size_t i = 0; i < w.size(); ++i) {
    bool outside = false;
    std::array<double, K> f;
    model.Terms(vx[i], vz[i], flux->values[i] / model.FluxScale(std::hypot(vx[i], vz[i])), f.data(),
                &outside);
    const double p = model.Probability(f.data());
    w[i] = 1 / std::max(p, model.options.min_probability);
    const double zd = z[i] / d;
    if (zd > options.z_lo && zd < options.z_hi && std::isfinite(vz[i])) {
      ++out.window_samples;
      out.outside += outside;
      out.uncovered += p < model.options.min_probability;
      phi.push_back(f);
      double v2 = vz[i] * vz[i];
      if (options.noise_correction && sigma) v2 -= sigma->values[i] * sigma->values[i];
      x2.push_back(v2);
      x3.push_back(vz[i] * vz[i] * vz[i]);
    }
  }
  weighted.table.AddColumn("selection_weight", "1", w);
  GammaOptions o = options;
  o.weight_column = "selection_weight";
  auto r = EstimateGamma(weighted, o);
  if (!r) return tl::unexpected(r.error());
  out.result = std::move(*r);
  out.time_block_fixed = out.result.time_block_t;
  // The injection's own uncertainty: gamma over redraws of the coefficients.
  const double g = samples.calibration.g_reduced();
  std::unique_ptr<gsl_rng, decltype(&gsl_rng_free)> rng(gsl_rng_alloc(gsl_rng_mt19937),
                                                        gsl_rng_free);
  gsl_rng_set(rng.get(), model.options.seed);
  Eigen::Map<const Eigen::Matrix<double, K, K, Eigen::RowMajor>> cov(model.covariance.data());
  const Eigen::Matrix<double, K, K> chol = Eigen::LLT<Eigen::Matrix<double, K, K>>(cov).matrixL();
  std::vector<double> draws;
  for (int k = 0; k < model.options.injection_draws; ++k) {
    Eigen::Matrix<double, K, 1> zv;
    for (int j = 0; j < K; ++j) zv[j] = gsl_ran_gaussian(rng.get(), 1.0);
    const Eigen::Matrix<double, K, 1> bk =
        Eigen::Map<const Eigen::Matrix<double, K, 1>>(model.beta.data()) + chol * zv;
    double a = 0, b = 0;
    for (size_t i = 0; i < phi.size(); ++i) {
      const double inv =
          1 / std::max(model.Probability(phi[i].data(), bk.data()), model.options.min_probability);
      a += x3[i] * inv;
      b += x2[i] * inv;
    }
    if (b > 0) draws.push_back(-0.5 * g * a / b);
  }
  double mean = 0, var = 0;
  for (double v : draws) mean += v;
  mean /= std::max<size_t>(draws.size(), 1);
  for (double v : draws) var += (v - mean) * (v - mean);
  out.injection_sd = draws.size() > 1 ? std::sqrt(var / (draws.size() - 1)) : 0;
  Interval& iv = out.result.time_block_t;
  if (iv.available) {
    const double zq = gsl_cdf_ugaussian_Pinv(0.5 + 0.5 * options.confidence);
    const double gm = out.result.gamma, add = zq * out.injection_sd;
    const double lo = gm - iv.lo, hi = iv.hi - gm;  // lo <= gm <= hi
    iv.lo = gm - std::sqrt(lo * lo + add * add);
    iv.hi = gm + std::sqrt(hi * hi + add * add);
  }
  out.result.warnings.push_back(
      "EXPERIMENTAL: the selection correction fails its validation (on the fast and fine "
      "presets the weighted gamma came out 3-5 points less negative than the truth on every "
      "4000-frame recording, worse than unweighted; bench/results/2026-12-21-tracking-selection.md)"
      ": do not use the weighted value for results yet");
  out.result.warnings.push_back(fmt::format(
      "selection-weighted (logistic model of {} injected grain-frames in the window, {:.1f} % "
      "found; measured / true flux {:.3g} to {:.3g} with speed): the injection's sd {:.4g} is in "
      "the default interval "
      "(fixed weights: [{:.4g}, {:.4g}]); {} of {} window samples with p < {}, {} outside the "
      "injection's box",
      model.injected_in_window, 100.0 * model.found_in_window / model.injected_in_window,
      model.FluxScale(0), model.FluxScale(1e300), out.injection_sd, out.time_block_fixed.lo,
      out.time_block_fixed.hi, out.uncovered, out.window_samples, model.options.min_probability,
      out.outside));
  return out;
}

}  // namespace splash::compare
