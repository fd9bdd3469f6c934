#include "core/calibration_file.h"

#include <cmath>

#include "core/atomic_file.h"
#include "core/config_file.h"

namespace splash::core {

Status CameraCalibration::Validate() const {
  auto positive = [](double v, const char* f) -> Status {
    if (!(v > 0) || !std::isfinite(v)) {
      return Fail(ErrorCode::kInvalidArgument, "calibration.{} must be > 0, got {}", f, v);
    }
    return Ok();
  };
  SPLASH_RETURN_IF_ERROR(positive(pixel_size_m, "pixel_size_m"));
  SPLASH_RETURN_IF_ERROR(positive(frame_rate_hz, "frame_rate_hz"));
  SPLASH_RETURN_IF_ERROR(positive(d_m, "d_m"));
  SPLASH_RETURN_IF_ERROR(positive(g, "g"));
  SPLASH_RETURN_IF_ERROR(positive(rho_f, "rho_f"));
  if (!(rho_p > rho_f)) {
    return Fail(ErrorCode::kInvalidArgument, "calibration.rho_p must exceed rho_f");
  }
  if (!(exposure_s >= 0) || !std::isfinite(exposure_s)) {
    return Fail(ErrorCode::kInvalidArgument, "calibration.exposure_s must be >= 0, got {}",
                exposure_s);
  }
  if (exposure_s > 1.0 / frame_rate_hz * (1 + 1e-9)) {
    return Fail(ErrorCode::kInvalidArgument,
                "calibration.exposure_s = {} s is longer than the frame interval 1 / "
                "frame_rate_hz = {} s",
                exposure_s, 1.0 / frame_rate_hz);
  }
  if (flow_direction != "+x" && flow_direction != "-x") {
    return Fail(ErrorCode::kInvalidArgument,
                "calibration.flow_direction must be \"+x\" or \"-x\", got \"{}\"", flow_direction);
  }
  if (up != "-y" && up != "+y") {
    return Fail(ErrorCode::kInvalidArgument, "calibration.up must be \"-y\" or \"+y\", got \"{}\"",
                up);
  }
  return Ok();
}

Calibration CameraCalibration::ToSamplesCalibration() const {
  Calibration c;
  c.unit_system = "SI";
  c.d = d_m;
  c.rho_p = rho_p;
  c.rho_f = rho_f;
  c.g = g;
  c.frame_rate = frame_rate_hz;
  return c;
}

Status WriteCalibrationFile(const std::filesystem::path& path, const CameraCalibration& c,
                            const std::string& provenance_comment) {
  SPLASH_RETURN_IF_ERROR(c.Validate());
  std::string s = "# splash camera calibration (docs/formats/calibration.md), SI units\n# ";
  for (char ch : provenance_comment) {
    s.push_back(ch);
    if (ch == '\n') s += "# ";
  }
  s += "\n\n[calibration]\n";
  s += fmt::format("pixel_size_m = {}\nframe_rate_hz = {}\nexposure_s = {}\n", c.pixel_size_m,
                   c.frame_rate_hz, c.exposure_s);
  s += fmt::format("width_px = {}\nheight_px = {}\n", c.width_px, c.height_px);
  s += fmt::format("flow_direction = \"{}\"\nup = \"{}\"\n", c.flow_direction, c.up);
  s += fmt::format("bed_row_px = {}\nbed_tilt = {}\n", c.bed_row_px, c.bed_tilt);
  s += fmt::format("d_m = {}\nrho_p = {}\nrho_f = {}\ng = {}\nu_star = {}\n", c.d_m, c.rho_p,
                   c.rho_f, c.g, c.u_star);
  return WriteTextAtomically(path, s);
}

Result<CameraCalibration> ReadCalibrationFile(const std::filesystem::path& path) {
  auto cf = ConfigFile::Load(path);
  if (!cf) return tl::unexpected(cf.error());
  CameraCalibration c;
  const std::string p = "calibration.";
  // Keys the physics needs: required, none filled in silently.
  for (auto [key, dst] :
       {std::pair{"pixel_size_m", &c.pixel_size_m}, std::pair{"frame_rate_hz", &c.frame_rate_hz},
        std::pair{"exposure_s", &c.exposure_s}, std::pair{"d_m", &c.d_m},
        std::pair{"rho_p", &c.rho_p}, std::pair{"rho_f", &c.rho_f}, std::pair{"g", &c.g}}) {
    if (!cf->Has(p + key)) {
      return Fail(ErrorCode::kConfig,
                  "{}: required key calibration.{} is missing (docs/formats/calibration.md; "
                  "without a calibration, `splash track` tracks in pixels)",
                  path.string(), key);
    }
    SPLASH_RETURN_IF_ERROR(cf->Get(p + key, dst));
  }
  // Keys with a documented default: each one left out is recorded (and reported by the caller).
  auto optional = [&](const char* key, auto* dst, const std::string& what) -> Status {
    if (!cf->Has(p + key)) {
      c.defaulted.push_back(fmt::format("calibration.{} = {}", key, what));
      return Ok();
    }
    return cf->Get(p + key, dst);
  };
  SPLASH_RETURN_IF_ERROR(optional("width_px", &c.width_px, "0 (frame width not checked)"));
  SPLASH_RETURN_IF_ERROR(optional("height_px", &c.height_px, "0 (frame height not checked)"));
  SPLASH_RETURN_IF_ERROR(
      optional("flow_direction", &c.flow_direction, "\"+x\" (downstream to the right)"));
  SPLASH_RETURN_IF_ERROR(optional("up", &c.up, "\"-y\" (up towards row 0)"));
  SPLASH_RETURN_IF_ERROR(optional("u_star", &c.u_star, "0 (unknown)"));
  // The bed line: both keys, or neither (then both are estimated from the images). A bed row
  // without its tilt would shift heights across the image.
  const bool has_row = cf->Has(p + "bed_row_px"), has_tilt = cf->Has(p + "bed_tilt");
  SPLASH_RETURN_IF_ERROR(cf->Get(p + "bed_row_px", &c.bed_row_px));
  SPLASH_RETURN_IF_ERROR(cf->Get(p + "bed_tilt", &c.bed_tilt));
  if (has_row && c.bed_row_px >= 0 && !has_tilt) {
    return Fail(ErrorCode::kConfig,
                "{}: calibration.bed_row_px is given but calibration.bed_tilt is missing "
                "(give both, 0 for a level bed, or neither to estimate the bed line)",
                path.string());
  }
  if (!has_row) c.defaulted.push_back("calibration.bed_row_px = -1 (estimated from the images)");
  SPLASH_RETURN_IF_ERROR(cf->CheckNoUnknownKeys());
  SPLASH_RETURN_IF_ERROR(
      c.Validate().map_error([&](const Error& e) { return e.WithContext(path.string()); }));
  return c;
}

}  // namespace splash::core
