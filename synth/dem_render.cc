#include "synth/dem_render.h"

#include <fmt/format.h>

#include <cmath>
#include <vector>

#include "core/calibration_file.h"
#include "core/window_gamma.h"
#include "synth/dem_render_stages.h"
#include "synth/grain_flight.h"
#include "synth/renderer.h"
#include "synth/saltation_scene.h"
#include "synth/synth_io.h"

namespace splash::synth {
namespace {

core::Status CheckDemFile(const core::SamplesFile& dem, const std::string& source) {
  const core::Calibration& c = dem.calibration;
  if (c.unit_system != "dimensionless") {
    return core::Fail(core::ErrorCode::kData,
                      "{}: calibration.unit_system is '{}', but --from-dem needs a DEM samples "
                      "file in dimensionless units (samples.h5 of `splash dem run`)",
                      source, c.unit_system);
  }
  if (auto st = c.Validate(); !st) {
    return core::Fail(core::ErrorCode::kData, "{}: {}", source, st.error().message);
  }
  if (std::fabs(c.d - 1) > 1e-12 || std::fabs(c.rho_p - 1) > 1e-12) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: calibration.d = {} and calibration.rho_p = {} must be 1 in the DEM's "
                      "units",
                      source, c.d, c.rho_p);
  }
  if (!(c.frame_rate > 0)) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: calibration.frame_rate = {} must be > 0 (the DEM's sampling rate, U/d)",
                      source, c.frame_rate);
  }
  SPLASH_RETURN_IF_ERROR(core::ValidateSamples(dem.table, c, source));
  if (dem.table.num_rows() == 0) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: no samples (no grain passed through the 6-20 d band of the DEM run); "
                      "nothing to render",
                      source);
  }
  return core::Ok();
}

}  // namespace

core::Status DemRenderOptions::Validate() const {
  auto positive = [](double v, const char* name) -> core::Status {
    if (!(v > 0 && std::isfinite(v))) {
      return core::Fail(core::ErrorCode::kInvalidArgument, "{} must be > 0, got {}", name, v);
    }
    return core::Ok();
  };
  SPLASH_RETURN_IF_ERROR(positive(d_m, "d_m"));
  SPLASH_RETURN_IF_ERROR(positive(g, "g"));
  SPLASH_RETURN_IF_ERROR(positive(rho_p, "rho_p"));
  if (frame_stride < 1) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "frame_stride must be >= 1, got {}",
                      frame_stride);
  }
  if (max_frames < 0) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "max_frames must be >= 0, got {}",
                      max_frames);
  }
  if (!(box_length_d >= 0)) {
    return core::Fail(core::ErrorCode::kInvalidArgument, "box_length_d must be >= 0, got {}",
                      box_length_d);
  }
  return core::Ok();
}

double SamplesWindowGamma(const core::SamplesFile& s, size_t* samples) {
  const auto& z = s.table.Get("z").values;
  const auto& vz = s.table.Get("vz").values;
  const double d = s.calibration.d;
  core::GammaMoments m;
  for (size_t i = 0; i < z.size(); ++i) {
    if (core::InGammaWindow(z[i] / d)) m.Add(vz[i]);
  }
  if (samples) *samples = m.n;
  return m.Gamma(s.calibration.g_reduced());
}

