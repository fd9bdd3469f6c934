#include "tracking/selection.h"

#include <gtest/gtest.h>

#include <cmath>

namespace splash::tracking {
namespace {

core::CameraCalibration Calibration() {
  core::CameraCalibration c;
  c.pixel_size_m = 40e-6;
  c.frame_rate_hz = 2000;
  c.exposure_s = 200e-6;
  c.width_px = 400;
  c.height_px = 300;
  c.bed_row_px = 280;
  c.d_m = 400e-6;
  c.u_star = 0.4;
  return c;
}

// Injected grains carry exactly their flux into the frame (spots and streaks, Gaussian and flat
// models, away from the edges), at the heights and velocities recorded, in view only.
TEST(SelectionTest, InjectedGrainsCarryTheirFluxAndTruth) {
  for (bool flat : {false, true}) {
    SelectionOptions o;
    o.per_frame = 3;
    o.lifetime_frames = 6;
    o.seed = 4;
    InjectionBox box{0.5, 3.0, 1.0, 2000, 2001};  // counts: full scale 255 -> ~7.8 each
    const core::CameraCalibration cal = Calibration();
    Injector inj(o, box, cal, 1.6, flat, 255);
    double total_flux = 0, total_image = 0;
    for (int f = 0; f < 40; ++f) {
      cv::Mat img(cal.height_px, cal.width_px, CV_32F, cv::Scalar(0));
      const size_t before = inj.points().size();
      inj.Inject(f, img);
      bool all_inside = true;
      double flux = 0;
      for (size_t k = before; k < inj.points().size(); ++k) {
        const InjectedPoint& p = inj.points()[k];
        EXPECT_EQ(p.frame, f);
        EXPECT_GE(p.x_px, 0);
        EXPECT_LE(p.y_px, cal.height_px - 1);
        // The height: the bed line minus the row, in metres.
        EXPECT_NEAR(p.z, (cal.bed_row_px - p.y_px) * cal.pixel_size_m, 1e-12);
        EXPECT_GE(p.vx, box.vx_lo);
        EXPECT_LE(p.vx, box.vx_hi);
        flux += p.flux / 255;
        all_inside = all_inside && p.x_px > 20 && p.x_px < cal.width_px - 21 && p.y_px > 20 &&
                     p.y_px < cal.height_px - 21;
      }
      if (!all_inside) continue;
      total_flux += flux;
      total_image += cv::sum(img)[0];
    }
    ASSERT_GT(total_flux, 0);
    EXPECT_NEAR(total_image / total_flux, 1.0, 0.01) << flat;
  }
}

// A sample in the same frame within match_px finds an injected point; one farther, or in
// another frame, does not; its flux is recorded.
TEST(SelectionTest, MatchingIsByFrameAndDistance) {
  const core::CameraCalibration cal = Calibration();
  core::SamplesFile s;
  s.calibration = cal.ToSamplesCalibration();
  auto& frame = s.table.AddColumn("frame", "frame", true).values;
  auto& x = s.table.AddColumn("x", "m").values;
  auto& z = s.table.AddColumn("z", "m").values;
  auto& flux = s.table.AddColumn("flux", "counts").values;
  frame = {3, 3, 4};
  x = {100 * cal.pixel_size_m, 200 * cal.pixel_size_m, 300 * cal.pixel_size_m};
  z = {50 * cal.pixel_size_m, 60 * cal.pixel_size_m, 70 * cal.pixel_size_m};
  flux = {11, 22, 33};
  std::vector<InjectedPoint> pts(4);
  pts[0] = {0, 3, 101.0, 0, 50 * cal.pixel_size_m, 0, 0, 1, false};  // 1 px off: found
  pts[1] = {1, 3, 202.0, 0, 60 * cal.pixel_size_m, 0, 0, 1, false};  // 2 px off: not
  pts[2] = {2, 3, 300.0, 0, 70 * cal.pixel_size_m, 0, 0, 1, false};  // other frame: not
  pts[3] = {3, 4, 300.0, 0, 70.5 * cal.pixel_size_m, 0, 0, 1, false};
  EXPECT_EQ(MatchInjected(s, cal, 1.5, &pts), 2);
  EXPECT_TRUE(pts[0].found);
  EXPECT_EQ(pts[0].measured_flux, 11);
  EXPECT_FALSE(pts[1].found);
  EXPECT_TRUE(std::isnan(pts[1].measured_flux));
  EXPECT_FALSE(pts[2].found);
  EXPECT_TRUE(pts[3].found);
}

TEST(SelectionTest, OptionsNameTheirKey) {
  SelectionOptions o;
  o.lifetime_frames = 1;
  auto st = o.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("selection.lifetime_frames"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
