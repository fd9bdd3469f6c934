#include "synth/scene_options.h"

#include <algorithm>
#include <cmath>

namespace splash::synth {
namespace {

core::Status Positive(double v, const char* field) {
  if (!(v > 0) || !std::isfinite(v)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "{} must be > 0, got {}", field, v);
  }
  return core::Ok();
}

core::Status NonNegative(double v, const char* field) {
  if (!(v >= 0) || !std::isfinite(v)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "{} must be >= 0, got {}", field, v);
  }
  return core::Ok();
}

}  // namespace

double SceneOptions::step() const {
  if (dt_s > 0) return dt_s;
  // Grains respond to drag on ~0.1 s (230 um) and frames are ~1 ms apart: RK4 with a tenth of a
  // frame interval (at most 0.1 ms) is accurate to far below a pixel. Streaks use the analytic
  // second-order expansion over the exposure, so the step need not resolve it.
  return std::min(0.1 / camera.frame_rate_hz, 1e-4);
}

core::Status SandOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(Positive(d_m, "sand.d_m"));
  if (!(d_spread >= 0 && d_spread < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "sand.d_spread must be in [0, 1), got {}",
                      d_spread);
  }
  if (d_distribution != "uniform" && d_distribution != "lognormal") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "sand.d_distribution must be \"uniform\" or \"lognormal\", got \"{}\"",
                      d_distribution);
  }
  if (!(d_sigma_log > 0 && d_sigma_log <= 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "sand.d_sigma_log must be in (0, 1], got {}",
                      d_sigma_log);
  }
  SPLASH_RETURN_IF_ERROR(Positive(rho_f, "sand.rho_f"));
  if (!(rho_p > rho_f)) {
    return core::Fail(ErrorCode::kInvalidArgument, "sand.rho_p must exceed sand.rho_f, got {}",
                      rho_p);
  }
  SPLASH_RETURN_IF_ERROR(Positive(nu, "sand.nu"));
  SPLASH_RETURN_IF_ERROR(Positive(g, "sand.g"));
  return core::Ok();
}

core::Status WindOptions::Validate() const {
  SPLASH_RETURN_IF_ERROR(NonNegative(u_star, "wind.u_star"));
  SPLASH_RETURN_IF_ERROR(Positive(kappa, "wind.kappa"));
  SPLASH_RETURN_IF_ERROR(NonNegative(z0_m, "wind.z0_m"));
  SPLASH_RETURN_IF_ERROR(NonNegative(turbulence, "wind.turbulence"));
  return core::Ok();
}

core::Status LaunchOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(NonNegative(vy_ratio, "launch.vy_ratio"));
  SPLASH_RETURN_IF_ERROR(NonNegative(grains_in_flight, "launch.grains_in_flight"));
  if (!(grains_in_flight <= 1e9)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "launch.grains_in_flight must be at most 1e9, got {}", grains_in_flight);
  }
  SPLASH_RETURN_IF_ERROR(Positive(speed_mean, "launch.speed_mean"));
  if (!(angle_mean_deg > 0 && angle_mean_deg < 90)) {
    return core::Fail(ErrorCode::kInvalidArgument, "launch.angle_mean_deg must be in (0, 90)");
  }
  SPLASH_RETURN_IF_ERROR(NonNegative(angle_sd_deg, "launch.angle_sd_deg"));
  return core::Ok();
}

core::Status CameraOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(Positive(pixel_size_m, "camera.pixel_size_m"));
  if (width_px < 8 || height_px < 8 || width_px > 16384 || height_px > 16384) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "camera.width_px and camera.height_px must be in [8, 16384], got {} x {}",
                      width_px, height_px);
  }
  SPLASH_RETURN_IF_ERROR(Positive(frame_rate_hz, "camera.frame_rate_hz"));
  SPLASH_RETURN_IF_ERROR(NonNegative(exposure_s, "camera.exposure_s"));
  if (exposure_s > 1.0 / frame_rate_hz) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "camera.exposure_s ({}) must not exceed the frame interval ({})", exposure_s,
                      1.0 / frame_rate_hz);
  }
  const double bed_left = bed_row_px;
  const double bed_right = bed_row_px + bed_tilt * (width_px - 1);
  if (bed_left < 0 || bed_left > height_px - 1 || bed_right < 0 || bed_right > height_px - 1) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "camera.bed_row_px: the bed line (rows {} to {}) must lie inside the image "
                      "(rows 0 to {})",
                      bed_left, bed_right, height_px - 1);
  }
  if (bit_depth != 8 && bit_depth != 16) {
    return core::Fail(ErrorCode::kInvalidArgument, "camera.bit_depth must be 8 or 16, got {}",
                      bit_depth);
  }
  if (format != "png" && format != "tiff") {
    return core::Fail(ErrorCode::kInvalidArgument, "camera.format must be png or tiff, got '{}'",
                      format);
  }
  return core::Ok();
}

core::Status OpticsOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(NonNegative(psf_sigma_px, "optics.psf_sigma_px"));
  SPLASH_RETURN_IF_ERROR(NonNegative(spot_scale, "optics.spot_scale"));
  if (!(psf_sigma_px > 0 || spot_scale > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "optics.psf_sigma_px or optics.spot_scale must be > 0");
  }
  if (grain_image != "gaussian" && grain_image != "disc") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "optics.grain_image must be \"gaussian\" or \"disc\", got \"{}\"",
                      grain_image);
  }
  SPLASH_RETURN_IF_ERROR(Positive(disc_scale, "optics.disc_scale"));
  SPLASH_RETURN_IF_ERROR(Positive(peak_intensity, "optics.peak_intensity"));
  SPLASH_RETURN_IF_ERROR(Positive(sheet_sigma_m, "optics.sheet_sigma_m"));
  SPLASH_RETURN_IF_ERROR(Positive(sheet_cutoff, "optics.sheet_cutoff"));
  SPLASH_RETURN_IF_ERROR(NonNegative(reflectivity_sd, "optics.reflectivity_sd"));
  return core::Ok();
}

core::Status BackgroundOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(NonNegative(level, "background.level"));
  SPLASH_RETURN_IF_ERROR(NonNegative(illumination_variation, "background.illumination_variation"));
  SPLASH_RETURN_IF_ERROR(NonNegative(bed_brightness, "background.bed_brightness"));
  SPLASH_RETURN_IF_ERROR(NonNegative(bed_texture, "background.bed_texture"));
  if (reflections < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.reflections must be >= 0");
  }
  return core::Ok();
}

core::Status NoiseOptions::Validate() const {
  SPLASH_RETURN_IF_ERROR(Positive(snr, "noise.snr"));
  SPLASH_RETURN_IF_ERROR(Positive(photons_at_full_scale, "noise.photons_at_full_scale"));
  return core::Ok();
}

core::Status SceneOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(sand.Validate());
  SPLASH_RETURN_IF_ERROR(wind.Validate());
  SPLASH_RETURN_IF_ERROR(launch.Validate());
  SPLASH_RETURN_IF_ERROR(camera.Validate());
  SPLASH_RETURN_IF_ERROR(optics.Validate());
  SPLASH_RETURN_IF_ERROR(background.Validate());
  SPLASH_RETURN_IF_ERROR(noise.Validate());
  if (frames < 1) {
    return core::Fail(ErrorCode::kInvalidArgument, "frames must be >= 1, got {}", frames);
  }
  SPLASH_RETURN_IF_ERROR(NonNegative(spinup_s, "spinup_s"));
  SPLASH_RETURN_IF_ERROR(NonNegative(dt_s, "dt_s"));
  return core::Ok();
}

}  // namespace splash::synth
