#include "synth/renderer.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

#include <cmath>

#include "synth/grain_flight.h"
#include "synth/preset_scenes.h"
#include "synth/saltation_scene.h"

namespace splash::synth {
namespace {

constexpr double kCentroidTolPx = 0.02;

using testing::QuietScene;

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

TEST(SynthTest, IsolatedSpotCentroidMatchesTruth) {
  SceneOptions o = QuietScene();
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
  SceneOptions o = QuietScene();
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
  SceneOptions o = QuietScene();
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
  SceneOptions o = QuietScene();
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
  SceneOptions o = QuietScene();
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

}  // namespace
}  // namespace splash::synth
