#include "tracking/selection.h"

#include <algorithm>
#include <cmath>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/table.h"
#include "tracking/spot_models.h"

namespace splash::tracking {

using core::ErrorCode;

core::Status SelectionOptions::Validate() const {
  if (!(per_frame >= 0) || per_frame > 1000) {
    return core::Fail(ErrorCode::kInvalidArgument, "selection.per_frame must be in [0, 1000]");
  }
  if (lifetime_frames < 3) {
    return core::Fail(ErrorCode::kInvalidArgument, "selection.lifetime_frames must be >= 3");
  }
  if (!(z_min_d >= 0) || !(z_max_d > z_min_d)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "selection.z_min_d must be >= 0 and below selection.z_max_d");
  }
  if (!(velocity_margin >= 0) || !(flux_margin >= 1)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "selection.velocity_margin must be >= 0 and selection.flux_margin >= 1");
  }
  if (!(match_px > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "selection.match_px must be > 0");
  }
  return core::Ok();
}

namespace {
double Quantile(std::vector<double> v, double q) {
  const size_t k = std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5));
  std::nth_element(v.begin(), v.begin() + k, v.end());
  return v[k];
}
}  // namespace

core::Result<InjectionBox> InjectionBoxOf(const core::SamplesFile& samples, double z_lo_d,
                                          double z_hi_d, const SelectionOptions& o) {
  auto cols = core::ReadFluxSamples(samples, "the selection");
  if (!cols) return tl::unexpected(cols.error());
  const auto& [z, vx, vz, flux, d] = *cols;
  std::vector<double> bx, bz, bf;
  for (size_t i = 0; i < z.size(); ++i) {
    const double zd = z[i] / d;
    if (!(zd > z_lo_d && zd < z_hi_d) || !std::isfinite(vx[i]) || !std::isfinite(vz[i]) ||
        !(flux->values[i] > 0)) {
      continue;
    }
    bx.push_back(vx[i]);
    bz.push_back(std::fabs(vz[i]));
    bf.push_back(flux->values[i]);
  }
  if (bx.size() < 20) {
    return core::Fail(ErrorCode::kData,
                      "{} samples with a flux in the window {} < z/d < {}: too few to set the "
                      "injection's velocity and flux range (at least 20)",
                      bx.size(), z_lo_d, z_hi_d);
  }
  InjectionBox b;
  const double lo = Quantile(bx, 0.005), hi = Quantile(bx, 0.995);
  const double span = hi - lo;
  b.vx_lo = lo - o.velocity_margin * span;
  b.vx_hi = hi + o.velocity_margin * span;
  b.vz_max = (1 + o.velocity_margin) * Quantile(bz, 0.995);
  b.flux_lo = Quantile(bf, 0.01) / o.flux_margin;
  b.flux_hi = Quantile(bf, 0.99) * o.flux_margin;
  return b;
}

Injector::Injector(const SelectionOptions& o, const InjectionBox& box,
                   const core::CameraCalibration& cal, double spot_sigma_px, bool flat,
                   double full_scale)
    : o_(o),
      box_(box),
      cal_(cal),
      sigma_(flat ? spot_sigma_px / std::sqrt(2.0) : spot_sigma_px),
      full_scale_(full_scale > 0 ? full_scale : 1.0),
      flat_(flat),
      rng_(o.seed) {}

