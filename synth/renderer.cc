#include "synth/renderer.h"

#include <gsl/gsl_integration.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <gsl/gsl_sf_bessel.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <memory>
#include <type_traits>

namespace splash::synth {
namespace {

using RngPtr = std::unique_ptr<gsl_rng, void (*)(gsl_rng*)>;

RngPtr MakeRng(uint64_t seed) {
  RngPtr r(gsl_rng_alloc(gsl_rng_mt19937), gsl_rng_free);
  gsl_rng_set(r.get(), static_cast<unsigned long>(seed ^ (seed >> 32)));
  return r;
}

uint64_t Mix(uint64_t a, uint64_t b) {
  uint64_t z = a * 0x9e3779b97f4a7c15ULL + b + 0x632be59bd9b4e019ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

Renderer::Renderer(const SceneOptions& o) : o_(o), disc_(o.optics.grain_image == "disc") {
  const int w = o_.camera.width_px, h = o_.camera.height_px;
  const BackgroundOptions& b = o_.background;
  RngPtr rng = MakeRng(Mix(o_.seed, 0xb6));
  const double p1 = 2 * M_PI * gsl_rng_uniform(rng.get());
  const double p2 = 2 * M_PI * gsl_rng_uniform(rng.get());
  // Bed texture: smoothed white noise, fixed for the recording.
  cv::Mat texture(h, w, CV_32F);
  for (int r = 0; r < h; ++r) {
    float* row = texture.ptr<float>(r);
    for (int c = 0; c < w; ++c) row[c] = static_cast<float>(gsl_ran_gaussian(rng.get(), 1.0));
  }
  cv::GaussianBlur(texture, texture, cv::Size(0, 0), 1.5);
  cv::Scalar mean, sd;
  cv::meanStdDev(texture, mean, sd);
  texture = (texture - mean[0]) / std::max(sd[0], 1e-12);
  background_.create(h, w, CV_32F);
  for (int r = 0; r < h; ++r) {
    float* row = background_.ptr<float>(r);
    const float* tex = texture.ptr<float>(r);
    for (int c = 0; c < w; ++c) {
      const double u = static_cast<double>(c) / w, v = static_cast<double>(r) / h;
      const double illum = 1 + 0.5 * b.illumination_variation * std::cos(2 * M_PI * 0.6 * u + p1) *
                                   std::cos(2 * M_PI * 0.4 * v + p2);
      double value = b.level * illum;
      // Bed band with a soft edge over ~1 px.
      const double depth = r - BedRow(c);
      const double bed = 0.5 * (1 + std::tanh(depth / 1.0));
      value += bed * b.bed_brightness * illum * std::max(0.0, 1 + b.bed_texture * tex[c]);
      row[c] = static_cast<float>(value);
    }
  }
  for (int k = 0; k < b.reflections; ++k) {
    const double cx = w * gsl_rng_uniform(rng.get());
    const double cy = std::max(0.0, BedRow(cx) - (BedRow(cx)) * gsl_rng_uniform(rng.get()));
    AddSpot(background_, cx, cy, 3.0 + 3 * gsl_rng_uniform(rng.get()),
            0.15 + 0.2 * gsl_rng_uniform(rng.get()));
  }
}

void Renderer::ToImage(double x, double z, double* x_px, double* y_px) const {
  *x_px = x / o_.camera.pixel_size_m;
  *y_px = BedRow(*x_px) - z / o_.camera.pixel_size_m;
}

double Renderer::SpotSigmaPx(double d_p) const {
  if (disc_) {
    const double r = 0.5 * o_.optics.disc_scale * d_p / o_.camera.pixel_size_m;
    const double p = o_.optics.psf_sigma_px;
    return std::sqrt(r * r / 4 + p * p + 1.0 / 12);
  }
  const double s = o_.optics.spot_scale * d_p / o_.camera.pixel_size_m;
  return std::sqrt(s * s + o_.optics.psf_sigma_px * o_.optics.psf_sigma_px);
}

double Renderer::IdealSnr(double brightness, double d_p, double speed, double x_px,
                          double y_px) const {
  const double s = SpotSigmaPx(d_p);
  const double len = speed * o_.camera.exposure_s / o_.camera.pixel_size_m;
  double ratio = 1;
  if (disc_) {
    ratio = DiscSumSquares(d_p, len) / (M_PI * s * s);  // so that sum_i2 below is the disc's
  } else if (len > 1e-3 * s) {
    ratio = 2 *
            (len * std::sqrt(M_PI) * s * std::erf(len / (2 * s)) -
             2 * s * s * (1 - std::exp(-len * len / (4 * s * s)))) /
            (len * len);
  }
  const double sum_i2 = brightness * brightness * M_PI * s * s * ratio;
  const int c = std::clamp(static_cast<int>(std::lround(x_px)), 0, background_.cols - 1);
  const int r = std::clamp(static_cast<int>(std::lround(y_px)), 0, background_.rows - 1);
  const double full = o_.camera.bit_depth == 16 ? 65535.0 : 255.0;
  double var = 1 / (12 * full * full);
  if (o_.noise.enabled) {
    var += std::pow(o_.optics.peak_intensity / o_.noise.snr, 2) +
           std::max(0.0f, background_.at<float>(r, c)) / o_.noise.photons_at_full_scale;
  }
  return std::sqrt(sum_i2 / var);
}

std::vector<GrainImage> Renderer::Project(const std::vector<Grain>& grains) const {
  std::vector<GrainImage> out;
  out.reserve(grains.size());
  const double sigma_s = o_.optics.sheet_sigma_m;
  for (const Grain& g : grains) {
    GrainImage im;
    im.id = g.id;
    ToImage(g.state.x, g.state.z, &im.x_px, &im.y_px);
    im.in_sheet = std::fabs(g.state.y) <= o_.optics.sheet_cutoff * sigma_s;
    im.brightness = im.in_sheet ? o_.optics.peak_intensity * g.reflectivity *
                                      std::exp(-g.state.y * g.state.y / (2 * sigma_s * sigma_s))
                                : 0.0;
    im.snr = im.brightness > 0 ? IdealSnr(im.brightness, g.d_p, std::hypot(g.state.vx, g.state.vz),
                                          im.x_px, im.y_px)
                               : 0.0;
    im.in_image = im.x_px >= -0.5 && im.x_px <= o_.camera.width_px - 0.5 && im.y_px >= -0.5 &&
                  im.y_px <= o_.camera.height_px - 0.5;
    out.push_back(im);
  }
  return out;
}

int Renderer::SubSteps(double path_px, double sigma) {
  return std::max(1, static_cast<int>(std::ceil(path_px / (0.25 * sigma))));
}

long Renderer::DiscKey(double d_p) const {
  return std::lround(0.5 * o_.optics.disc_scale * d_p / o_.camera.pixel_size_m / 0.02);
}

double Renderer::StepSigma(double d_p) const {
  // A disc's rim is as sharp as the PSF, not as wide as its rms radius.
  const double s = SpotSigmaPx(d_p);
  return disc_ ? std::min(s, o_.optics.psf_sigma_px + 0.3) : s;
}

const Renderer::DiscTable& Renderer::Disc(double d_p) const {
  const long key = DiscKey(d_p);
  std::lock_guard<std::mutex> lock(cache_mu_);
  auto it = disc_tables_.find(key);
  if (it != disc_tables_.end()) return *it->second;
  auto t = std::make_unique<DiscTable>();
  const double R = key * 0.02;
  const double s2 = o_.optics.psf_sigma_px * o_.optics.psf_sigma_px + 1.0 / 12;
  const double s = std::sqrt(s2);
  const int n = static_cast<int>(std::ceil((R + 5 * s) / t->step)) + 1;
  t->value.resize(n);
  gsl_integration_glfixed_table* gl = gsl_integration_glfixed_table_alloc(96);
  for (int k = 0; k < n; ++k) {
    const double r = k * t->step;
    // Over rho in [0, R], split where the Gaussian ridge at rho = r makes the integrand peak.
    auto f = [&](double rho) {
      return rho / s2 * std::exp(-(r - rho) * (r - rho) / (2 * s2)) *
             gsl_sf_bessel_I0_scaled(r * rho / s2);
    };
    double sum = 0;
    const double cuts[4] = {0, std::clamp(r - 4 * s, 0.0, R), std::clamp(r + 4 * s, 0.0, R), R};
    for (int c = 0; c < 3; ++c) {
      const double a = cuts[c], b = cuts[c + 1];
      if (b <= a) continue;
      for (size_t i = 0; i < gl->n; ++i) {
        double xi = 0, wi = 0;
        gsl_integration_glfixed_point(a, b, i, &xi, &wi, gl);
        sum += wi * f(xi);
      }
    }
    t->value[k] = static_cast<float>(sum);
  }
  gsl_integration_glfixed_table_free(gl);
  return *disc_tables_.emplace(key, std::move(t)).first->second;
}

double Renderer::DiscProfile(double d_p, double r) const {
  const DiscTable& t = Disc(d_p);
  const double u = r / t.step;
  const size_t k = static_cast<size_t>(u);
  if (k + 1 >= t.value.size()) return 0;
  const double f = u - k;
  return (1 - f) * t.value[k] + f * t.value[k + 1];
}

void Renderer::AddDisc(cv::Mat& img, double cx, double cy, const DiscTable& t,
                       double amplitude) const {
  const double reach = t.reach();
  const int c0 = std::max(0, static_cast<int>(std::floor(cx - reach)));
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(cx + reach)));
  const int r0 = std::max(0, static_cast<int>(std::floor(cy - reach)));
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(cy + reach)));
  const double inv_step = 1 / t.step;
  const size_t last = t.value.size() - 1;
  for (int r = r0; r <= r1; ++r) {
    float* row = img.ptr<float>(r);
    const double dy2 = (r - cy) * (r - cy);
    for (int c = c0; c <= c1; ++c) {
      const double u = std::sqrt((c - cx) * (c - cx) + dy2) * inv_step;
      const size_t k = static_cast<size_t>(u);
      if (k >= last) continue;
      const double f = u - k;
      row[c] += static_cast<float>(amplitude * ((1 - f) * t.value[k] + f * t.value[k + 1]));
    }
  }
}

