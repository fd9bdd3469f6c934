#include "synth/synth.h"

#include <spdlog/spdlog.h>

#include <cmath>

#include "core/calibration_file.h"
#include "core/memory.h"
#include "core/samples.h"
#include "core/window_gamma.h"
#include "synth/renderer.h"
#include "synth/saltation_scene.h"
#include "synth/synth_io.h"

namespace splash::synth {
namespace {

// The visible rows in the samples format, each grain's mass from its diameter.
core::SamplesFile TruthSamples(const core::Table& truth, const SceneOptions& o) {
  const auto& d_p = truth.Get("d_p").values;
  std::vector<double> mass_kg(d_p.size());
  for (size_t i = 0; i < d_p.size(); ++i) {
    mass_kg[i] = o.sand.rho_p * M_PI * std::pow(d_p[i], 3) / 6;
  }
  return VisibleSamples(truth, CalibrationOf(o), mass_kg);
}

}  // namespace

core::Result<core::Table> SimulateTruth(const SceneOptions& o) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  SaltationScene scene(o);
  Renderer renderer(o);
  core::Table truth;
  TruthColumns cols = MakeTruthTable(&truth);
  for (int f = 0; f < o.frames; ++f) {
    const double t = f / o.camera.frame_rate_hz;
    scene.AdvanceTo(t);
    AppendTruth(cols, f, t, scene.grains(), renderer.Project(scene.grains()));
  }
  return truth;
}

double TruthGamma(const core::Table& truth, const SceneOptions& o, size_t* samples) {
  const auto& z = truth.Get("z").values;
  const auto& vz = truth.Get("vz").values;
  const auto& in_sheet = truth.Get("in_sheet").values;
  core::GammaMoments m;
  for (size_t i = 0; i < z.size(); ++i) {
    if (in_sheet[i] != 0 && core::InGammaWindow(z[i] / o.sand.d_m)) m.Add(vz[i]);
  }
  if (samples) *samples = m.n;
  return m.Gamma(o.g_reduced());
}

double SynthMemoryBytes(const SceneOptions& o) {
  const double n = o.launch.grains_in_flight;
  // Grains and their projections; the truth table (14 columns, about half of the domain's grains
  // in view, vectors grown by up to 2x) and its samples copy; frames kept for a stack or video.
  const double per_grain = sizeof(Grain) + 128.0;
  const double truth = 0.5 * n * o.frames * (14 + 9) * 8.0 * 2;
  const double pixels = double(o.camera.width_px) * o.camera.height_px;
  const double frames = (o.camera.multipage_tiff || o.camera.video)
                            ? o.frames * pixels * (o.camera.bit_depth == 16 ? 2 : 1)
                            : 0;
  return n * per_grain + truth + frames + 8 * pixels * 8.0;
}

core::Result<SynthSummary> RunSynth(const SceneOptions& o, const std::filesystem::path& dir,
                                    const core::Provenance& provenance, bool show_progress,
                                    bool overwrite) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  SPLASH_RETURN_IF_ERROR(core::CheckMemory(
      SynthMemoryBytes(o), fmt::format("a scene of {:g} grains (--grains, launch.grains_in_flight) "
                                       "over {} frames (--frames)",
                                       o.launch.grains_in_flight, o.frames)));
  SPLASH_RETURN_IF_ERROR(PrepareRecordingFolder(dir, overwrite));
  SaltationScene scene(o);
  Renderer renderer(o);
  core::Table truth;
  TruthColumns cols = MakeTruthTable(&truth);
  FrameWriter frames(dir, o.camera, o.frames, "synth frames", show_progress);
  for (int f = 0; f < o.frames; ++f) {
    const double t = f / o.camera.frame_rate_hz;
    scene.AdvanceTo(t);
    AppendTruth(cols, f, t, scene.grains(), renderer.Project(scene.grains()));
    SPLASH_RETURN_IF_ERROR(
        frames.Write(f, renderer.Finish(renderer.RenderSignal(scene.grains(), scene.model()), f)));
  }
  SPLASH_RETURN_IF_ERROR(frames.Finish());
  SynthSummary summary;
  summary.frames = o.frames;
  summary.truth_rows = truth.num_rows();
  summary.truth_gamma = TruthGamma(truth, o, &summary.gamma_samples);
  summary.visible_rows = CountVisible(truth);

  SPLASH_RETURN_IF_ERROR(WriteSynthRecord(
      dir, truth, TruthSamples(truth, o), CalibrationOf(o),
      {fmt::format("splash synth truth (docs/formats/synth.md); truth gamma(13d +- 5d) "
                   "= {} m^2/s^3 over {} visible samples",
                   summary.truth_gamma, summary.gamma_samples)},
      summary.truth_gamma, summary.gamma_samples, {}, provenance));
  return summary;
}

}  // namespace splash::synth