void Injector::Draw(cv::Mat& img, double x, double y, double vx_px, double vy_px,
                    double flux_fs) const {
  // The streak drawn during the exposure, centred on the frame time.
  const double e = cal_.exposure_s * cal_.frame_rate_hz;  // frames
  const double len = std::hypot(vx_px, vy_px) * e;
  const double theta = std::atan2(vy_px, vx_px);
  const int reach = static_cast<int>(std::ceil(0.5 * len + 4 * sigma_ + (flat_ ? sigma_ : 0)));
  const int c0 = std::max(0, static_cast<int>(std::floor(x)) - reach);
  const int c1 = std::min(img.cols - 1, static_cast<int>(std::ceil(x)) + reach);
  const int r0 = std::max(0, static_cast<int>(std::floor(y)) - reach);
  const int r1 = std::min(img.rows - 1, static_cast<int>(std::ceil(y)) + reach);
  if (c0 > c1 || r0 > r1) return;
  std::vector<StreakPixel> px;
  for (int r = r0; r <= r1; ++r) {
    for (int c = c0; c <= c1; ++c)
      px.push_back({static_cast<double>(c), static_cast<double>(r), 0});
  }
  std::vector<double> v(px.size());
  // Amplitudes for the flux: a streak of length L integrates to A sqrt(2 pi) s L, a spot (the
  // limit L -> 0, drawn below 0.05 px as the spot itself) to 2 pi s^2 A; the flat streak at its
  // widest offset to the same (its two halves carry A / 2 each).
  if (len < 0.05) {
    const double a = flux_fs / (2 * M_PI * sigma_ * sigma_);
    for (size_t i = 0; i < px.size(); ++i) {
      const double dx = px[i].x - x, dy = px[i].y - y;
      double r2 = dx * dx + dy * dy;
      if (flat_) {  // two half spots at +-s across (the flat model at L = 0, axis along x)
        const double g1 =
            std::exp(-((dy - sigma_) * (dy - sigma_) + dx * dx) / (2 * sigma_ * sigma_));
        const double g2 =
            std::exp(-((dy + sigma_) * (dy + sigma_) + dx * dx) / (2 * sigma_ * sigma_));
        v[i] = 0.5 * a * (g1 + g2);
      } else {
        v[i] = a * std::exp(-r2 / (2 * sigma_ * sigma_));
      }
    }
  } else {
    const double a = flux_fs / (std::sqrt(2 * M_PI) * sigma_ * len);
    if (flat_) {
      const double p[8] = {x, y, a, sigma_, len, theta, 0.0, M_PI};
      const FlatStreakCost model(&px);
      model(p, v.data(), nullptr);  // residuals of a zero image: the model itself
    } else {
      const double p[7] = {x, y, a, sigma_, len, theta, 0.0};
      const GaussianStreakCost model(&px);
      model(p, v.data(), nullptr);
    }
  }
  for (size_t i = 0; i < px.size(); ++i) {
    img.at<float>(static_cast<int>(px[i].y), static_cast<int>(px[i].x)) += static_cast<float>(v[i]);
  }
}

void Injector::Inject(int frame, cv::Mat& img) {
  const double fps = cal_.frame_rate_hz, pix = cal_.pixel_size_m, d = cal_.d_m;
  const double g_red = cal_.ToSamplesCalibration().g_reduced();
  const double sx = cal_.flow_direction == "+x" ? 1 : -1;  // image x per streamwise x
  const double sy = cal_.up == "-y" ? -1 : 1;              // image y per height
  // Births: Poisson with mean per_frame / lifetime, so that per_frame are in view on average.
  std::poisson_distribution<int> births(o_.per_frame / o_.lifetime_frames);
  std::uniform_real_distribution<double> u(0, 1);
  const int n = births(rng_);
  for (int k = 0; k < n; ++k) {
    Grain g;
    g.id = next_id_++;
    g.birth = frame;
    g.x_mid = u(rng_) * (img.cols - 1);
    g.z_mid = (o_.z_min_d + (o_.z_max_d - o_.z_min_d) * u(rng_)) * d;
    g.vx = box_.vx_lo + (box_.vx_hi - box_.vx_lo) * u(rng_);
    g.vz_mid = box_.vz_max * (2 * u(rng_) - 1);
    g.flux = box_.flux_lo * std::pow(box_.flux_hi / box_.flux_lo, u(rng_));
    live_.push_back(g);
  }
  std::vector<Grain> still;
  for (const Grain& g : live_) {
    const int age = frame - g.birth;
    if (age >= o_.lifetime_frames) continue;
    still.push_back(g);
    const double t = (age - 0.5 * (o_.lifetime_frames - 1)) / fps;  // s from mid-life
    const double z = g.z_mid + g.vz_mid * t - 0.5 * g_red * t * t;
    const double vz = g.vz_mid - g_red * t;
    const double x_px = g.x_mid + sx * g.vx * t / pix;
    const double bed = cal_.bed_row_px + cal_.bed_tilt * x_px;
    const double y_px = bed + sy * z / pix;
    if (x_px < 0 || x_px > img.cols - 1 || y_px < 0 || y_px > img.rows - 1) continue;
    // Image velocity, px/frame (the bed's tilt enters the height, as ToSi's inverse).
    const double vx_px = sx * g.vx / (pix * fps);
    const double vy_px = sy * vz / (pix * fps) + cal_.bed_tilt * vx_px;
    Draw(img, x_px, y_px, vx_px, vy_px, g.flux / full_scale_);
    points_.push_back({g.id, frame, x_px, y_px, z, g.vx, vz, g.flux, false});
  }
  live_ = std::move(still);
}