double Renderer::DiscSumSquares(double d_p, double len_px) const {
  const DiscTable& t = Disc(d_p);
  const long rkey = DiscKey(d_p);
  const long lkey = std::lround(len_px / 0.25);
  {
    std::lock_guard<std::mutex> lock(cache_mu_);
    auto it = disc_sums_.find({rkey, lkey});
    if (it != disc_sums_.end()) return it->second;
  }
  // A straight streak along x, rendered with RenderSignal's sub-steps, centred at a pixel
  // corner's quarter offset (the average phase).
  const double len = lkey * 0.25;
  const int k = SubSteps(len, StepSigma(d_p));
  const int pad = static_cast<int>(std::ceil(t.reach())) + 2;
  cv::Mat patch =
      cv::Mat::zeros(2 * pad + 1, 2 * pad + static_cast<int>(std::ceil(len)) + 1, CV_32F);
  for (int j = 0; j < k; ++j) {
    const double tau = k == 1 ? 0.0 : (j + 0.5) / k - 0.5;
    AddDisc(patch, pad + 0.25 + 0.5 * len + tau * len, pad + 0.25, t, 1.0 / k);
  }
  const double sum = patch.dot(patch);
  std::lock_guard<std::mutex> lock(cache_mu_);
  disc_sums_[{rkey, lkey}] = sum;
  return sum;
}