namespace {

// A grain's mass [kg]: the DEM's mass column [rho_p d^3] scaled, or a sphere of diameter d_m.
double GrainMassKg(const dem_render::DemColumns& dem, size_t row, const DemRenderOptions& o) {
  return dem.mass ? (*dem.mass)[row] * o.rho_p * std::pow(o.d_m, 3)
                  : o.rho_p * M_PI * std::pow(o.d_m, 3) / 6;
}

// Renders the camera frames into dir/frames and fills the truth table (MakeTruthTable's columns)
// with the mass [kg] of each of its rows.
core::Status RenderFrames(const dem_render::DemColumns& dem,
                          const std::vector<std::vector<size_t>>& rows_of,
                          const SceneOptions& scene, const DemRenderOptions& o,
                          const DemSynthSummary& scales, const std::filesystem::path& dir,
                          bool show_progress, core::Table* truth, std::vector<double>* truth_mass) {
  Renderer renderer(scene);
  const FlightModel model(scene);
  TruthColumns cols = MakeTruthTable(truth);
  dem_render::PassagePlacer placer(scene, o.d_m, scales.velocity_scale, scales.box_length_d);
  FrameWriter frames(dir, scene.camera, rows_of.size(), "synth frames (DEM)", show_progress);
  std::vector<Grain> grains;
  std::vector<double> grain_mass;
  for (size_t j = 0; j < rows_of.size(); ++j) {
    grains.clear();
    grain_mass.clear();
    for (size_t i : rows_of[j]) {
      grains.push_back(placer.Place(static_cast<long>(dem.particle[i]), dem.x[i], dem.z[i],
                                    dem.vx[i], dem.vz[i]));
      grain_mass.push_back(GrainMassKg(dem, i, o));
    }
    const int frame = static_cast<int>(j);
    const std::vector<GrainImage> ims = renderer.Project(grains);
    AppendTruth(cols, frame, frame / scales.frame_rate_hz, grains, ims);
    for (size_t k = 0; k < grains.size(); ++k) {
      if (ims[k].in_image) truth_mass->push_back(grain_mass[k]);
    }
    SPLASH_RETURN_IF_ERROR(
        frames.Write(frame, renderer.Finish(renderer.RenderSignal(grains, model), frame)));
  }
  return frames.Finish();
}

// The rendered truth's counts and gamma and the DEM's gamma into `summary`, then the files of
// the record (WriteSynthRecord) with the DEM's scales in truth.h5 and truth.csv's header.
core::Status WriteDemRecord(const core::SamplesFile& dem, const DemRenderOptions& o,
                            const SceneOptions& scene, const core::Table& truth,
                            const std::vector<double>& truth_mass, const std::filesystem::path& dir,
                            const core::Provenance& provenance, const std::string& source,
                            DemSynthSummary* summary) {
  const double U = summary->velocity_scale, T = summary->time_scale, L = summary->box_length_d;
  const core::CameraCalibration cal = CalibrationOf(scene);
  const core::SamplesFile samples = VisibleSamples(truth, cal, truth_mass);
  summary->frames = scene.frames;
  summary->truth_rows = truth.num_rows();
  summary->visible_rows = CountVisible(truth);
  summary->truth_gamma = SamplesWindowGamma(samples, &summary->gamma_samples);
  summary->dem_gamma_code = SamplesWindowGamma(dem, &summary->dem_gamma_samples);
  summary->dem_gamma = summary->dem_gamma_code * U * U * U / o.d_m;

  const std::vector<std::string> header = {
      fmt::format("splash synth --from-dem truth (docs/formats/synth.md) of {}; d = {} m, "
                  "U = {} m/s, time unit {} s, frame stride {}, box {} d, field of view {} d",
                  source, o.d_m, U, T, o.frame_stride, L, summary->fov_width_d),
      fmt::format("truth gamma(13d +- 5d) = {} m^2/s^3 over {} visible samples; DEM gamma = {} "
                  "m^2/s^3 ({} U^3/d) over {} DEM samples",
                  summary->truth_gamma, summary->gamma_samples, summary->dem_gamma,
                  summary->dem_gamma_code, summary->dem_gamma_samples)};
  const std::vector<TruthScalar> extra = {{"dem_gamma", summary->dem_gamma, "m^2/s^3"},
                                          {"dem_gamma_code", summary->dem_gamma_code, "U^3/d"},
                                          {"velocity_scale", U, "m/s"},
                                          {"time_scale", T, "s"},
                                          {"box_length", L, "d"}};
  return WriteSynthRecord(dir, truth, samples, cal, header, summary->truth_gamma,
                          summary->gamma_samples, extra, provenance);
}

}  // namespace

core::Result<DemSynthSummary> RunDemSynth(const core::SamplesFile& dem, const DemRenderOptions& o,
                                          const std::filesystem::path& dir,
                                          const core::Provenance& provenance,
                                          const std::string& source, bool show_progress,
                                          bool overwrite) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  SPLASH_RETURN_IF_ERROR(CheckDemFile(dem, source));
  const dem_render::DemColumns cols = dem_render::ColumnsOf(dem.table);
  DemSynthSummary summary = dem_render::Scales(dem.calibration, o);
  const std::vector<std::vector<size_t>> rows_of =
      dem_render::RowsPerCameraFrame(cols.frame, o.frame_stride, o.max_frames);
  auto box = dem_render::BoxLength(cols.x, o.box_length_d, source);
  if (!box) return tl::unexpected(box.error());
  summary.box_length_d = *box;
  auto scene = dem_render::DemScene(o, summary, static_cast<long>(rows_of.size()));
  if (!scene) return tl::unexpected(scene.error());
  summary.fov_width_d = scene->camera.width_px * scene->camera.pixel_size_m / o.d_m;

  SPLASH_RETURN_IF_ERROR(PrepareRecordingFolder(dir, overwrite));
  core::Table truth;
  std::vector<double> truth_mass;  // kg, one per truth row
  SPLASH_RETURN_IF_ERROR(
      RenderFrames(cols, rows_of, *scene, o, summary, dir, show_progress, &truth, &truth_mass));
  SPLASH_RETURN_IF_ERROR(
      WriteDemRecord(dem, o, *scene, truth, truth_mass, dir, provenance, source, &summary));
  return summary;
}

}  // namespace splash::synth
