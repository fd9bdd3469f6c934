// Validation (ctest label `validation`): the selection correction on synthetic
// recordings with exact truth. For each preset and seed: synth -> splash track --selection 10 ->
// the unweighted and the selection-weighted gamma(13d +- 5d) against the truth's, and whether
// the truth lies in the weighted 95 % interval. Prints the figures of
// bench/results/<date>-tracking-selection.md and checks the targets: weighted gamma
// within 2 % of the truth on every recording, the truth inside its interval on every seed, and
// the mean bias over the seeds below a quarter of the mean half-width. Frames per recording:
// $SPLASH_SELECTION_FRAMES (4000); presets: $SPLASH_SELECTION_PRESETS ("fast,fine,disc"). Long
// (the disc preset most).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "compare/gamma_estimator.h"
#include "compare/selection_weights.h"
#include "core/calibration_file.h"
#include "core/samples.h"
#include "synth/preset_scenes.h"
#include "synth/synth.h"
#include "tracking/track_pipeline.h"

namespace splash::compare {
namespace {

TEST(SelectionValidation, WeightedGammaMeetsTheIssueTargets) {
  const char* env = std::getenv("SPLASH_SELECTION_FRAMES");
  const int frames = env ? std::atoi(env) : 4000;
  const char* presets_env = std::getenv("SPLASH_SELECTION_PRESETS");
  const std::string presets = presets_env ? presets_env : "fast,fine,disc";
  for (const std::string name : {"fast", "fine", "disc"}) {
    if (presets.find(name) == std::string::npos) continue;
    double sum_bias = 0, sum_half = 0;
    int n = 0;
    for (uint64_t seed : {1001, 1002}) {
      if (name == "disc" && seed == 1002) continue;  // one disc seed: 2.3x the cost of the others
      synth::SceneOptions o = synth::testing::PresetScene(name);
      o.frames = frames;
      o.seed = seed;
      auto dir = std::filesystem::temp_directory_path() /
                 ("splash_sel_" + name + "_" + std::to_string(seed));
      std::filesystem::remove_all(dir);
      core::Provenance p = core::Provenance::Current("validation", "");
      ASSERT_TRUE(synth::RunSynth(o, dir / "rec", p));
      auto cal = core::ReadCalibrationFile(dir / "rec" / "calibration.toml");
      ASSERT_TRUE(cal);
      tracking::TrackOptions to;
      to.selection.per_frame = 10;
      auto sum = tracking::RunTracking(dir / "rec" / "frames", *cal, to, dir / "trk", p);
      ASSERT_TRUE(sum) << sum.error().message;
      auto tracked = core::ReadSamples(dir / "trk" / "track.h5");
      auto truth = core::ReadSamples(dir / "rec" / "samples_truth.h5");
      ASSERT_TRUE(tracked && truth);
      GammaOptions go;
      go.resamples = 1999;
      auto g_truth = EstimateGamma(*truth, go);
      auto g_plain = EstimateGamma(*tracked, go);
      auto model = ReadSelectionModel(dir / "trk" / "selection.h5", go.z_lo, go.z_hi, {});
      ASSERT_TRUE(g_truth && g_plain && model);
      auto g_w = EstimateWeightedGamma(*tracked, *model, go);
      ASSERT_TRUE(g_w) << g_w.error().message;
      const double t = g_truth->gamma, w = g_w->result.gamma;
      const Interval& iv = g_w->result.time_block_t;
      std::printf(
          "%s seed %lu (%d frames, %zu blocks): truth %.4f, tracked %.4f (%+.1f %%), weighted "
          "%.4f [%.4f, %.4f] (%+.1f %%), injection sd %.4f\n",
          name.c_str(), static_cast<unsigned long>(seed), frames, g_plain->n_blocks, t,
          g_plain->gamma, 100 * (g_plain->gamma / t - 1), w, iv.lo, iv.hi, 100 * (w / t - 1),
          g_w->injection_sd);
      EXPECT_LT(std::fabs(w / t - 1), 0.02) << name << " " << seed;
      EXPECT_TRUE(iv.Contains(t)) << name << " " << seed;
      sum_bias += w - t;
      sum_half += 0.5 * (iv.hi - iv.lo);
      ++n;
      std::filesystem::remove_all(dir);
    }
    std::printf("%s: mean bias %.4f, mean half-width %.4f\n", name.c_str(), sum_bias / n,
                sum_half / n);
    EXPECT_LT(std::fabs(sum_bias / n), 0.25 * sum_half / n) << name;
  }
}

}  // namespace
}  // namespace splash::compare