void Renderer::AddSpot(cv::Mat& img, double cx, double cy, double sigma, double amplitude) const {
  const double reach = 4 * sigma + 1;
  const int c0 = std::max(0, static_cast<int>(std::floor(cx - reach)));
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(cx + reach)));
  const int r0 = std::max(0, static_cast<int>(std::floor(cy - reach)));
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(cy + reach)));
  if (c0 > c1 || r0 > r1) return;
  const double inv = 1.0 / (2 * sigma * sigma);
  // Separable: exp(-(dx^2+dy^2)/2s^2) = ex(dx) ey(dy).
  double ex[256];
  const int nc = std::min(c1 - c0 + 1, 256);
  for (int c = 0; c < nc; ++c) ex[c] = std::exp(-(c0 + c - cx) * (c0 + c - cx) * inv);
  for (int r = r0; r <= r1; ++r) {
    const double ey = amplitude * std::exp(-(r - cy) * (r - cy) * inv);
    float* row = img.ptr<float>(r);
    for (int c = 0; c < nc; ++c) row[c0 + c] += static_cast<float>(ey * ex[c]);
  }
}

cv::Mat Renderer::RenderSignal(const std::vector<Grain>& grains, const FlightModel& model) const {
  cv::Mat img = background_.clone();
  const std::vector<GrainImage> ims = Project(grains);
  const double e = o_.camera.exposure_s;
  const double px = o_.camera.pixel_size_m;
  for (size_t i = 0; i < grains.size(); ++i) {
    const GrainImage& im = ims[i];
    if (im.brightness <= 0) continue;
    const Grain& g = grains[i];
    const double sigma = SpotSigmaPx(g.d_p);
    const double path_px = std::hypot(g.state.vx, g.state.vz) * e / px;
    const int k = SubSteps(path_px, StepSigma(g.d_p));
    const Acceleration a = model.Accelerate(g.state, g.d_p, g.gust_u, g.gust_w);
    const DiscTable* disc = disc_ ? &Disc(g.d_p) : nullptr;
    for (int j = 0; j < k; ++j) {
      // Midpoints of k equal sub-intervals of the exposure.
      const double tau = k == 1 ? 0.0 : e * ((j + 0.5) / k - 0.5);
      const double x = g.state.x + g.state.vx * tau + 0.5 * a.x * tau * tau;
      const double z = g.state.z + g.state.vz * tau + 0.5 * a.z * tau * tau;
      double cx, cy;
      ToImage(x, z, &cx, &cy);
      if (disc) {
        AddDisc(img, cx, cy, *disc, im.brightness / k);
      } else {
        AddSpot(img, cx, cy, sigma, im.brightness / k);
      }
    }
  }
  return img;
}

