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
#include "tracking/track_pipeline_test_util.h"

namespace splash::tracking {
namespace {

using testing::FineSmall;
using testing::Recording;
using testing::Render;
using testing::TempDir;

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
