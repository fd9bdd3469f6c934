// Validation (ctest label `validation`): tracking accuracy against its targets on
// synthetic recordings with exact truth. Prints the figures reported in bench/results/.
//  - isolated-spot position error against SNR 5..50 (and the Cramer-Rao bound);
//  - link purity >= 99 %, completeness >= 95 % (in-sheet grain-frames; also reported for grains
//    bright enough to detect), vz RMS error <= 2 % of sd(vz) on the fine-sand and fast presets.
#include <gtest/gtest.h>

#include <cstdio>

#include "core/hdf5_file.h"
#include "core/samples.h"
#include "synth/preset_scenes.h"
#include "synth/renderer.h"
#include "synth/synth.h"
#include "tracking/detector.h"
#include "tracking/spot_test_util.h"
#include "tracking/track_evaluation.h"
#include "tracking/track_pipeline.h"

namespace splash::tracking {
namespace {

synth::SceneOptions Preset(const std::string& name) { return synth::testing::PresetScene(name); }

TEST(TrackingValidation, PresetsMeetTheLinkingAndVelocityTargets) {
  for (const std::string name : {"fine", "fast"}) {
    synth::SceneOptions o = Preset(name);
    auto dir = std::filesystem::temp_directory_path() / ("splash_val_" + name);
    std::filesystem::remove_all(dir);
    core::Provenance p = core::Provenance::Current("validation", "");
    auto s = synth::RunSynth(o, dir / "rec", p);
    ASSERT_TRUE(s) << s.error().message;
    auto cal = core::ReadCalibrationFile(dir / "rec" / "calibration.toml");
    auto sum = RunTracking(dir / "rec" / "frames", *cal, TrackOptions{}, dir / "trk", p);
    ASSERT_TRUE(sum) << sum.error().message;
    auto f = core::H5File::Open(dir / "trk" / "track.h5");
    auto truth = core::H5File::Open(dir / "rec" / "truth.h5")->root().ReadTable("truth");
    auto samples = f->root().ReadTable("samples");
    TrackScore sc =
        ScoreTracking(*f->root().ReadTable("tracks"), *samples, *truth, 1.5, 5, 0.1, o.sand.d_m);
    std::printf(
        "%s: purity %.4f (%.4f for links >= 2 d above the bed), completeness %.3f (in-sheet) %.3f "
        "(brightness >= 0.1), position rms "
        "%.3f px, vz rms error %.4f m/s = %.2f %% of sd(vz) %.4f (window 8-18 d: %.2f %%), "
        "median |error| %.4f m/s\n",
        name.c_str(), sc.purity(), sc.purity_above_bed(), sc.completeness(),
        sc.detectable_completeness(), sc.position_rms_px, sc.vz_rms_error,
        100 * sc.vz_rms_error / sc.vz_sd, sc.vz_sd, 100 * sc.vz_rms_error_window / sc.vz_sd_window,
        sc.vz_median_abs_error);
    std::printf(
        "%s: completeness %.3f of the in-sheet grain-frames of ideal SNR >= %.0f; only %.3f of "
        "the in-sheet grain-frames have ideal SNR >= %.0f (the ceiling of any per-frame "
        "detector at ~13 false alarms per frame)\n",
        name.c_str(), sc.visible_completeness(), TrackScore::kVisibleSnr, sc.ceiling(),
        TrackScore::kCeilingSnr);
    EXPECT_GE(sc.purity(), 0.99) << name;
    EXPECT_GE(sc.completeness(), 0.95) << name;
    EXPECT_LE(sc.vz_rms_error, 0.02 * sc.vz_sd) << name;
  }
}

TEST(TrackingValidation, PositionErrorAgainstSnr) {
  for (double snr : {5.0, 10.0, 20.0, 30.0, 50.0}) {
    const testing::SpotResult r = testing::RunSpots(snr, 7, 4);
    const double rms = r.rms / std::sqrt(2.0);  // per coordinate
    // Cramer-Rao bound per coordinate for a Gaussian spot of peak a in white noise: the Fisher
    // information is pi a^2 / (2 noise^2), whatever the width.
    const double a = 0.6;
    const double noise = std::sqrt(std::pow(a / snr, 2) + a / 4000 + 1.0 / (255.0 * 255 * 12));
    const double crb = std::sqrt(2 / M_PI) * noise / a;
    std::printf(
        "SNR %4.0f: rms %.4f px per coordinate (CRB %.4f px), locking %.3f, %d of %d found\n", snr,
        rms, crb, r.locking, r.found, r.placed);
    EXPECT_LE(rms, 1.15 * crb) << "SNR " << snr;
  }
}

}  // namespace
}  // namespace splash::tracking
