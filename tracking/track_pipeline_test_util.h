// Test helpers of the track pipeline's tests (track_pipeline_test.cc,
// track_pipeline_pixel_test.cc): a fresh temporary folder, a small fine-sand scene and its rendered
// recording.
#pragma once

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>

#include "core/calibration_file.h"
#include "core/provenance.h"
#include "synth/scene_options.h"
#include "synth/synth.h"

namespace splash::tracking::testing {

inline std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("splash_track_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

inline synth::SceneOptions FineSmall(uint64_t seed) {
  synth::SceneOptions o;  // fine sand, 60 um/px, 2 kHz (data_samples/synth_fine.toml, smaller)
  o.camera.pixel_size_m = 60e-6;
  o.camera.width_px = 320;
  o.camera.height_px = 200;
  o.camera.bed_row_px = 180;
  o.camera.bed_tilt = 0.004;
  o.camera.exposure_s = 50e-6;
  o.wind.u_star = 0.35;
  o.launch.grains_in_flight = 150;
  o.frames = 60;
  o.seed = seed;
  return o;
}

// A rendered synthetic recording in TempDir(name) / "rec" and its calibration (nullopt, with a
// test failure, when either step fails).
struct Recording {
  std::filesystem::path dir, frames;
  core::CameraCalibration cal;
};
inline std::optional<Recording> Render(const synth::SceneOptions& o, const std::string& name) {
  Recording r;
  r.dir = TempDir(name);
  r.frames = r.dir / "rec" / "frames";
  auto s = synth::RunSynth(o, r.dir / "rec", core::Provenance::Current("test", ""));
  EXPECT_TRUE(s) << s.error().message;
  if (!s) return std::nullopt;
  auto cal = core::ReadCalibrationFile(r.dir / "rec" / "calibration.toml");
  EXPECT_TRUE(cal) << cal.error().message;
  if (!cal) return std::nullopt;
  r.cal = *cal;
  return r;
}

}  // namespace splash::tracking::testing
