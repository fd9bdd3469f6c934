// The camera calibration file (`calibration.toml`) that `splash synth` writes and `splash track`
// reads (docs/formats/calibration.md): pixel size, frame rate, exposure, image size, flow
// direction and which way is up, the bed surface line, the sand (d, rho_p, rho_f, g) and u*.
// SI units. Unknown keys are an error naming the key and line. pixel_size_m, frame_rate_hz,
// exposure_s, d_m, rho_p, rho_f and g are required (kConfig naming the key when missing); the
// other keys have documented defaults, and every default used is listed in `defaulted`, which
// `splash track` prints and stores in its summary. Value type.
//
// In core/ because it is the contract between the two sides of a recording: synth/ writes it
// with the frames it renders; `splash track` and `splash compare` (tools/) read it and hand it to
// tracking/ with frames from a camera or from synth/.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/samples.h"

namespace splash::core {

struct CameraCalibration {
  double pixel_size_m = 0;
  double frame_rate_hz = 0;
  double exposure_s = 0;
  int width_px = 0;
  int height_px = 0;
  std::string flow_direction = "+x";  // downstream is +x (columns to the right) or "-x"
  std::string up = "-y";              // up is -y (towards row 0) or "+y"
  double bed_row_px = -1;             // bed surface row at x_px = 0; < 0: unknown (estimate it)
  double bed_tilt = 0;                // rows per column
  double d_m = 0, rho_p = 2650, rho_f = 1.2, g = 9.81;
  double u_star = 0;                   // m/s (0: unknown)
  std::vector<std::string> defaulted;  // "calibration.key = value (why)" for each default used

  Status Validate() const;
  Calibration ToSamplesCalibration() const;  // SI samples calibration
};

Status WriteCalibrationFile(const std::filesystem::path& path, const CameraCalibration& c,
                            const std::string& provenance_comment);
Result<CameraCalibration> ReadCalibrationFile(const std::filesystem::path& path);

}  // namespace splash::core