cv::Mat Renderer::Finish(const cv::Mat& signal, int frame) const {
  const int depth = o_.camera.bit_depth == 16 ? CV_16U : CV_8U;
  const float full = o_.camera.bit_depth == 16 ? 65535.0f : 255.0f;
  cv::Mat out(signal.size(), depth);
  // Standard normal variates for the whole frame, drawn in bulk by OpenCV's seeded generator
  // (deterministic for (seed, frame)); a per-thread buffer avoids a fresh 4 MB allocation per
  // frame.
  thread_local cv::Mat z;
  if (o_.noise.enabled) {
    z.create(signal.size(), CV_32F);
    cv::RNG rng(Mix(o_.seed, 1000 + static_cast<uint64_t>(frame)));
    rng.fill(z, cv::RNG::NORMAL, 0.0, 1.0);
  }
  const float read_var = static_cast<float>(std::pow(o_.optics.peak_intensity / o_.noise.snr, 2));
  const float inv_photons = static_cast<float>(1.0 / o_.noise.photons_at_full_scale);
  // Shot + read noise, then quantisation: round half up and saturate to [0, full]. The noise sd
  // of a row is computed into a buffer and square-rooted by OpenCV's vectorised cv::sqrt.
  cv::Mat sd_row(1, signal.cols, CV_32F);
  auto quantise = [&](auto* dst) {
    using T = std::remove_pointer_t<decltype(dst)>;
    float* sd = sd_row.ptr<float>(0);
    for (int r = 0; r < signal.rows; ++r) {
      const float* in = signal.ptr<float>(r);
      T* o = out.ptr<T>(r);
      if (o_.noise.enabled) {
        const float* zr = z.ptr<float>(r);
        for (int c = 0; c < signal.cols; ++c)
          sd[c] = std::max(in[c], 0.0f) * inv_photons + read_var;
        cv::sqrt(sd_row, sd_row);
        for (int c = 0; c < signal.cols; ++c) {
          const float q = std::min(std::max((in[c] + sd[c] * zr[c]) * full + 0.5f, 0.0f), full);
          o[c] = static_cast<T>(q);
        }
      } else {
        for (int c = 0; c < signal.cols; ++c) {
          o[c] = static_cast<T>(std::min(std::max(in[c] * full + 0.5f, 0.0f), full));
        }
      }
    }
    (void)dst;
  };
  if (depth == CV_8U) {
    quantise(static_cast<uint8_t*>(nullptr));
  } else {
    quantise(static_cast<uint16_t*>(nullptr));
  }
  return out;
}

}  // namespace splash::synth
