#include "core/calibration_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace splash::core {
namespace {

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("splash_calibration_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// What WriteCalibrationFile writes, ReadCalibrationFile reads back field for field (the file is
// how `splash synth` hands its camera to `splash track`), with no default used.
TEST(CalibrationFileTest, WrittenFileReadsBackExactly) {
  CameraCalibration c;
  c.pixel_size_m = 6e-5;
  c.frame_rate_hz = 2000;
  c.exposure_s = 5e-5;
  c.width_px = 512;
  c.height_px = 256;
  c.flow_direction = "-x";
  c.up = "+y";
  c.bed_row_px = 230.25;
  c.bed_tilt = 0.005;
  c.d_m = 2.3e-4;
  c.rho_p = 2650;
  c.rho_f = 1.2;
  c.g = 9.81;
  c.u_star = 0.35;
  const auto path = TempDir("round_trip") / "calibration.toml";
  ASSERT_TRUE(WriteCalibrationFile(path, c, "git_revision: test\ncommand_line: none"));
  auto r = ReadCalibrationFile(path);
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->pixel_size_m, c.pixel_size_m);
  EXPECT_EQ(r->frame_rate_hz, c.frame_rate_hz);
  EXPECT_EQ(r->exposure_s, c.exposure_s);
  EXPECT_EQ(r->width_px, c.width_px);
  EXPECT_EQ(r->height_px, c.height_px);
  EXPECT_EQ(r->flow_direction, c.flow_direction);
  EXPECT_EQ(r->up, c.up);
  EXPECT_EQ(r->bed_row_px, c.bed_row_px);
  EXPECT_EQ(r->bed_tilt, c.bed_tilt);
  EXPECT_EQ(r->d_m, c.d_m);
  EXPECT_EQ(r->rho_p, c.rho_p);
  EXPECT_EQ(r->rho_f, c.rho_f);
  EXPECT_EQ(r->g, c.g);
  EXPECT_EQ(r->u_star, c.u_star);
  EXPECT_TRUE(r->defaulted.empty());

  c.rho_p = 1;  // below rho_f: refused before anything is written
  const auto invalid = TempDir("invalid") / "calibration.toml";
  EXPECT_FALSE(WriteCalibrationFile(invalid, c, ""));
  EXPECT_FALSE(std::filesystem::exists(invalid));
}

// A calibration file that leaves out a key the physics needs is refused naming the key; the
// documented defaults are listed; a bed row without its tilt and an exposure longer than the
// frame interval are refused.
TEST(CalibrationFileTest, RequiredKeysAndRecordedDefaults) {
  const auto dir = TempDir("calib");
  const std::string full =
      "[calibration]\npixel_size_m = 6e-5\nframe_rate_hz = 2000\nexposure_s = 5e-5\n"
      "d_m = 2.3e-4\nrho_p = 2650\nrho_f = 1.2\ng = 9.81\n";
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return dir / name;
  };
  auto c = ReadCalibrationFile(write("ok.toml", full));
  ASSERT_TRUE(c) << c.error().message;
  EXPECT_EQ(c->flow_direction, "+x");
  EXPECT_LT(c->bed_row_px, 0);
  std::string listed;
  for (const std::string& d : c->defaulted) listed += d + "\n";
  for (const char* key : {"flow_direction", "up", "bed_row_px", "u_star", "width_px"}) {
    EXPECT_NE(listed.find(std::string("calibration.") + key), std::string::npos) << key;
  }
  for (const char* key :
       {"pixel_size_m", "frame_rate_hz", "exposure_s", "d_m", "rho_p", "rho_f", "g"}) {
    std::string text;
    std::istringstream in(full);
    for (std::string line; std::getline(in, line);) {
      if (line.rfind(std::string(key) + " =", 0) != 0) text += line + "\n";
    }
    auto bad = ReadCalibrationFile(write(std::string("no_") + key + ".toml", text));
    ASSERT_FALSE(bad) << key;
    EXPECT_EQ(bad.error().code, ErrorCode::kConfig);
    EXPECT_NE(bad.error().message.find(std::string("calibration.") + key + " is missing"),
              std::string::npos)
        << bad.error().message;
  }
  auto no_tilt = ReadCalibrationFile(write("no_tilt.toml", full + "bed_row_px = 200\n"));
  ASSERT_FALSE(no_tilt);
  EXPECT_NE(no_tilt.error().message.find("bed_tilt is missing"), std::string::npos);
  EXPECT_TRUE(ReadCalibrationFile(write("tilt.toml", full + "bed_row_px = 200\nbed_tilt = 0\n")));
  std::string slow = full;
  slow.replace(slow.find("exposure_s = 5e-5"), 17, "exposure_s = 1e-3");
  auto long_exp = ReadCalibrationFile(write("long.toml", slow));
  ASSERT_FALSE(long_exp);
  EXPECT_NE(long_exp.error().message.find("longer than the frame interval"), std::string::npos);
}

}  // namespace
}  // namespace splash::core
