#include "tracking/track_pipeline.h"

#include <gtest/gtest.h>

#include <cstdio>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <map>
#include <optional>
#include <random>
#include <sstream>
#include <tuple>

#include "core/hdf5_file.h"
#include "core/samples.h"
#include "synth/preset_scenes.h"
#include "synth/synth.h"
#include "tracking/frame_source.h"
#include "tracking/track_evaluation.h"

namespace splash::tracking {
namespace {

// On the disc preset (grains ~10 px across, lognormal sizes, imaged as blurred discs) the
// largest grains' fitted widths exceed a fixed 6 px: that cap lost them (8 points of the
// window's SNR >= 5 grain-frames over 1 500 frames of seed 402, 2 points over these 120); the
// default cap of 3 spot sigmas keeps them.
TEST(TrackPipeline, LargeDiscGrainsAreNotDroppedBySize) {
  synth::SceneOptions o = synth::testing::PresetScene("disc");
  o.frames = 120;
  auto dir = std::filesystem::temp_directory_path() / "splash_size_cap";
  std::filesystem::remove_all(dir);
  core::Provenance p = core::Provenance::Current("test", "");
  ASSERT_TRUE(synth::RunSynth(o, dir / "rec", p));
  auto cal = core::ReadCalibrationFile(dir / "rec" / "calibration.toml");
  ASSERT_TRUE(cal);
  auto truth = core::H5File::Open(dir / "rec" / "truth.h5")->root().ReadTable("truth");
  ASSERT_TRUE(truth);
  auto detected = [&](double max_size_px) {
    TrackOptions t;
    t.detect.max_size_px = max_size_px;
    const auto out = dir / ("trk" + std::to_string(static_cast<int>(max_size_px)));
    auto sum = RunTracking(dir / "rec" / "frames", *cal, t, out, p);
    EXPECT_TRUE(sum) << sum.error().message;
    auto f = core::H5File::Open(out / "track.h5");
    SelectionScoreOptions so;
    so.d_m = cal->d_m;
    so.exposure_s = cal->exposure_s;
    so.pixel_size_m = cal->pixel_size_m;
    auto sc = ScoreSelection(*f->root().ReadTable("detections"), *f->root().ReadTable("tracks"),
                             *f->root().ReadTable("samples"), *truth, so);
    EXPECT_TRUE(sc);
    return sc->all.detected_share();
  };
  const double capped = detected(6), grown = detected(0);
  std::printf("disc preset, 120 frames: detected %.3f with a 6 px cap, %.3f with the default\n",
              capped, grown);
  EXPECT_GT(grown, capped + 0.01);  // 0.714 -> 0.734 on this seed
  std::filesystem::remove_all(dir);
}

// StreaksConfirmMotion on exact cases: a track moving 20 px/frame at -30 degrees (image axes)
// with an exposure of half a frame expects 10 px streaks along -30 (or 150) degrees.
TEST(StreaksConfirmMotion, LengthAndAxisMustAgreeWithTheVelocity) {
  TrackOptions o;  // tolerances: 2 px or 25 %, 15 degrees
  const double vx = 20 * std::cos(-M_PI / 6), vy = 20 * std::sin(-M_PI / 6);
  auto make = [&](double len, double angle) {
    Track t;
    std::vector<FittedPoint> fit;
    for (int f = 0; f < 3; ++f) {
      TrackPoint p{f, f, vx * f, vy * f};
      p.streak_length = len;
      p.streak_angle = angle;
      t.points.push_back(p);
      FittedPoint q;
      q.frame = f;
      q.vx = vx;
      q.vy = vy;
      fit.push_back(q);
    }
    return std::make_pair(t, fit);
  };
  auto [good, fit] = make(10, -30);
  EXPECT_TRUE(StreaksConfirmMotion(good, fit, 0.5, o));
  EXPECT_TRUE(StreaksConfirmMotion(make(12.4, 150).first, fit, 0.5, o));   // axis mod 180
  EXPECT_FALSE(StreaksConfirmMotion(make(12.6, -30).first, fit, 0.5, o));  // 2.6 px > 2.5
  EXPECT_TRUE(StreaksConfirmMotion(make(10, -16).first, fit, 0.5, o));     // 14 degrees off
  EXPECT_FALSE(StreaksConfirmMotion(make(10, -14).first, fit, 0.5, o));    // 16 degrees off
  EXPECT_FALSE(StreaksConfirmMotion(good, fit, 0, o));                     // no exposure
  // One point of three off is enough to refuse.
  Track one_off = good;
  one_off.points[1].streak_length = 4;
  EXPECT_FALSE(StreaksConfirmMotion(one_off, fit, 0.5, o));
  // Expected streaks shorter than 2 x 2 px have no measurable axis: never confirmed.
  EXPECT_FALSE(StreaksConfirmMotion(make(3.5, -30).first, fit, 0.175, o));
  EXPECT_FALSE(StreaksConfirmMotion(good, {}, 0.5, o));
  TrackOptions bad;
  bad.min_streak_track_length = 6;  // above min_track_length = 5
  EXPECT_FALSE(bad.Validate().has_value());
  bad.min_streak_track_length = 2;  // tracks of 2 points have no fit
  EXPECT_FALSE(bad.Validate().has_value());
  bad.min_streak_track_length = 3;
  EXPECT_TRUE(bad.Validate().has_value());
}

std::filesystem::path TempDir(const std::string& name) {
  auto d = std::filesystem::temp_directory_path() / ("splash_track_" + name);
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

synth::SceneOptions FineSmall(uint64_t seed) {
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
std::optional<Recording> Render(const synth::SceneOptions& o, const std::string& name) {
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

TEST(FrameSourceTest, NaturalSortOrder) {
  EXPECT_TRUE(NaturalLess("frame2.png", "frame10.png"));
  EXPECT_FALSE(NaturalLess("frame10.png", "frame2.png"));
  EXPECT_TRUE(NaturalLess("a_001.png", "a_2.png"));
}

TEST(FrameSourceTest, BadInputsAreNamed) {
  auto empty = TempDir("empty");
  auto r = FrameSource::Open(empty, FrameSourceOptions{});
  ASSERT_FALSE(r);
  EXPECT_EQ(core::ExitCodeFor(r.error()), 2);
  EXPECT_NE(r.error().message.find("no image files"), std::string::npos);

  auto dir = TempDir("bad");
  cv::imwrite((dir / "f_000.png").string(), cv::Mat(20, 30, CV_8U, cv::Scalar(10)));
  std::ofstream(dir / "f_001.png") << "\x89PNG truncated";
  cv::imwrite((dir / "f_002.png").string(), cv::Mat(20, 30, CV_8U, cv::Scalar(10)));
  cv::imwrite((dir / "f_003.png").string(), cv::Mat(25, 30, CV_8U, cv::Scalar(10)));
  auto src = FrameSource::Open(dir, FrameSourceOptions{});
  ASSERT_TRUE(src);
  cv::Mat f;
  int idx;
  ASSERT_TRUE(*(*src)->Next(&f, &idx));
  auto bad = (*src)->Next(&f, &idx);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().message.find("f_001.png: unreadable or truncated"), std::string::npos);

  FrameSourceOptions skip;
  skip.skip_bad = true;
  auto src2 = FrameSource::Open(dir, skip);
  ASSERT_TRUE(*(*src2)->Next(&f, &idx));
  ASSERT_TRUE(*(*src2)->Next(&f, &idx));
  EXPECT_EQ(idx, 2);
  EXPECT_EQ((*src2)->skipped(), 1);
  auto size = (*src2)->Next(&f, &idx);
  ASSERT_FALSE(size);
  EXPECT_NE(size.error().message.find("differs from the first frame"), std::string::npos);
  EXPECT_EQ(core::ExitCodeFor(size.error()), 1);  // a bad data file
}

TEST(TrackPipelineTest, TracksASyntheticRecording) {
  synth::SceneOptions o = FineSmall(21);
  auto synth_dir = TempDir("synth");
  core::Provenance p = core::Provenance::Current("test", "");
  auto s = synth::RunSynth(o, synth_dir, p);
  ASSERT_TRUE(s) << s.error().message;
  auto cal = core::ReadCalibrationFile(synth_dir / "calibration.toml");
  ASSERT_TRUE(cal);
  auto out = TempDir("out");
  TrackOptions to;
  auto summary = RunTracking(synth_dir / "frames", *cal, to, out, p);
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_EQ(summary->frames, 60);
  EXPECT_GT(summary->samples, 300);
  // track.h5 is a valid samples file for `splash gamma`.
  auto samples = core::ReadSamples(out / "track.h5");
  ASSERT_TRUE(samples) << samples.error().message;
  EXPECT_EQ(static_cast<long>(samples->table.num_rows()), summary->samples);
  auto f = core::H5File::Open(out / "track.h5");
  auto truth = core::H5File::Open(synth_dir / "truth.h5")->root().ReadTable("truth");
  auto score = ScoreTracking(*f->root().ReadTable("tracks"), samples->table, *truth);
  EXPECT_GE(score.purity(), 0.97);
  EXPECT_GE(score.detectable_completeness(), 0.8);
  // The truth's ideal SNR column: most visible grain-frames are found; fewer of all in-sheet ones.
  std::printf("visible completeness %.3f of %ld; ceiling %.3f\n", score.visible_completeness(),
              score.truth_visible, score.ceiling());
  EXPECT_GT(score.truth_visible, 0);
  EXPECT_GE(score.visible_completeness(), 0.8);
  EXPECT_GT(score.visible_completeness(), score.completeness());
  EXPECT_GT(score.ceiling(), 0);
  EXPECT_LT(score.ceiling(), 1);
  EXPECT_LE(score.position_rms_px, 0.4);
  EXPECT_LE(score.vz_median_abs_error, 0.01 * score.vz_sd);
  EXPECT_TRUE(std::filesystem::exists(out / "summary.json"));
}

TEST(TrackPipelineTest, SuggestsTheRenderedSpotSize) {
  synth::SceneOptions o = FineSmall(24);
  o.frames = 30;
  auto synth_dir = TempDir("synth_suggest");
  core::Provenance p = core::Provenance::Current("test", "");
  ASSERT_TRUE(synth::RunSynth(o, synth_dir, p));
  TrackOptions to;
  to.detect.spot_sigma_px = 3.0;  // a poor guess
  auto sg = SuggestDetector(synth_dir / "frames", to, /*calibrated=*/true);
  ASSERT_TRUE(sg) << sg.error().message;
  // Rendered sigmas: sqrt((0.25 d_p / px)^2 + 0.7^2) for d_p in 0.8-1.2 d: 1.0-1.3 px.
  EXPECT_GT(sg->spot_sigma_px, 0.9);
  EXPECT_LT(sg->spot_sigma_px, 1.5);
  EXPECT_GE(sg->threshold_sigma, 5.0);
  EXPECT_LE(sg->threshold_sigma, 10.0);
  EXPECT_GT(sg->detections, 0);
}

// The default spot sigma (0) is measured from the first frames and reported; coarse grains with
// long exposures (sigma 1.4-2.0 px, streaks) are measured within their rendered range, where
// the fixed 1.2 px start value is not; an explicit value is used as given. The streak test's
// eccentricity follows from the share of streaks among the strong detections.
TEST(TrackPipelineTest, MeasuresTheSpotSigmaWhenNotGiven) {
  synth::SceneOptions o = FineSmall(25);
  o.sand.d_m = 630e-6;  // rendered sigma sqrt((0.25 d_p / px)^2 + 0.7^2), d_p 0.8-1.2 d
  o.camera.pixel_size_m = 100e-6;
  o.camera.frame_rate_hz = 1000;  // the fast preset's camera and launches: 10 px streaks
  o.camera.exposure_s = 500e-6;
  o.wind.u_star = 0.7;
  o.launch.speed_mean = 1.2;
  o.launch.angle_mean_deg = 40;
  o.frames = 40;
  const auto rec = Render(o, "auto_sigma");
  ASSERT_TRUE(rec);
  const core::Provenance p = core::Provenance::Current("test", "");
  auto sum = RunTracking(rec->frames, rec->cal, TrackOptions{}, rec->dir / "auto", p);
  ASSERT_TRUE(sum) << sum.error().message;
  EXPECT_TRUE(sum->spot_sigma_estimated);
  EXPECT_GT(sum->spot_sigma_px, 1.4);
  EXPECT_LT(sum->spot_sigma_px, 2.0);
  // A streaky recording: images of lower eccentricity get the second look as streaks.
  EXPECT_GE(sum->streak_fraction, TrackOptions::kStreakyFraction);
  EXPECT_EQ(sum->streak_ecc, TrackOptions::kStreakyEcc);
  TrackOptions fixed;
  fixed.detect.spot_sigma_px = 1.5;
  sum = RunTracking(rec->frames, rec->cal, fixed, rec->dir / "fixed", p);
  ASSERT_TRUE(sum) << sum.error().message;
  EXPECT_FALSE(sum->spot_sigma_estimated);
  EXPECT_EQ(sum->spot_sigma_px, 1.5);
  // Fine sand with a 50 us exposure: round images.
  const auto fine = Render(FineSmall(26), "auto_sigma_fine");
  ASSERT_TRUE(fine);
  sum = RunTracking(fine->frames, fine->cal, TrackOptions{}, fine->dir / "trk", p);
  ASSERT_TRUE(sum) << sum.error().message;
  EXPECT_LT(sum->streak_fraction, TrackOptions::kStreakyFraction);
  EXPECT_EQ(sum->streak_ecc, TrackOptions::kRoundEcc);
}

// The overlay as a video: one MJPG file with the requested frames at the frame size, written
// through a temporary (no other file left beside it), and no PNG folder.
TEST(TrackPipelineTest, WritesTheOverlayAsAVideo) {
  synth::SceneOptions o = FineSmall(27);
  o.frames = 30;
  const auto rec = Render(o, "overlay_video");
  ASSERT_TRUE(rec);
  TrackOptions to;
  to.overlay_frames = 4;
  to.overlay_video = true;
  const auto trk = rec->dir / "trk";
  ASSERT_TRUE(RunTracking(rec->frames, rec->cal, to, trk, core::Provenance::Current("test", "")));
  EXPECT_FALSE(std::filesystem::exists(trk / "overlay"));
  cv::VideoCapture cap((trk / "overlay.avi").string());
  ASSERT_TRUE(cap.isOpened());
  int n = 0;
  cv::Mat f;
  while (cap.read(f)) {
    EXPECT_EQ(f.cols, o.camera.width_px);
    EXPECT_EQ(f.rows, o.camera.height_px);
    ++n;
  }
  EXPECT_EQ(n, 4);
  for (const auto& e : std::filesystem::directory_iterator(trk)) {
    EXPECT_NE(e.path().filename().string().rfind(".tmp", 0), 0u) << e.path();
  }
}

// end_points_dropped: no sample lies closer to its track's first or last point than the option
// says; fewer points dropped give more samples; with 3 (half the 7-point window) no shifted
// window reaches /samples (no flag 2).
TEST(TrackPipelineTest, DropsTheRequestedTrackEndPoints) {
  synth::SceneOptions o = FineSmall(28);
  o.frames = 40;
  const auto rec = Render(o, "end_points");
  ASSERT_TRUE(rec);
  const core::Provenance p = core::Provenance::Current("test", "");
  long previous = -1;
  for (int drop : {3, 2, 0}) {
    TrackOptions to;
    to.end_points_dropped = drop;
    const auto out = rec->dir / ("drop" + std::to_string(drop));
    auto sum = RunTracking(rec->frames, rec->cal, to, out, p);
    ASSERT_TRUE(sum) << sum.error().message;
    auto f = core::H5File::Open(out / "track.h5");
    ASSERT_TRUE(f);
    auto tracks = f->root().ReadTable("tracks");
    auto samples = f->root().ReadTable("samples");
    ASSERT_TRUE(tracks && samples);
    std::map<long, std::pair<long, long>> span;  // particle -> first, last frame
    const auto& tp = tracks->Get("particle").values;
    const auto& tf = tracks->Get("frame").values;
    for (size_t i = 0; i < tp.size(); ++i) {
      auto [it, fresh] = span.try_emplace(static_cast<long>(tp[i]), static_cast<long>(tf[i]),
                                          static_cast<long>(tf[i]));
      it->second.first = std::min(it->second.first, static_cast<long>(tf[i]));
      it->second.second = std::max(it->second.second, static_cast<long>(tf[i]));
    }
    const auto& sp = samples->Get("particle").values;
    const auto& sf = samples->Get("frame").values;
    const auto& fl = samples->Get("flags").values;
    long shifted = 0;
    for (size_t i = 0; i < sp.size(); ++i) {
      const auto [a, b] = span.at(static_cast<long>(sp[i]));
      // Frames, not points: with gaps a point is at least as many points from the end.
      EXPECT_GE(std::min(sf[i] - a, b - sf[i]), drop) << "particle " << sp[i];
      shifted += (static_cast<int>(fl[i]) & 2) != 0;
    }
    if (drop == 3) {
      EXPECT_EQ(shifted, 0);
    } else {
      EXPECT_GT(shifted, 0);
    }
    EXPECT_GT(static_cast<long>(sp.size()), previous) << drop;
    previous = static_cast<long>(sp.size());
  }
}

// The hysteresis threshold end to end: the detections table carries the weak flag, the summary
// its link counts, every track starts at a strong detection, and the strong detections are
// those of the run without a weak threshold (the same rows, bit for bit).
TEST(TrackPipelineTest, WeakThresholdReachesTheOutputs) {
  synth::SceneOptions o = FineSmall(29);
  o.frames = 40;
  const auto rec = Render(o, "weak");
  ASSERT_TRUE(rec);
  const core::Provenance p = core::Provenance::Current("test", "");
  TrackOptions off, on;
  on.detect.weak_threshold_sigma = 4;
  auto s_off = RunTracking(rec->frames, rec->cal, off, rec->dir / "off", p);
  auto s_on = RunTracking(rec->frames, rec->cal, on, rec->dir / "on", p);
  ASSERT_TRUE(s_off && s_on);
  EXPECT_EQ(s_off->link.weak_links, 0);
  EXPECT_GT(s_on->link.weak_links, 0);
  EXPECT_GT(s_on->link.weak_unlinked, 0);
  auto read = [](const std::filesystem::path& dir, const char* table) {
    auto f = core::H5File::Open(dir / "track.h5");
    EXPECT_TRUE(f);
    return *f->root().ReadTable(table);
  };
  const core::Table d_off = read(rec->dir / "off", "detections");
  const core::Table d_on = read(rec->dir / "on", "detections");
  using Key = std::tuple<double, double, double>;  // frame, x, y
  std::map<Key, bool> weak_on;
  long strong_on = 0;
  for (size_t i = 0; i < d_on.num_rows(); ++i) {
    const bool w = d_on.Get("weak").values[i] != 0;
    weak_on[{d_on.Get("frame").values[i], d_on.Get("x").values[i], d_on.Get("y").values[i]}] = w;
    strong_on += !w;
  }
  ASSERT_EQ(strong_on, static_cast<long>(d_off.num_rows()));
  for (size_t i = 0; i < d_off.num_rows(); ++i) {
    EXPECT_EQ(d_off.Get("weak").values[i], 0.0);
    const Key k{d_off.Get("frame").values[i], d_off.Get("x").values[i], d_off.Get("y").values[i]};
    ASSERT_TRUE(weak_on.count(k)) << "strong detection lost or moved in frame " << std::get<0>(k);
    EXPECT_FALSE(weak_on[k]);
  }
  // Every track's first point (tracks are written in point order) is a strong detection.
  const core::Table t_on = read(rec->dir / "on", "tracks");
  std::map<double, Key> first;
  for (size_t i = 0; i < t_on.num_rows(); ++i) {
    first.try_emplace(
        t_on.Get("particle").values[i],
        Key{t_on.Get("frame").values[i], t_on.Get("x").values[i], t_on.Get("y").values[i]});
  }
  ASSERT_FALSE(first.empty());
  for (const auto& [id, k] : first) {
    ASSERT_TRUE(weak_on.count(k)) << "track " << id;
    EXPECT_FALSE(weak_on[k]) << "track " << id << " starts at a weak detection";
  }
  const std::string json = s_on->ToJson();
  EXPECT_NE(json.find("\"weak_links\""), std::string::npos);
  EXPECT_NE(json.find("\"weak_trimmed\""), std::string::npos);
}

TEST(TrackPipelineTest, EstimatesTheBedLineWhenNotGiven) {
  synth::SceneOptions o = FineSmall(22);
  o.frames = 20;
  auto synth_dir = TempDir("synth_bed");
  core::Provenance p = core::Provenance::Current("test", "");
  ASSERT_TRUE(synth::RunSynth(o, synth_dir, p));
  auto cal = core::ReadCalibrationFile(synth_dir / "calibration.toml");
  cal->bed_row_px = -1;
  auto summary = RunTracking(synth_dir / "frames", *cal, TrackOptions{}, TempDir("out_bed"), p);
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_TRUE(summary->bed_estimated);
  // Within half a grain diameter (3.8 px) across the whole image: the textured bed band makes
  // its top fuzzy at the grain scale (docs/model.md 8.4 carries +-d into the window).
  const double half_d_px = 0.5 * o.sand.d_m / o.camera.pixel_size_m;
  for (double c : {0.0, 319.0}) {
    EXPECT_NEAR(summary->bed_row_px + summary->bed_tilt * c, 180 + 0.004 * c, half_d_px) << c;
  }
}

TEST(TrackPipelineTest, NoGrainsGivesEmptyTablesAndAWarning) {
  synth::SceneOptions o = FineSmall(23);
  o.launch.grains_in_flight = 0;
  o.frames = 12;
  auto synth_dir = TempDir("synth_empty");
  core::Provenance p = core::Provenance::Current("test", "");
  ASSERT_TRUE(synth::RunSynth(o, synth_dir, p));
  auto cal = core::ReadCalibrationFile(synth_dir / "calibration.toml");
  auto out = TempDir("out_empty");
  auto summary = RunTracking(synth_dir / "frames", *cal, TrackOptions{}, out, p);
  ASSERT_TRUE(summary) << summary.error().message;
  EXPECT_EQ(summary->detections, 0);
  ASSERT_FALSE(summary->warnings.empty());
  auto f = core::H5File::Open(out / "track.h5");
  auto t = f->root().ReadTable("samples");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->num_rows(), 0u);
}

}  // namespace
}  // namespace splash::tracking

namespace splash::tracking {
namespace {

// Frames of dark round tracers (Gaussian dips of depth 0.3 on a level of 0.7, sigma 1.5 px) on
// a bright field, random walks of 0.7 px rms per frame, seeded noise, as 8-bit RGB PNGs with the
// tracers in the green channel only (red and blue flat).
std::vector<std::array<double, 2>> WriteTracerFrames(const std::filesystem::path& dir, int frames,
                                                     int n, uint64_t seed, double step_px = 0.7) {
  std::filesystem::create_directories(dir);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0, 1);
  std::normal_distribution<double> step(0, step_px);
  std::vector<std::array<double, 2>> pos;
  for (int k = 0; k < n; ++k) {
    pos.push_back({20 + (k % 8) * 30 + 10 * u(rng), 20 + (k / 8) * 30 + 10 * u(rng)});
  }
  std::vector<std::array<double, 2>> truth;  // frame-major
  cv::RNG noise(static_cast<uint64_t>(seed + 1));
  for (int f = 0; f < frames; ++f) {
    cv::Mat g(200, 260, CV_32F, cv::Scalar(0.7));
    for (auto& p : pos) {
      if (f > 0) {
        p[0] += step(rng);
        p[1] += step(rng);
      }
      truth.push_back(p);
      for (int r = 0; r < g.rows; ++r) {
        for (int c = 0; c < g.cols; ++c) {
          const double d2 = (c - p[0]) * (c - p[0]) + (r - p[1]) * (r - p[1]);
          if (d2 < 64) g.at<float>(r, c) -= static_cast<float>(0.3 * std::exp(-d2 / (2 * 2.25)));
        }
      }
    }
    cv::Mat nz(g.size(), CV_32F);
    noise.fill(nz, cv::RNG::NORMAL, 0.0, 0.01);
    g += nz;
    cv::Mat g8, flat(g.size(), CV_8U, cv::Scalar(90)), bgr;
    g.convertTo(g8, CV_8U, 255.0);
    cv::merge(std::vector<cv::Mat>{flat, g8, flat}, bgr);  // B, G, R
    EXPECT_TRUE(cv::imwrite((dir / fmt::format("f_{:03d}.png", f)).string(), bgr));
  }
  return truth;
}

// Pixel mode on round dark tracers: no calibration, so positions in px, the band-pass
// background, the constant-velocity model, streak fits off, no samples table and no
// calibration group; every tracer found at every frame within 0.1 px, each one one track, and
// the tracks of any length in /tracks.
TEST(TrackPipelineTest, PixelModeTracksRoundTracersWithoutACalibration) {
  const auto dir = TempDir("pixel_mode");
  const int frames = 12, n = 40;
  const auto truth = WriteTracerFrames(dir / "frames", frames, n, 5);
  TrackOptions to;
  to.input.dark_particles = true;
  to.input.channel = 1;  // green, in R, G, B order
  to.link.search_radius_px = 5;
  auto s = RunTracking(dir / "frames", std::nullopt, to, dir / "out",
                       core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_TRUE(s->pixel_mode);
  EXPECT_EQ(s->background, "bandpass");
  EXPECT_EQ(s->motion, "constant-velocity");
  EXPECT_FALSE(s->streaks);
  EXPECT_GT(s->polarity, 0.5);  // bright after the inversion: no --dark warning
  for (const std::string& w : s->warnings) EXPECT_EQ(w.find("--dark"), std::string::npos) << w;
  EXPECT_EQ(s->samples, 0);
  auto f = core::H5File::Open(dir / "out" / "track.h5");
  ASSERT_TRUE(f);
  EXPECT_FALSE(f->root().ReadTable("samples"));
  auto units = f->root().GetStringAttribute("units");
  ASSERT_TRUE(units);
  EXPECT_EQ(*units, "pixel");
  auto det = f->root().ReadTable("detections");
  ASSERT_TRUE(det);
  const auto &df = det->Get("frame").values, &dx = det->Get("x").values, &dy = det->Get("y").values;
  int found = 0;
  for (int fr = 0; fr < frames; ++fr) {
    for (int k = 0; k < n; ++k) {
      const auto& p = truth[static_cast<size_t>(fr) * n + k];
      for (size_t i = 0; i < df.size(); ++i) {
        if (df[i] == fr && std::hypot(dx[i] - p[0], dy[i] - p[1]) < 0.1) {
          ++found;
          break;
        }
      }
    }
  }
  EXPECT_EQ(found, frames * n);
  auto tracks = f->root().ReadTable("tracks");
  ASSERT_TRUE(tracks);
  std::map<long, int> length;
  for (double id : tracks->Get("particle").values) ++length[static_cast<long>(id)];
  int whole = 0;
  for (const auto& [id, len] : length) whole += len == frames;
  EXPECT_EQ(whole, n);
}

// Tracers under a microscope (1 um/px, 24 frames/s, 2 um grains in water); no bed line.
core::CameraCalibration TracerCalibration() {
  core::CameraCalibration cal;
  cal.pixel_size_m = 1e-6;
  cal.frame_rate_hz = 24;
  cal.d_m = 2e-6;
  cal.rho_p = 1050;
  cal.rho_f = 1000;
  return cal;
}

// One frame of tracers: "auto" takes the band-pass (pixel mode, and a calibrated recording too
// short for a temporal median) and finds them all; the temporal median of one frame leaves
// nothing.
TEST(TrackPipelineTest, OneFrameIsTrackedWithTheBandpass) {
  const auto dir = TempDir("one_frame");
  WriteTracerFrames(dir / "frames", 1, 40, 6);
  TrackOptions to;
  to.input.dark_particles = true;
  to.input.channel = 1;
  auto s = RunTracking(dir / "frames", std::nullopt, to, dir / "out",
                       core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->background, "bandpass");
  EXPECT_EQ(s->detections, 40);
  core::CameraCalibration cal = TracerCalibration();
  cal.bed_row_px = 199;
  s = RunTracking(dir / "frames", cal, to, dir / "out_cal", core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_FALSE(s->pixel_mode);
  EXPECT_EQ(s->background, "bandpass");
  EXPECT_EQ(s->detections, 40);
  EXPECT_FALSE(s->streaks);  // exposure_s = 0: no blur
  // The temporal median of one frame is the frame: nothing is left to detect.
  to.background = "median";
  s = RunTracking(dir / "frames", std::nullopt, to, dir / "out_median",
                  core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_EQ(s->detections, 0);
}

// Forgetting --dark on dark tracers: a warning that names --dark.
TEST(TrackPipelineTest, WarnsWhenTheParticlesLookDark) {
  const auto dir = TempDir("polarity");
  WriteTracerFrames(dir / "frames", 3, 40, 7);
  TrackOptions to;
  to.input.channel = 1;
  auto s = RunTracking(dir / "frames", std::nullopt, to, dir / "out",
                       core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  EXPECT_LT(s->polarity, kWrongPolarity);
  bool named = false;
  for (const std::string& w : s->warnings)
    named = named || w.find("use --dark") != std::string::npos;
  EXPECT_TRUE(named);
}

// The channel is counted R, G, B: channel 1 is the green plane of an RGB PNG, 0 the red.
TEST(FrameSourceTest, ChannelsAreCountedRgb) {
  const auto dir = TempDir("rgb");
  cv::Mat bgr(4, 5, CV_8UC3, cv::Scalar(30, 20, 10));  // B = 30, G = 20, R = 10
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), bgr));
  for (int ch : {0, 1, 2}) {
    FrameSourceOptions o;
    o.channel = ch;
    auto src = FrameSource::Open(dir, o);
    ASSERT_TRUE(src);
    cv::Mat f;
    int idx = 0;
    ASSERT_TRUE(*(*src)->Next(&f, &idx));
    EXPECT_FLOAT_EQ(f.at<float>(0, 0), (10 + 10 * ch) / 255.0f) << "channel " << ch;
    EXPECT_EQ((*src)->full_scale(), 255.0);
  }
}

// Frames in memory (FrameInput::InMemory, the Python module's arrays) are read in place, with
// colour in RGB order, stride and range as from files; tracking them gives the tables a folder
// of the same frames gives.
TEST(FrameSourceTest, InMemoryFramesAreReadInPlaceAndTrackedAsFiles) {
  cv::Mat rgb(4, 5, CV_8UC3, cv::Scalar(10, 20, 30));  // in RGB order: R = 10, G = 20, B = 30
  std::vector<cv::Mat> one = {rgb};
  for (int ch : {0, 1, 2}) {
    FrameSourceOptions o;
    o.channel = ch;
    auto src = FrameInput::InMemory(&one, "<array>").Open(o);
    ASSERT_TRUE(src) << src.error().message;
    cv::Mat f;
    int idx = 0;
    ASSERT_TRUE(*(*src)->Next(&f, &idx));
    EXPECT_FLOAT_EQ(f.at<float>(0, 0), (10 + 10 * ch) / 255.0f) << "channel " << ch;
    EXPECT_EQ((*src)->last_raw()->data, rgb.data);  // the caller's buffer, not a copy
  }
  std::vector<cv::Mat> none;
  auto empty = FrameInput::InMemory(&none, "<array>").Open({});
  ASSERT_FALSE(empty);
  EXPECT_NE(empty.error().message.find("<array>: no frames"), std::string::npos);
  FrameSourceOptions beyond;
  beyond.first = 3;
  auto past = FrameInput::InMemory(&one, "<array>").Open(beyond);
  ASSERT_FALSE(past);
  EXPECT_NE(past.error().message.find("input.first = 3"), std::string::npos);

  const auto dir = TempDir("in_memory");
  WriteTracerFrames(dir / "frames", 6, 40, 9);
  std::vector<cv::Mat> frames;
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(dir / "frames")) {
    files.push_back(e.path());
  }
  std::sort(files.begin(), files.end(), [](const auto& a, const auto& b) {
    return NaturalLess(a.filename().string(), b.filename().string());
  });
  for (const auto& p : files) {
    cv::Mat bgr = cv::imread(p.string(), cv::IMREAD_UNCHANGED);
    if (bgr.channels() == 3) cv::cvtColor(bgr, bgr, cv::COLOR_BGR2RGB);
    frames.push_back(bgr);
  }
  TrackOptions to;
  to.input.dark_particles = true;
  to.input.channel = 1;
  to.input.stride = 2;
  const auto p = core::Provenance::Current("test", "");
  auto from_files = RunTracking(dir / "frames", std::nullopt, to, dir / "files", p);
  ASSERT_TRUE(from_files) << from_files.error().message;
  auto from_memory =
      RunTracking(FrameInput::InMemory(&frames, "<array>"), std::nullopt, to, dir / "mem", p);
  ASSERT_TRUE(from_memory) << from_memory.error().message;
  EXPECT_EQ(from_memory->frames, 3);
  for (const char* table : {"detections", "tracks"}) {
    auto a = core::H5File::Open(dir / "files" / "track.h5")->root().ReadTable(table);
    auto b = core::H5File::Open(dir / "mem" / "track.h5")->root().ReadTable(table);
    ASSERT_TRUE(a && b);
    ASSERT_EQ(a->num_columns(), b->num_columns());
    EXPECT_GT(a->num_rows(), 0u);
    for (size_t c = 0; c < a->num_columns(); ++c) {
      EXPECT_EQ(a->columns()[c].values, b->columns()[c].values) << table << " " << c;
    }
  }
}

// Linking the detections of a run again (LinkDetections, `splash track --detections`) gives its
// tracks table; bad tables and impossible requests are refused naming the column, row or key.
TEST(TrackPipelineTest, LinkingGivenDetectionsReproducesTheTracks) {
  const auto dir = TempDir("link_given");
  WriteTracerFrames(dir / "frames", 8, 40, 10);
  TrackOptions to;
  to.input.dark_particles = true;
  to.input.channel = 1;
  to.motion = "nearest";
  to.link.search_radius_px = 4;
  const auto p = core::Provenance::Current("test", "");
  auto run = RunTracking(dir / "frames", std::nullopt, to, dir / "run", p);
  ASSERT_TRUE(run) << run.error().message;
  auto f = core::H5File::Open(dir / "run" / "track.h5");
  auto dets = f->root().ReadTable("detections");
  auto tracks = f->root().ReadTable("tracks");
  ASSERT_TRUE(dets && tracks);
  auto linked = LinkDetections(*dets, "dets", std::nullopt, to, dir / "linked", p);
  ASSERT_TRUE(linked) << linked.error().message;
  EXPECT_EQ(linked->tracks, run->tracks);
  EXPECT_EQ(linked->detections, run->detections);
  auto again = core::H5File::Open(dir / "linked" / "track.h5")->root().ReadTable("tracks");
  ASSERT_TRUE(again);
  for (size_t c = 0; c < tracks->num_columns(); ++c) {
    const auto& a = tracks->columns()[c].values;
    const auto& b = again->columns()[c].values;
    ASSERT_EQ(a.size(), b.size());
    for (size_t i = 0; i < a.size(); ++i) {
      EXPECT_TRUE(a[i] == b[i] || (std::isnan(a[i]) && std::isnan(b[i]))) << c << " " << i;
    }
  }
  // Only frame, x, y are needed; a frame without detections in the middle counts as missed.
  core::Table minimal;
  minimal.AddColumn("frame", "frame", {0, 1, 3}, true);
  minimal.AddColumn("x", "px", {10, 11, 13});
  minimal.AddColumn("y", "px", {20, 20, 20});
  TrackOptions gap = to;
  gap.link.max_gap = 0;
  auto split = LinkDetections(minimal, "minimal", std::nullopt, gap, dir / "gap0", p);
  ASSERT_TRUE(split) << split.error().message;
  EXPECT_EQ(split->frames, 4);
  EXPECT_EQ(split->tracks, 2);  // frame 2 missed, no gap bridged
  gap.link.max_gap = 1;
  auto bridged = LinkDetections(minimal, "minimal", std::nullopt, gap, dir / "gap1", p);
  ASSERT_TRUE(bridged) << bridged.error().message;
  EXPECT_EQ(bridged->tracks, 1);

  // trackpy's features carry size (a radius of gyration) without sigma_fit: it is written back
  // as given (to rounding), not as if it were a width.
  core::Table tp = minimal;
  tp.AddColumn("size", "px", {2.1, 2.5, 3.0});
  auto sized = LinkDetections(tp, "tp", std::nullopt, gap, dir / "sized", p);
  ASSERT_TRUE(sized) << sized.error().message;
  auto sizes = core::H5File::Open(dir / "sized" / "track.h5")->root().ReadTable("detections");
  ASSERT_TRUE(sizes);
  for (size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(sizes->Get("size").values[i], tp.Get("size").values[i], 1e-12) << i;
  }
  core::Table no_x;
  no_x.AddColumn("frame", "frame", {0}, true);
  no_x.AddColumn("y", "px", {1});
  auto e = LinkDetections(no_x, "t.csv", std::nullopt, to, dir / "e1", p);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("t.csv: no 'x' column"), std::string::npos);
  TrackOptions overlay = to;
  overlay.overlay_frames = 2;
  e = LinkDetections(minimal, "m", std::nullopt, overlay, dir / "e2", p);
  ASSERT_FALSE(e);
  EXPECT_EQ(e.error().code, core::ErrorCode::kInvalidArgument);
  core::CameraCalibration cal = TracerCalibration();
  cal.bed_row_px = -1;
  e = LinkDetections(minimal, "m", cal, to, dir / "e3", p);
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().message.find("bed_row_px"), std::string::npos);
}

