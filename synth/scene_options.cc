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

core::Status SceneOptions::Validate() const {
  using core::ErrorCode;
  SPLASH_RETURN_IF_ERROR(Positive(sand.d_m, "sand.d_m"));
  if (!(sand.d_spread >= 0 && sand.d_spread < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "sand.d_spread must be in [0, 1), got {}",
                      sand.d_spread);
  }
  if (sand.d_distribution != "uniform" && sand.d_distribution != "lognormal") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "sand.d_distribution must be \"uniform\" or \"lognormal\", got \"{}\"",
                      sand.d_distribution);
  }
  if (!(sand.d_sigma_log > 0 && sand.d_sigma_log <= 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "sand.d_sigma_log must be in (0, 1], got {}",
                      sand.d_sigma_log);
  }
  SPLASH_RETURN_IF_ERROR(Positive(sand.rho_f, "sand.rho_f"));
  if (!(sand.rho_p > sand.rho_f)) {
    return core::Fail(ErrorCode::kInvalidArgument, "sand.rho_p must exceed sand.rho_f, got {}",
                      sand.rho_p);
  }
  SPLASH_RETURN_IF_ERROR(Positive(sand.nu, "sand.nu"));
  SPLASH_RETURN_IF_ERROR(Positive(sand.g, "sand.g"));
  SPLASH_RETURN_IF_ERROR(NonNegative(wind.u_star, "wind.u_star"));
  SPLASH_RETURN_IF_ERROR(Positive(wind.kappa, "wind.kappa"));
  SPLASH_RETURN_IF_ERROR(NonNegative(wind.z0_m, "wind.z0_m"));
  SPLASH_RETURN_IF_ERROR(NonNegative(wind.turbulence, "wind.turbulence"));
  SPLASH_RETURN_IF_ERROR(NonNegative(launch.vy_ratio, "launch.vy_ratio"));
  SPLASH_RETURN_IF_ERROR(NonNegative(launch.grains_in_flight, "launch.grains_in_flight"));
  if (!(launch.grains_in_flight <= 1e9)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "launch.grains_in_flight must be at most 1e9, got {}",
                      launch.grains_in_flight);
  }
  SPLASH_RETURN_IF_ERROR(Positive(launch.speed_mean, "launch.speed_mean"));
  if (!(launch.angle_mean_deg > 0 && launch.angle_mean_deg < 90)) {
    return core::Fail(ErrorCode::kInvalidArgument, "launch.angle_mean_deg must be in (0, 90)");
  }
  SPLASH_RETURN_IF_ERROR(NonNegative(launch.angle_sd_deg, "launch.angle_sd_deg"));
  SPLASH_RETURN_IF_ERROR(Positive(camera.pixel_size_m, "camera.pixel_size_m"));
  if (camera.width_px < 8 || camera.height_px < 8 || camera.width_px > 16384 ||
      camera.height_px > 16384) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "camera.width_px and camera.height_px must be in [8, 16384], got {} x {}",
                      camera.width_px, camera.height_px);
  }
  SPLASH_RETURN_IF_ERROR(Positive(camera.frame_rate_hz, "camera.frame_rate_hz"));
  SPLASH_RETURN_IF_ERROR(NonNegative(camera.exposure_s, "camera.exposure_s"));
  if (camera.exposure_s > 1.0 / camera.frame_rate_hz) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "camera.exposure_s ({}) must not exceed the frame interval ({})",
                      camera.exposure_s, 1.0 / camera.frame_rate_hz);
  }
  const double bed_left = camera.bed_row_px;
  const double bed_right = camera.bed_row_px + camera.bed_tilt * (camera.width_px - 1);
  if (bed_left < 0 || bed_left > camera.height_px - 1 || bed_right < 0 ||
      bed_right > camera.height_px - 1) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "camera.bed_row_px: the bed line (rows {} to {}) must lie inside the image "
                      "(rows 0 to {})",
                      bed_left, bed_right, camera.height_px - 1);
  }
  if (camera.bit_depth != 8 && camera.bit_depth != 16) {
    return core::Fail(ErrorCode::kInvalidArgument, "camera.bit_depth must be 8 or 16, got {}",
                      camera.bit_depth);
  }
  if (camera.format != "png" && camera.format != "tiff") {
    return core::Fail(ErrorCode::kInvalidArgument, "camera.format must be png or tiff, got '{}'",
                      camera.format);
  }
  SPLASH_RETURN_IF_ERROR(NonNegative(optics.psf_sigma_px, "optics.psf_sigma_px"));
  SPLASH_RETURN_IF_ERROR(NonNegative(optics.spot_scale, "optics.spot_scale"));
  if (!(optics.psf_sigma_px > 0 || optics.spot_scale > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "optics.psf_sigma_px or optics.spot_scale must be > 0");
  }
  if (optics.grain_image != "gaussian" && optics.grain_image != "disc") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "optics.grain_image must be \"gaussian\" or \"disc\", got \"{}\"",
                      optics.grain_image);
  }
  SPLASH_RETURN_IF_ERROR(Positive(optics.disc_scale, "optics.disc_scale"));
  SPLASH_RETURN_IF_ERROR(Positive(optics.peak_intensity, "optics.peak_intensity"));
  SPLASH_RETURN_IF_ERROR(Positive(optics.sheet_sigma_m, "optics.sheet_sigma_m"));
  SPLASH_RETURN_IF_ERROR(Positive(optics.sheet_cutoff, "optics.sheet_cutoff"));
  SPLASH_RETURN_IF_ERROR(NonNegative(optics.reflectivity_sd, "optics.reflectivity_sd"));
  SPLASH_RETURN_IF_ERROR(NonNegative(background.level, "background.level"));
  SPLASH_RETURN_IF_ERROR(
      NonNegative(background.illumination_variation, "background.illumination_variation"));
  SPLASH_RETURN_IF_ERROR(NonNegative(background.bed_brightness, "background.bed_brightness"));
  SPLASH_RETURN_IF_ERROR(NonNegative(background.bed_texture, "background.bed_texture"));
  if (background.reflections < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.reflections must be >= 0");
  }
  SPLASH_RETURN_IF_ERROR(Positive(noise.snr, "noise.snr"));
  SPLASH_RETURN_IF_ERROR(Positive(noise.photons_at_full_scale, "noise.photons_at_full_scale"));
  if (frames < 1) {
    return core::Fail(ErrorCode::kInvalidArgument, "frames must be >= 1, got {}", frames);
  }
  SPLASH_RETURN_IF_ERROR(NonNegative(spinup_s, "spinup_s"));
  SPLASH_RETURN_IF_ERROR(NonNegative(dt_s, "dt_s"));
  return core::Ok();
}

}  // namespace splash::synth
