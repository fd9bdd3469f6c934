#include "synth/dem_render.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/calibration_file.h"
#include "core/table.h"
#include "synth/dem_render_stages.h"
#include "synth/renderer.h"

namespace splash::synth {
namespace {

constexpr double kS = 2000;            // density ratio of the hand-made DEM run
constexpr double kFrameRate = 0.1;     // DEM samples per d/U
constexpr double kBox = 100;           // periodic box length L_x, d
constexpr double kDm = 230e-6;         // grain diameter, m
constexpr double kGammaRelTol = 1e-9;  // SI gamma vs the DEM's, scaled
constexpr int kMinContrast = 5;        // counts above the background at a grain's centre

struct Hop {
  long id;
  double x0, vx, z0, vz0, t0;  // d, U, d/U: launched at t = t0 from height z0, x = x0 at t = 0
};

// A dimensionless samples table as sim::WriteDemSamples writes it: ballistic grains
// z(t) = z0 + vz0 (t - t0) - g~ (t - t0)^2 / 2 (g~ = 1/s), x wrapped into [0, L_x), rows only in
// 6-20 d. Grain 20 is launched before frame 0 and seen descending only, so gamma > 0.
core::SamplesFile HandMadeDem() {
  const std::vector<Hop> hops = {
      {7, 80, 0.3, 6.0, 0.114, 0}, {12, 10, 0.5, 7.0, 0.105, 0}, {20, 50, -0.1, 6.5, 0.1, -200}};
  std::vector<double> particle, frame, t, x, z, vx, vz, mass;
  const double g = 1 / kS;
  for (int f = 0; f < 60; ++f) {
    const double tf = f / kFrameRate;
    for (const Hop& h : hops) {
      const double tau = tf - h.t0;
      const double zf = h.z0 + h.vz0 * tau - 0.5 * g * tau * tau;
      if (zf < 6 || zf > 20) continue;
      particle.push_back(static_cast<double>(h.id));
      frame.push_back(f);
      t.push_back(tf);
      x.push_back(std::fmod(std::fmod(h.x0 + h.vx * tf, kBox) + kBox, kBox));
      z.push_back(zf);
      vx.push_back(h.vx);
      vz.push_back(h.vz0 - g * tau);
      mass.push_back(M_PI / 6);
    }
  }
  core::SamplesFile s;
  s.calibration.unit_system = "dimensionless";
  s.calibration.d = 1;
  s.calibration.rho_p = 1;
  s.calibration.rho_f = 1 / kS;
  s.calibration.g = 1 / (kS - 1);
  s.calibration.frame_rate = kFrameRate;
  s.table.AddColumn("particle", "1", particle, true);
  s.table.AddColumn("frame", "frame", frame, true);
  s.table.AddColumn("t", "d/U", t);
  s.table.AddColumn("x", "d", x);
  s.table.AddColumn("z", "d", z);
  s.table.AddColumn("vx", "U", vx);
  s.table.AddColumn("vz", "U", vz);
  s.table.AddColumn("mass", "rho_p d^3", mass);
  return s;
}

DemRenderOptions Options() {
  DemRenderOptions o;
  o.d_m = kDm;
  o.box_length_d = kBox;
  o.scene.camera.width_px = 256;
  o.scene.camera.height_px = 256;
  o.scene.camera.bed_row_px = 250;  // 20 d = 230 px above the bed: every grain in the image
  o.scene.camera.exposure_s = 20e-6;
  o.scene.noise.enabled = false;
  return o;
}

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("splash_dem_render_" + name);
  std::filesystem::remove_all(d);
  return d;
}

// -(g~/2) sum vz^3 / sum vz^2 over 8 < z/d < 18, by hand.
double HandGamma(const core::Table& t, double d, double g_reduced) {
  double s2 = 0, s3 = 0;
  for (size_t i = 0; i < t.num_rows(); ++i) {
    const double zd = t.Get("z").values[i] / d, v = t.Get("vz").values[i];
    if (zd > 8 && zd < 18) {
      s2 += v * v;
      s3 += v * v * v;
    }
  }
  return -g_reduced / 2 * s3 / s2;
}

TEST(DemRender, TruthIsTheDemScaledToSi) {
  const core::SamplesFile dem = HandMadeDem();
  const DemRenderOptions o = Options();
  const auto dir = TempDir("truth");
  auto s = RunDemSynth(dem, o, dir, core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  const double U = std::sqrt((kS - 1) * o.g * kDm), T = kDm / U;
  EXPECT_DOUBLE_EQ(s->velocity_scale, U);
  EXPECT_DOUBLE_EQ(s->frame_rate_hz, kFrameRate / T);
  const auto& dem_frames = dem.table.Get("frame").values;
  EXPECT_EQ(s->frames, *std::max_element(dem_frames.begin(), dem_frames.end()) + 1);  // 0..45
  ASSERT_EQ(s->truth_rows, dem.table.num_rows());  // every grain in the image once per frame
  EXPECT_EQ(s->visible_rows, s->truth_rows);

  auto truth = core::ReadCsv(dir / "truth.csv");
  ASSERT_TRUE(truth) << truth.error().message;
  // (a) Positions and velocities: the DEM's scaled by d and U, x unwrapped along the passage and
  // taken modulo the field of view W, shifted by half a pixel (docs in dem_render.h).
  const double px = o.scene.camera.pixel_size_m, W = o.scene.camera.width_px * px;
  std::map<long, double> offset, last;
  std::map<std::pair<long, long>, long> truth_id;  // (passage, tile) -> truth particle
  const core::Table& d = dem.table;
  size_t matched = 0;
  for (size_t i = 0; i < d.num_rows(); ++i) {
    const long id = static_cast<long>(d.Get("particle").values[i]);
    const double xd = d.Get("x").values[i];
    if (last.count(id)) {
      if (xd + offset[id] - last[id] > kBox / 2) offset[id] -= kBox;
      if (xd + offset[id] - last[id] < -kBox / 2) offset[id] += kBox;
    }
    last[id] = xd + offset[id];
    const double x_m = last[id] * kDm;
    const long tile = static_cast<long>(std::floor(x_m / W));
    const double x_expect = x_m - tile * W - 0.5 * px;
    const double z_expect = d.Get("z").values[i] * kDm;
    for (size_t k = 0; k < truth->num_rows(); ++k) {
      if (truth->Get("frame").values[k] != d.Get("frame").values[i] ||
          truth->Get("z").values[k] != z_expect) {
        continue;
      }
      ++matched;
      EXPECT_DOUBLE_EQ(truth->Get("x").values[k], x_expect) << "row " << i;
      EXPECT_DOUBLE_EQ(truth->Get("vx").values[k], d.Get("vx").values[i] * U);
      EXPECT_DOUBLE_EQ(truth->Get("vz").values[k], d.Get("vz").values[i] * U);
      EXPECT_DOUBLE_EQ(truth->Get("t").values[k], d.Get("frame").values[i] / s->frame_rate_hz);
      const long pid = static_cast<long>(truth->Get("particle").values[k]);
      auto [it, fresh] = truth_id.try_emplace({id, tile}, pid);
      EXPECT_EQ(it->second, pid) << "one truth id per passage and field-of-view crossing";
      (void)fresh;
    }
  }
  EXPECT_EQ(matched, d.num_rows());
  // Grain 12 (vx = 0.5 U) crosses the box end and the field of view several times.
  EXPECT_GT(truth_id.size(), 4u);

  // (b) A bright spot at each grain's projected position in frame 10.
  cv::Mat img = cv::imread((dir / "frames" / "frame_000010.png").string(), cv::IMREAD_UNCHANGED);
  ASSERT_FALSE(img.empty());
  SceneOptions scene = o.scene;
  Renderer background(scene);
  int spots = 0;
  for (size_t k = 0; k < truth->num_rows(); ++k) {
    if (truth->Get("frame").values[k] != 10) continue;
    const int c = static_cast<int>(std::lround(truth->Get("x_px").values[k]));
    const int r = static_cast<int>(std::lround(truth->Get("y_px").values[k]));
    const double bg = 255 * background.background().at<float>(r, c);
    EXPECT_GT(img.at<uint8_t>(r, c), bg + kMinContrast) << "grain at (" << c << ", " << r << ")";
    ++spots;
  }
  EXPECT_EQ(spots, 3);

  // (c) The calibration round-trips.
  auto cal = core::ReadCalibrationFile(dir / "calibration.toml");
  ASSERT_TRUE(cal) << cal.error().message;
  EXPECT_DOUBLE_EQ(cal->frame_rate_hz, kFrameRate / T);
  EXPECT_DOUBLE_EQ(cal->d_m, kDm);
  EXPECT_DOUBLE_EQ(cal->rho_f, o.rho_p / kS);
  EXPECT_DOUBLE_EQ(cal->bed_row_px, 250);
  EXPECT_DOUBLE_EQ(cal->pixel_size_m, px);

  // (d) gamma of samples_truth.h5 is the DEM's gamma scaled by U^3 / d.
  auto st = core::ReadSamples(dir / "samples_truth.h5");
  ASSERT_TRUE(st) << st.error().message;
  ASSERT_EQ(st->calibration.unit_system, "SI");
  const double g_si = o.g * (kS - 1) / kS;
  const double gamma_si = HandGamma(st->table, kDm, g_si);
  const double gamma_dem = HandGamma(dem.table, 1, 1 / kS) * U * U * U / kDm;
  EXPECT_NEAR(gamma_si, gamma_dem, kGammaRelTol * std::fabs(gamma_dem));
  EXPECT_NEAR(s->dem_gamma, gamma_dem, kGammaRelTol * std::fabs(gamma_dem));
  EXPECT_NEAR(s->truth_gamma, gamma_dem, kGammaRelTol * std::fabs(gamma_dem));
  EXPECT_GT(gamma_dem, 0);  // grain 20 only descends: sum vz^3 < 0
}

TEST(DemRender, FrameStrideSubsamplesTheDemFrames) {
  DemRenderOptions o = Options();
  o.frame_stride = 3;
  const auto dir = TempDir("stride");
  auto s = RunDemSynth(HandMadeDem(), o, dir, core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->frames, 16);  // DEM frames 0, 3, ..., 45 (the last grain lands after frame 45)
  EXPECT_DOUBLE_EQ(s->frame_rate_hz, kFrameRate / (kDm / s->velocity_scale) / 3);
  EXPECT_TRUE(std::filesystem::exists(dir / "frames" / "frame_000015.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "frames" / "frame_000016.png"));
}

TEST(DemRender, RejectsSiSamplesEmptyFilesAndBadStride) {
  const auto p = core::Provenance::Current("test", "");
  core::SamplesFile si = HandMadeDem();
  si.calibration.unit_system = "SI";
  si.calibration.d = kDm;
  auto r = RunDemSynth(si, Options(), TempDir("si"), p, "ptv.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("ptv.h5"), std::string::npos) << r.error().message;
  EXPECT_NE(r.error().message.find("unit_system"), std::string::npos) << r.error().message;
  EXPECT_EQ(r.error().code, core::ErrorCode::kData);

  const core::SamplesFile full = HandMadeDem();
  core::SamplesFile empty;
  empty.calibration = full.calibration;
  for (const core::Column& c : full.table.columns()) {
    empty.table.AddColumn(c.name, c.unit, c.integer);
  }
  r = RunDemSynth(empty, Options(), TempDir("empty"), p, "run/samples.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("run/samples.h5: no samples"), std::string::npos)
      << r.error().message;
  EXPECT_EQ(r.error().code, core::ErrorCode::kData);

  for (int stride : {0, -2}) {
    DemRenderOptions o = Options();
    o.frame_stride = stride;
    r = RunDemSynth(HandMadeDem(), o, TempDir("stride0"), p);
    ASSERT_FALSE(r);
    EXPECT_NE(r.error().message.find("frame_stride"), std::string::npos) << r.error().message;
    EXPECT_FALSE(std::filesystem::exists(TempDir("stride0")));
  }

  DemRenderOptions o = Options();
  o.box_length_d = 50;  // the samples reach x = 99 d
  r = RunDemSynth(HandMadeDem(), o, TempDir("box"), p, "run/samples.h5");
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("box_length_d"), std::string::npos) << r.error().message;
}

TEST(DemRenderStages, ScalesAreTheDemUnitsInSi) {
  const DemSynthSummary s = dem_render::Scales(HandMadeDem().calibration, Options());
  EXPECT_DOUBLE_EQ(s.s, kS);
  EXPECT_DOUBLE_EQ(s.velocity_scale, std::sqrt((kS - 1) * 9.81 * kDm));
  EXPECT_DOUBLE_EQ(s.time_scale, kDm / s.velocity_scale);
  EXPECT_DOUBLE_EQ(s.frame_rate_hz, kFrameRate / s.time_scale);
}

TEST(DemRenderStages, RowsPerCameraFrameTakesEveryStrideThDemFrame) {
  // DEM frames 5..9 with stride 2: camera frames show DEM frames 5, 7 and 9; 6 and 8 are skipped.
  const std::vector<double> frame = {5, 6, 7, 8, 9, 5, 7};
  const auto rows = dem_render::RowsPerCameraFrame(frame, 2, 0);
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_EQ(rows[0], (std::vector<size_t>{0, 5}));
  EXPECT_EQ(rows[1], (std::vector<size_t>{2, 6}));
  EXPECT_EQ(rows[2], (std::vector<size_t>{4}));
  EXPECT_EQ(dem_render::RowsPerCameraFrame(frame, 2, 2).size(), 2u);
  EXPECT_EQ(dem_render::RowsPerCameraFrame(frame, 1, 0).size(), 5u);
}

TEST(DemRenderStages, BoxLengthIsTheOptionOrTheLargestX) {
  const std::vector<double> x = {3, 42.5, 7};
  EXPECT_DOUBLE_EQ(*dem_render::BoxLength(x, 0, "f.h5"), 42.5);
  EXPECT_DOUBLE_EQ(*dem_render::BoxLength(x, 50, "f.h5"), 50);
  auto r = dem_render::BoxLength(x, 40, "f.h5");
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().code, core::ErrorCode::kData);
  EXPECT_NE(r.error().message.find("f.h5"), std::string::npos) << r.error().message;
}

TEST(DemRenderStages, PassagesUnwrapAcrossTheBoxAndTakeNewIdsAtTheImageEdge) {
  SceneOptions scene = Options().scene;
  scene.camera.pixel_size_m = kDm / 10;  // 10 px per d: the image period W is 25.6 d
  const double W_d = scene.camera.width_px / 10.0, U = 2;
  dem_render::PassagePlacer placer(scene, kDm, U, kBox);
  // Passage 4 moves +1 d per frame from x = 98 d across the periodic box's edge at 100 d.
  const Grain a = placer.Place(4, 98, 10, 0.5, -0.25);
  EXPECT_EQ(a.id, 0);
  EXPECT_DOUBLE_EQ(a.state.z, 10 * kDm);
  EXPECT_DOUBLE_EQ(a.state.vx, 0.5 * U);
  EXPECT_DOUBLE_EQ(a.state.vz, -0.25 * U);
  EXPECT_DOUBLE_EQ(a.d_p, kDm);
  const Grain other = placer.Place(9, 1, 12, 0, 0);
  EXPECT_EQ(other.id, 1);  // truth ids in order of first sight
  const Grain b = placer.Place(4, 99, 10, 0.5, 0);
  const Grain c = placer.Place(4, 0, 10, 0.5, 0);  // unwrapped: 100 d
  // 98, 99 and 100 d lie in the same image period [76.8, 102.4) d: one truth id, x continuous.
  EXPECT_EQ(b.id, 0);
  EXPECT_EQ(c.id, 0);
  EXPECT_NEAR(c.state.x - b.state.x, kDm, 1e-12);
  EXPECT_NEAR(b.state.x, (99 - 3 * W_d) * kDm - 0.5 * scene.camera.pixel_size_m, 1e-12);
  // Across the sheet and in brightness the passage keeps its draws.
  EXPECT_EQ(c.state.y, a.state.y);
  EXPECT_EQ(c.reflectivity, a.reflectivity);
  EXPECT_LE(std::fabs(a.state.y), scene.optics.sheet_sigma_m);
  // Leaving through the right edge of the image (x >= 102.4 d) makes a new grain at the left.
  const Grain d = placer.Place(4, 3, 10, 0.5, 0);  // unwrapped: 103 d
  EXPECT_EQ(d.id, 2);
  EXPECT_NEAR(d.state.x, (103 - 4 * W_d) * kDm - 0.5 * scene.camera.pixel_size_m, 1e-12);
  EXPECT_EQ(placer.truth_ids(), 3);

  // The draws depend on (seed, id) alone, not on the order passages appear in.
  dem_render::PassagePlacer again(scene, kDm, U, kBox);
  const Grain first = again.Place(9, 1, 12, 0, 0);
  EXPECT_EQ(first.state.y, other.state.y);
  EXPECT_EQ(first.reflectivity, other.reflectivity);
}

}  // namespace
}  // namespace splash::synth