// `--csv` writes a samples.csv with its calibration line, which the samples reader (splash
// gamma's) takes back with the same rows.
TEST(TrackPipelineTest, SamplesCsvReadsBack) {
  synth::SceneOptions o = FineSmall(31);
  o.frames = 30;
  const auto rec = Render(o, "samples_csv");
  ASSERT_TRUE(rec);
  TrackOptions to;
  to.write_csv = true;
  auto s = RunTracking(rec->frames, rec->cal, to, rec->dir / "trk",
                       core::Provenance::Current("test", ""));
  ASSERT_TRUE(s) << s.error().message;
  ASSERT_GT(s->samples, 0);
  auto csv = core::ReadSamples(rec->dir / "trk" / "samples.csv");
  ASSERT_TRUE(csv) << csv.error().message;
  EXPECT_EQ(static_cast<long>(csv->table.num_rows()), s->samples);
  EXPECT_DOUBLE_EQ(csv->calibration.d, rec->cal.d_m);
}

}  // namespace
}  // namespace splash::tracking

namespace splash::tracking {
namespace {

// The region of interest and the bed mask drop detections before linking, and are counted.
TEST(TrackPipelineTest, RegionOfInterestAndBedMaskDropDetections) {
  synth::SceneOptions o = FineSmall(29);
  o.frames = 20;
  auto synth_dir = TempDir("synth_roi");
  core::Provenance p = core::Provenance::Current("test", "");
  ASSERT_TRUE(synth::RunSynth(o, synth_dir, p));
  auto cal = core::ReadCalibrationFile(synth_dir / "calibration.toml");
  ASSERT_TRUE(cal);
  TrackOptions all;
  auto whole = RunTracking(synth_dir / "frames", *cal, all, TempDir("roi_all"), p);
  ASSERT_TRUE(whole) << whole.error().message;
  EXPECT_EQ(whole->masked_detections, 0);
  TrackOptions left = all;
  left.roi = "0,0,150,-1";
  auto out = TempDir("roi_left");
  auto part = RunTracking(synth_dir / "frames", *cal, left, out, p);
  ASSERT_TRUE(part) << part.error().message;
  EXPECT_GT(part->masked_detections, 0);
  EXPECT_EQ(part->detections + part->masked_detections, whole->detections);
  auto dets = core::H5File::Open(out / "track.h5")->root().ReadTable("detections");
  ASSERT_TRUE(dets);
  ASSERT_GT(dets->num_rows(), 0u);
  for (double x : dets->Get("x").values) EXPECT_LE(x, 150.5);
  // A mask at the bed line itself: what it drops is counted.
  TrackOptions high = all;
  high.bed_mask_px = 0;
  auto bed = RunTracking(synth_dir / "frames", *cal, high, TempDir("roi_bed"), p);
  ASSERT_TRUE(bed) << bed.error().message;
  EXPECT_EQ(bed->detections + bed->masked_detections, whole->detections);
  // Bad values are named; the bed mask needs a calibration.
  TrackOptions bad = all;
  bad.roi = "10,10,5,5";
  auto st = RunTracking(synth_dir / "frames", *cal, bad, TempDir("roi_bad"), p);
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("--roi"), std::string::npos);
  auto pix = RunTracking(synth_dir / "frames", std::nullopt, high, TempDir("roi_pix"), p);
  ASSERT_FALSE(pix);
  EXPECT_NE(pix.error().message.find("--bed-mask"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking

namespace splash::tracking {
namespace {

TEST(TrackPipelineTest, NewTrackGateScalesWithTheCalibrationsFastestGrains) {
  EXPECT_EQ(TrackOptions::NewTrackRadius(std::nullopt), 25);
  core::CameraCalibration c;
  c.frame_rate_hz = 2000;
  c.pixel_size_m = 40e-6;
  c.u_star = 0;  // unknown
  EXPECT_EQ(TrackOptions::NewTrackRadius(c), 25);
  c.u_star = 0.45;  // a grain at 10 u* = 4.5 m/s steps 56.25 px per frame
  EXPECT_DOUBLE_EQ(TrackOptions::NewTrackRadius(c), 56.25);
  c.u_star = 0.1;  // slow: the fixed gate
  EXPECT_EQ(TrackOptions::NewTrackRadius(c), 25);
  // The automatic value passes validation; a negative gate is named.
  TrackOptions o;
  EXPECT_EQ(o.link.new_track_radius_px, 0);
  EXPECT_TRUE(o.Validate());
  o.link.new_track_radius_px = -3;
  auto st = o.Validate();
  ASSERT_FALSE(st);
  EXPECT_NE(st.error().message.find("new_track_radius_px"), std::string::npos);
}

}  // namespace
}  // namespace splash::tracking
