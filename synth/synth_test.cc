#include "synth/synth.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/calibration_file.h"
#include "core/hdf5_file.h"
#include "core/samples.h"

namespace splash::synth {
namespace {

std::string Slurp(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("splash_synth_" + name);
  std::filesystem::remove_all(d);
  return d;
}

SceneOptions Small(uint64_t seed) {
  SceneOptions o;
  o.camera.width_px = 160;
  o.camera.height_px = 120;
  o.camera.bed_row_px = 110;
  o.camera.pixel_size_m = 40e-6;
  o.launch.grains_in_flight = 40;
  o.frames = 6;
  o.seed = seed;
  return o;
}

TEST(SynthTest, DeterministicForASeed) {
  core::Provenance p = core::Provenance::Current("test", "");
  const auto da = TempDir("a"), db = TempDir("b"), dc = TempDir("c");
  auto a = RunSynth(Small(5), da, p);
  auto b = RunSynth(Small(5), db, p);
  auto c = RunSynth(Small(6), dc, p);
  ASSERT_TRUE(a && b && c) << (a ? "" : a.error().message);
  std::hash<std::string> h;
  for (int f = 0; f < 6; ++f) {
    const std::string name = fmt::format("frames/frame_{:06d}.png", f);
    const std::string bytes = Slurp(da / name);
    ASSERT_GT(bytes.size(), 100u) << name;
    EXPECT_EQ(h(bytes), h(Slurp(db / name))) << name;
  }
  EXPECT_NE(Slurp(da / "frames/frame_000003.png"), Slurp(dc / "frames/frame_000003.png"));
  auto fa = core::H5File::Open(da / "truth.h5");
  auto fb = core::H5File::Open(db / "truth.h5");
  ASSERT_TRUE(fa && fb);
  auto ta = fa->root().ReadTable("truth");
  auto tb = fb->root().ReadTable("truth");
  ASSERT_TRUE(ta && tb);
  for (const core::Column& col : ta->columns()) {
    EXPECT_EQ(col.values, tb->Get(col.name).values) << col.name;
  }
}

TEST(SynthTest, TruthGammaRecomputedFromTheTruthFiles) {
  SceneOptions o = Small(8);
  o.frames = 40;
  o.launch.grains_in_flight = 150;
  core::Provenance p = core::Provenance::Current("test", "");
  auto dir = TempDir("gamma");
  auto s = RunSynth(o, dir, p);
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_GT(s->gamma_samples, 50u);
  // From truth.h5, independently of TruthGamma.
  auto f = core::H5File::Open(dir / "truth.h5");
  auto t = f->root().ReadTable("truth");
  ASSERT_TRUE(t);
  double s2 = 0, s3 = 0;
  for (size_t i = 0; i < t->num_rows(); ++i) {
    const double zd = t->Get("z").values[i] / o.sand.d_m;
    const double v = t->Get("vz").values[i];
    if (t->Get("in_sheet").values[i] == 1 && zd > 8 && zd < 18) {
      s2 += v * v;
      s3 += v * v * v;
    }
  }
  EXPECT_DOUBLE_EQ(s->truth_gamma, -o.g_reduced() / 2 * s3 / s2);
  EXPECT_DOUBLE_EQ(*f->root().ReadScalar("truth_gamma"), s->truth_gamma);
  // samples_truth.h5 is a valid samples table holding the visible rows.
  auto samples = core::ReadSamples(dir / "samples_truth.h5");
  ASSERT_TRUE(samples) << samples.error().message;
  EXPECT_EQ(samples->table.num_rows(), s->visible_rows);
  // The calibration file reads back.
  auto cal = core::ReadCalibrationFile(dir / "calibration.toml");
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_EQ(cal->pixel_size_m, o.camera.pixel_size_m);
  EXPECT_EQ(cal->bed_row_px, o.camera.bed_row_px);
}

TEST(SynthTest, SaltationLayerConcentrationDecaysWithHeight) {
  SceneOptions o = Small(9);
  o.frames = 100;
  o.launch.grains_in_flight = 200;
  o.camera.height_px = 400;
  o.camera.bed_row_px = 390;
  auto t = SimulateTruth(o);
  ASSERT_TRUE(t);
  int low = 0, high = 0;
  for (double z : t->Get("z").values) {
    const double zd = z / o.sand.d_m;
    low += zd > 2 && zd < 12;
    high += zd > 30 && zd < 40;
  }
  EXPECT_GT(low, 2 * high);
  EXPECT_GT(high, 0);
}

}  // namespace
}  // namespace splash::synth
