#include "synth/synth.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "core/calibration_file.h"
#include "core/hdf5_file.h"
#include "core/samples.h"
#include "synth/grain_flight.h"
#include "synth/renderer.h"

namespace splash::synth {
namespace {

constexpr double kCentroidTolPx = 0.02;
constexpr double kParabolaRelTol = 1e-9;

SceneOptions Quiet() {
  SceneOptions o;
  o.noise.enabled = false;
  o.background.level = 0;
  o.background.bed_brightness = 0;
  o.background.reflections = 0;
  o.camera.width_px = 200;
  o.camera.height_px = 200;
  o.camera.bed_row_px = 190;
  return o;
}

// Intensity centroid of `img` (CV_32F) in a window around (cx, cy).
void Centroid(const cv::Mat& img, double cx, double cy, int half, double* x, double* y) {
  double s = 0, sx = 0, sy = 0;
  for (int r = static_cast<int>(cy) - half; r <= static_cast<int>(cy) + half; ++r) {
    for (int c = static_cast<int>(cx) - half; c <= static_cast<int>(cx) + half; ++c) {
      const double v = img.at<float>(r, c);
      s += v;
      sx += v * c;
      sy += v * r;
    }
  }
  *x = sx / s;
  *y = sy / s;
}

TEST(SynthTest, BallisticFlightIsAParabola) {
  SceneOptions o;
  o.sand.drag = false;
  FlightModel m(o);
  GrainState s{0.01, 0, 1e-4, 1.3, 0.05, 0.8};
  const double dt = 1e-5;
  const int n = 20000;
  for (int i = 0; i < n; ++i) s = m.Step(s, 230e-6, dt);
  const double t = n * dt, g = o.g_reduced();
  EXPECT_NEAR(s.x / (0.01 + 1.3 * t), 1.0, kParabolaRelTol);
  EXPECT_NEAR(s.z / (1e-4 + 0.8 * t - 0.5 * g * t * t), 1.0, kParabolaRelTol);
  EXPECT_NEAR(s.vz / (0.8 - g * t), 1.0, kParabolaRelTol);
  EXPECT_NEAR(s.y / (0.05 * t), 1.0, kParabolaRelTol);
}

TEST(SynthTest, DragAcceleratesTowardsTheWind) {
  SceneOptions o;
  FlightModel m(o);
  GrainState s{0, 0, 50 * 230e-6, 0, 0, 0};
  Acceleration a = m.Accelerate(s, 230e-6);
  EXPECT_GT(m.WindSpeed(s.z), 0);
  EXPECT_GT(a.x, 0);
  EXPECT_EQ(m.WindSpeed(o.z0() / 2), 0);
}

TEST(SynthTest, IsolatedSpotCentroidMatchesTruth) {
  SceneOptions o = Quiet();
  o.sand.drag = false;
  Renderer r(o);
  Grain g;
  g.d_p = 230e-6;
  g.state = {100.3 * o.camera.pixel_size_m, 0, 0, 0, 0, 0};
  g.state.z = (o.camera.bed_row_px - 80.7) * o.camera.pixel_size_m;
  FlightModel m(o);
  cv::Mat img = r.RenderSignal({g}, m);
  double x, y;
  Centroid(img, 100.3, 80.7, 12, &x, &y);
  EXPECT_NEAR(x, 100.3, kCentroidTolPx);
  EXPECT_NEAR(y, 80.7, kCentroidTolPx);
  auto ims = r.Project({g});
  EXPECT_NEAR(ims[0].x_px, 100.3, 1e-9);
  EXPECT_NEAR(ims[0].y_px, 80.7, 1e-9);
  EXPECT_TRUE(ims[0].in_sheet && ims[0].in_image);
}

TEST(SynthTest, StreakCentroidLiesOnTheTruthLine) {
  SceneOptions o = Quiet();
  o.sand.drag = false;
  o.camera.exposure_s = 200e-6;
  Renderer r(o);
  Grain g;
  g.d_p = 230e-6;
  const double px = o.camera.pixel_size_m;
  g.state = {100.2 * px, 0, (o.camera.bed_row_px - 90.6) * px, 2.5, 0, 0.9};
  FlightModel m(o);
  cv::Mat img = r.RenderSignal({g}, m);
  // The streak is ~27 px long: a real streak, not a spot.
  const double len = std::hypot(2.5, 0.9) * o.camera.exposure_s / px;
  ASSERT_GT(len, 20);
  double x, y;
  Centroid(img, 100.2, 90.6, 30, &x, &y);
  // Distance from the line through the truth along the image velocity (vx, -vz).
  const double ux = 2.5 / std::hypot(2.5, 0.9), uy = -0.9 / std::hypot(2.5, 0.9);
  const double dx = x - 100.2, dy = y - 90.6;
  EXPECT_LT(std::fabs(dx * uy - dy * ux), kCentroidTolPx);
  EXPECT_LT(std::fabs(dx * ux + dy * uy), 0.05);  // and centred on the mid-exposure position
}

TEST(SynthTest, SheetProfileDimsAndHidesGrains) {
  SceneOptions o = Quiet();
  Renderer r(o);
  Grain a, b, c;
  a.state = {0.001, 0, 0.001, 0, 0, 0};
  b = a;
  b.state.y = o.optics.sheet_sigma_m;
  c = a;
  c.state.y = 3.5 * o.optics.sheet_sigma_m;
  auto ims = r.Project({a, b, c});
  EXPECT_NEAR(ims[1].brightness / ims[0].brightness, std::exp(-0.5), 1e-12);
  EXPECT_FALSE(ims[2].in_sheet);
  EXPECT_EQ(ims[2].brightness, 0);
}

// IdealSnr against the rendering: sum I^2 of the noise-free image of a round spot and of streaks
// 12 and 40 px long (numerical sums over the rendered pixels) equals the closed form within 1 %,
// and the noise variance equals the measured variance of a rendered noise frame within 2 % (on a
// background 6.7 noise sigmas above zero: the quantiser clips the noise at 0, which at the
// presets' level 0.04 lowers the variance to 0.85x and a weak signal's response to 0.91x, and
// so the SNR by 1.4 %).
TEST(SynthTest, IdealSnrIsTheRenderedImagesMatchedFilterSnr) {
  SceneOptions o = Quiet();
  o.sand.drag = false;
  o.sand.g = 1e-9;  // straight streaks
  o.camera.exposure_s = 400e-6;
  o.background.level = 0.2;
  o.background.illumination_variation = 0;
  o.noise.enabled = true;
  Renderer r(o);
  FlightModel m(o);
  const double px = o.camera.pixel_size_m;
  // Noise variance: a flat frame (background only) through the noise and quantisation.
  cv::Mat flat;
  r.Finish(r.RenderSignal({}, m), 0).convertTo(flat, CV_32F, 1.0 / 255);
  cv::Scalar mean, sd;
  cv::meanStdDev(flat - r.background(), mean, sd);
  const double var_model = std::pow(r.IdealSnr(1.0, 230e-6, 0, 100, 100), -2) * M_PI *
                           std::pow(r.SpotSigmaPx(230e-6), 2);
  EXPECT_NEAR(sd[0] * sd[0] / var_model, 1.0, 0.02);
  for (const double len_px : {0.0, 12.0, 40.0}) {
    Grain g;
    g.d_p = 230e-6;
    const double speed = len_px * px / o.camera.exposure_s;
    g.state = {100.3 * px, 0, (o.camera.bed_row_px - 95.6) * px, 0.8 * speed, 0, 0.6 * speed};
    const cv::Mat img = r.RenderSignal({g}, m) - r.background();
    const double sum_i2 = img.dot(img);
    const GrainImage im = r.Project({g})[0];
    const double snr = r.IdealSnr(im.brightness, g.d_p, speed, im.x_px, im.y_px);
    EXPECT_DOUBLE_EQ(im.snr, snr);
    EXPECT_NEAR(sum_i2 / (snr * snr * var_model), 1.0, 0.01) << len_px << " px";
  }
}

// The blurred disc (optics.grain_image = "disc"): flux pi R^2 A, flat top A, half height at the
// rim, the rms radius SpotSigmaPx gives, and the ideal SNR of streaks of discs.
TEST(SynthTest, DiscImageHasTheDiscsFluxRimAndSecondMoment) {
  SceneOptions o = Quiet();
  o.optics.grain_image = "disc";
  o.optics.psf_sigma_px = 0.7;
  o.sand.drag = false;
  Renderer r(o);
  FlightModel m(o);
  const double px = o.camera.pixel_size_m;
  const double d_p = 460e-6;  // R = 11.5 px
  const double R = 0.5 * d_p / px;
  EXPECT_NEAR(r.DiscProfile(d_p, 0), 1.0, 1e-6);
  EXPECT_NEAR(r.DiscProfile(d_p, R), 0.5, 0.02);  // the rim: half of the flat top
  EXPECT_LT(r.DiscProfile(d_p, R + 4), 1e-3);
  Grain g;
  g.d_p = d_p;
  g.state = {100.3 * px, 0, (o.camera.bed_row_px - 95.6) * px, 0, 0, 0};
  const cv::Mat img = r.RenderSignal({g}, m);
  const GrainImage im = r.Project({g})[0];
  EXPECT_NEAR(cv::sum(img)[0] / (im.brightness * M_PI * R * R), 1.0, 0.005);
  double s = 0, sxx = 0;
  for (int row = 0; row < img.rows; ++row) {
    for (int c = 0; c < img.cols; ++c) {
      s += img.at<float>(row, c);
      sxx += img.at<float>(row, c) * (c - im.x_px) * (c - im.x_px);
    }
  }
  EXPECT_NEAR(std::sqrt(sxx / s) / r.SpotSigmaPx(d_p), 1.0, 0.01);
  // The ideal SNR uses the rendered streak's sum of squares (within the cache's rounding).
  o.sand.g = 1e-9;
  o.camera.exposure_s = 400e-6;
  Renderer rs(o);
  FlightModel ms(o);
  for (const double len_px : {0.0, 9.0, 30.0}) {
    const double speed = len_px * px / o.camera.exposure_s;
    g.state = {100.3 * px, 0, (o.camera.bed_row_px - 95.6) * px, speed, 0, 0};
    const cv::Mat sig = rs.RenderSignal({g}, ms);
    const GrainImage gi = rs.Project({g})[0];
    const double var = 1.0 / (12 * 255.0 * 255.0);  // noise off: quantisation only
    const double snr2 = sig.dot(sig) / var;
    EXPECT_NEAR(gi.snr * gi.snr / snr2, 1.0, 0.01) << len_px << " px";
  }
}

TEST(SynthTest, LognormalDiametersHaveTheirMeanAndSpread) {
  SceneOptions o = Quiet();
  o.sand.d_distribution = "lognormal";
  o.sand.d_sigma_log = 0.3;
  o.launch.grains_in_flight = 5000;
  o.spinup_s = 0;
  SaltationScene scene(o);
  double s = 0, sl = 0, sll = 0;
  const auto& gs = scene.grains();
  for (const Grain& g : gs) {
    s += g.d_p;
    sl += std::log(g.d_p);
    sll += std::log(g.d_p) * std::log(g.d_p);
  }
  const double n = gs.size();
  EXPECT_NEAR(s / n / o.sand.d_m, 1.0, 0.01);
  EXPECT_NEAR(std::sqrt(sll / n - (sl / n) * (sl / n)), 0.3, 0.01);
}

TEST(SynthTest, TurbulentGustsHaveTheirStationarySpread) {
  SceneOptions o = Quiet();
  o.wind.turbulence = 2.0;
  o.launch.grains_in_flight = 1500;
  o.spinup_s = 0.05;  // many correlation times (kappa z / u* ~ 3 ms)
  SaltationScene scene(o);
  scene.AdvanceTo(0);
  double su = 0, suu = 0, sww = 0;
  for (const Grain& g : scene.grains()) {
    su += g.gust_u;
    suu += g.gust_u * g.gust_u;
    sww += g.gust_w * g.gust_w;
  }
  const double n = scene.grains().size();
  const double sd_u = std::sqrt(suu / n - (su / n) * (su / n));
  EXPECT_NEAR(sd_u / (2.0 * o.wind.u_star), 1.0, 0.05);
  EXPECT_NEAR(std::sqrt(sww / n) / (0.6 * 2.0 * o.wind.u_star), 1.0, 0.05);
  // No turbulence: no gusts and no random draws (the default scenes are unchanged).
  o.wind.turbulence = 0;
  SaltationScene calm(o);
  calm.AdvanceTo(0);
  for (const Grain& g : calm.grains()) ASSERT_EQ(g.gust_u, 0.0);
}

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

}  // namespace
}  // namespace splash::synth
