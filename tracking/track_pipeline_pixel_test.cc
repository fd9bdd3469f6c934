// The track pipeline on round tracers and real-recording settings: pixel mode, the band-pass,
// dark particles and channels, in-memory frames, given detections, the samples CSV, the region
// of interest and the new-track gate.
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
