#include "synth/scene_options.h"

#include <gtest/gtest.h>

#include <string>

#include "core/error.h"

namespace splash::synth {
namespace {

TEST(SynthTest, InvalidParametersNameTheField) {
  SceneOptions o;
  o.camera.frame_rate_hz = -1;
  EXPECT_NE(o.Validate().error().message.find("camera.frame_rate_hz must be > 0"),
            std::string::npos);
  o = SceneOptions();
  o.optics.sheet_sigma_m = -1e-3;
  EXPECT_NE(o.Validate().error().message.find("optics.sheet_sigma_m"), std::string::npos);
  o = SceneOptions();
  o.camera.bed_row_px = 600;
  EXPECT_NE(o.Validate().error().message.find("camera.bed_row_px"), std::string::npos);
  EXPECT_EQ(core::ExitCodeFor(o.Validate().error()), 2);
}

// Each section checks its own fields and names them by their config key; the scene reports the
// first bad field in the order of its sections, then its own fields.
TEST(SceneOptionsTest, EachSectionValidatesItsOwnFields) {
  EXPECT_TRUE(SceneOptions().Validate());
  SandOptions sand;
  sand.rho_p = 1;
  EXPECT_NE(sand.Validate().error().message.find("sand.rho_p must exceed sand.rho_f"),
            std::string::npos);
  WindOptions wind;
  wind.kappa = 0;
  EXPECT_NE(wind.Validate().error().message.find("wind.kappa must be > 0"), std::string::npos);
  LaunchOptions launch;
  launch.angle_mean_deg = 90;
  EXPECT_NE(launch.Validate().error().message.find("launch.angle_mean_deg"), std::string::npos);
  CameraOptions camera;
  camera.exposure_s = 1;
  EXPECT_NE(camera.Validate().error().message.find("camera.exposure_s"), std::string::npos);
  OpticsOptions optics;
  optics.grain_image = "square";
  EXPECT_NE(optics.Validate().error().message.find("optics.grain_image"), std::string::npos);
  BackgroundOptions background;
  background.reflections = -1;
  EXPECT_NE(background.Validate().error().message.find("background.reflections"),
            std::string::npos);
  NoiseOptions noise;
  noise.snr = 0;
  EXPECT_NE(noise.Validate().error().message.find("noise.snr"), std::string::npos);

  SceneOptions o;
  o.noise = noise;
  o.wind = wind;
  o.frames = 0;
  EXPECT_NE(o.Validate().error().message.find("wind.kappa"), std::string::npos);
  o.wind = WindOptions();
  EXPECT_NE(o.Validate().error().message.find("noise.snr"), std::string::npos);
  o.noise = NoiseOptions();
  EXPECT_NE(o.Validate().error().message.find("frames must be >= 1"), std::string::npos);
  EXPECT_EQ(o.Validate().error().code, core::ErrorCode::kInvalidArgument);
}

}  // namespace
}  // namespace splash::synth