long MatchInjected(const core::SamplesFile& samples, const core::CameraCalibration& cal,
                   double match_px, std::vector<InjectedPoint>* points) {
  const core::Table& t = samples.table;
  const auto& frame = t.Get("frame").values;
  const auto& x = t.Get("x").values;
  const auto& z = t.Get("z").values;
  const core::Column* flux = t.Find("flux");
  // Samples by frame.
  std::vector<size_t> order(frame.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](size_t a, size_t b) { return frame[a] < frame[b]; });
  const double sx = cal.flow_direction == "+x" ? 1 : -1;
  const double r = match_px * cal.pixel_size_m;
  long found = 0;
  for (InjectedPoint& p : *points) {
    const double px = sx * p.x_px * cal.pixel_size_m;  // the samples' x of this image column
    auto lo = std::lower_bound(order.begin(), order.end(), p.frame,
                               [&](size_t i, int f) { return frame[i] < f; });
    p.found = false;
    for (auto it = lo; it != order.end() && frame[*it] == p.frame; ++it) {
      if (std::hypot(x[*it] - px, z[*it] - p.z) < r) {
        p.found = true;
        if (flux) p.measured_flux = flux->values[*it];
        break;
      }
    }
    found += p.found;
  }
  return found;
}

core::Status WriteSelectionFile(const std::filesystem::path& path,
                                const std::vector<InjectedPoint>& points,
                                const core::CameraCalibration& cal, const InjectionBox& box,
                                const SelectionOptions& o, const core::Provenance& prov) {
  core::Table t;
  auto& grain = t.AddColumn("grain", "1", true);
  auto& frame = t.AddColumn("frame", "frame", true);
  auto& xp = t.AddColumn("x_px", "px");
  auto& yp = t.AddColumn("y_px", "px");
  auto& z = t.AddColumn("z", "m");
  auto& zd = t.AddColumn("z_over_d", "1");
  auto& vx = t.AddColumn("vx", "m/s");
  auto& vz = t.AddColumn("vz", "m/s");
  auto& flux = t.AddColumn("flux", "counts");
  auto& found = t.AddColumn("found", "1", true);
  auto& measured = t.AddColumn("measured_flux", "counts");
  for (const InjectedPoint& p : points) {
    grain.values.push_back(static_cast<double>(p.grain));
    frame.values.push_back(p.frame);
    xp.values.push_back(p.x_px);
    yp.values.push_back(p.y_px);
    z.values.push_back(p.z);
    zd.values.push_back(p.z / cal.d_m);
    vx.values.push_back(p.vx);
    vz.values.push_back(p.vz);
    flux.values.push_back(p.flux);
    found.values.push_back(p.found ? 1 : 0);
    measured.values.push_back(p.measured_flux);
  }
  return core::WriteAtomically(path, [&](const std::filesystem::path& tmp) -> core::Status {
    auto f = core::H5File::Create(tmp);
    if (!f) return tl::unexpected(f.error());
    core::H5Group& root = f->root();
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("splash_format", "selection"));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("splash_format_version", int64_t{1}));
    SPLASH_RETURN_IF_ERROR(root.WriteTable("injected", t));
    for (const auto& [name, value] :
         std::vector<std::pair<std::string, double>>{{"vx_lo_m_s", box.vx_lo},
                                                     {"vx_hi_m_s", box.vx_hi},
                                                     {"vz_max_m_s", box.vz_max},
                                                     {"flux_lo_counts", box.flux_lo},
                                                     {"flux_hi_counts", box.flux_hi},
                                                     {"per_frame", o.per_frame},
                                                     {"lifetime_frames", 1.0 * o.lifetime_frames},
                                                     {"z_min_d", o.z_min_d},
                                                     {"z_max_d", o.z_max_d},
                                                     {"match_px", o.match_px},
                                                     {"seed", static_cast<double>(o.seed)}}) {
      SPLASH_RETURN_IF_ERROR(root.SetAttribute(name, value));
    }
    SPLASH_RETURN_IF_ERROR(core::WriteCalibrationGroup(root, cal.ToSamplesCalibration()));
    SPLASH_RETURN_IF_ERROR(core::WriteProvenance(root, prov));
    return f->Close();
  });
}

}  // namespace splash::tracking
