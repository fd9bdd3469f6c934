#include "synth/dem_render.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <vector>

#include "core/output_folder.h"
#include "core/progress.h"
#include "core/window_gamma.h"
#include "synth/grain_flight.h"
#include "synth/renderer.h"
#include "synth/saltation_scene.h"
#include "synth/synth.h"
#include "synth/synth_io.h"

namespace splash::synth {
namespace {

// splitmix64 of (seed, id): the per-passage draws, independent of the row order.
double Uniform01(uint64_t seed, uint64_t id, uint64_t stream) {
  uint64_t z = seed * 0x9e3779b97f4a7c15ULL + id * 0xd1b54a32d192ed03ULL + stream + 1;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

// Where a passage was at the previous camera frame and what it looks like.
struct Passage {
  double offset = 0;  // added to the DEM x (multiples of L_x), d
  double last_x = 0;  // unwrapped x at the previous camera frame, d
  long tile = 0;      // floor(x_m / W) of the previous camera frame
  long truth_id = -1;
  double y = 0, reflectivity = 1;
};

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

core::Result<DemSynthSummary> RunDemSynth(const core::SamplesFile& dem, const DemRenderOptions& o,
                                          const std::filesystem::path& dir,
                                          const core::Provenance& provenance,
                                          const std::string& source, bool show_progress,
                                          bool overwrite) {
  SPLASH_RETURN_IF_ERROR(o.Validate());
  SPLASH_RETURN_IF_ERROR(CheckDemFile(dem, source));
  const core::Table& tab = dem.table;
  const auto& particle = tab.Get("particle").values;
  const auto& frame = tab.Get("frame").values;
  const auto& xs = tab.Get("x").values;
  const auto& zs = tab.Get("z").values;
  const auto& vxs = tab.Get("vx").values;
  const auto& vzs = tab.Get("vz").values;
  const std::vector<double>* mass = tab.Has("mass") ? &tab.Get("mass").values : nullptr;

  DemSynthSummary summary;
  summary.s = dem.calibration.s();
  const double U = std::sqrt((summary.s - 1) * o.g * o.d_m);
  const double T = o.d_m / U;
  summary.velocity_scale = U;
  summary.time_scale = T;
  summary.frame_rate_hz = dem.calibration.frame_rate / T / o.frame_stride;

  // Camera frames: DEM frame frame_min + j * stride.
  const double frame_min = *std::min_element(frame.begin(), frame.end());
  const double frame_max = *std::max_element(frame.begin(), frame.end());
  long frames = static_cast<long>((frame_max - frame_min) / o.frame_stride) + 1;
  if (o.max_frames > 0) frames = std::min<long>(frames, o.max_frames);
  std::vector<std::vector<size_t>> rows_of(frames);
  for (size_t i = 0; i < frame.size(); ++i) {
    const long rel = static_cast<long>(frame[i] - frame_min);
    if (rel % o.frame_stride != 0 || rel / o.frame_stride >= frames) continue;
    rows_of[rel / o.frame_stride].push_back(i);
  }

  const double x_max = *std::max_element(xs.begin(), xs.end());
  const double x_min = *std::min_element(xs.begin(), xs.end());
  const double L = o.box_length_d > 0 ? o.box_length_d : x_max;
  if (o.box_length_d > 0 && (x_min < 0 || x_max > L)) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: column x spans [{}, {}] d, outside the periodic box [0, {}] d "
                      "(box_length_d)",
                      source, x_min, x_max, L);
  }
  summary.box_length_d = L;

  SceneOptions scene = o.scene;
  scene.frames = static_cast<int>(frames);
  scene.sand.d_m = o.d_m;
  scene.sand.rho_p = o.rho_p;
  scene.sand.rho_f = o.rho_p / summary.s;
  scene.sand.g = o.g;
  scene.camera.frame_rate_hz = summary.frame_rate_hz;
  SPLASH_RETURN_IF_ERROR(scene.Validate());
  const double px = scene.camera.pixel_size_m;
  const double W = scene.camera.width_px * px;
  summary.fov_width_d = W / o.d_m;

  core::OutputFolderOptions folder;
  folder.overwrite = overwrite;
  SPLASH_RETURN_IF_ERROR(core::PrepareOutputFolder(dir, SynthOutputs(), folder));
  std::error_code ec;
  std::filesystem::create_directories(dir / "frames", ec);
  if (ec) {
    return core::Fail(core::ErrorCode::kIo, "{}: cannot create output folder: {}", dir.string(),
                      ec.message());
  }
  Renderer renderer(scene);
  const FlightModel model(scene);
  core::Table truth;
  TruthColumns cols = MakeTruthTable(&truth);
  std::vector<double> truth_mass;  // kg, one per truth row
  std::map<long, Passage> passages;
  long next_id = 0;
  const double y_max = std::min(1.0, scene.optics.sheet_cutoff) * scene.optics.sheet_sigma_m;
  const bool keep = scene.camera.multipage_tiff || scene.camera.video;
  std::vector<cv::Mat> all_frames;
  const std::string ext = scene.camera.format == "tiff" ? ".tif" : ".png";
  core::ProgressReporter::Options po;
  po.label = "synth frames (DEM)";
  po.enabled = show_progress;
  core::ProgressReporter progress(static_cast<uint64_t>(frames), po);
  std::vector<Grain> grains;
  std::vector<double> grain_mass;
  for (long j = 0; j < frames; ++j) {
    grains.clear();
    grain_mass.clear();
    for (size_t i : rows_of[j]) {
      const long id = static_cast<long>(particle[i]);
      auto [it, fresh] = passages.try_emplace(id);
      Passage& p = it->second;
      if (fresh) {
        p.y = y_max * (2 * Uniform01(scene.seed, static_cast<uint64_t>(id), 0) - 1);
        const double u = Uniform01(scene.seed, static_cast<uint64_t>(id), 1);
        p.reflectivity =
            std::max(0.2, 1 + scene.optics.reflectivity_sd * std::sqrt(3.0) * (2 * u - 1));
      } else if (L > 0) {
        const double dx = xs[i] + p.offset - p.last_x;
        if (dx > L / 2) p.offset -= L;
        if (dx < -L / 2) p.offset += L;
      }
      p.last_x = xs[i] + p.offset;
      const double x_m = p.last_x * o.d_m;
      const long tile = static_cast<long>(std::floor(x_m / W));
      if (fresh || tile != p.tile) p.truth_id = next_id++;
      p.tile = tile;
      Grain g;
      g.id = p.truth_id;
      g.state.x = (x_m - tile * W) - 0.5 * px;
      g.state.y = p.y;
      g.state.z = zs[i] * o.d_m;
      g.state.vx = vxs[i] * U;
      g.state.vz = vzs[i] * U;
      g.d_p = o.d_m;
      g.reflectivity = p.reflectivity;
      grains.push_back(g);
      grain_mass.push_back(mass ? (*mass)[i] * o.rho_p * std::pow(o.d_m, 3)
                                : o.rho_p * M_PI * std::pow(o.d_m, 3) / 6);
    }
    const double t = j / summary.frame_rate_hz;
    const std::vector<GrainImage> ims = renderer.Project(grains);
    AppendTruth(cols, static_cast<int>(j), t, grains, ims);
    for (size_t k = 0; k < grains.size(); ++k) {
      if (ims[k].in_image) truth_mass.push_back(grain_mass[k]);
    }
    cv::Mat img = renderer.Finish(renderer.RenderSignal(grains, model), static_cast<int>(j));
    SPLASH_RETURN_IF_ERROR(WriteImage(dir / "frames" / fmt::format("frame_{:06d}{}", j, ext), img));
    if (keep) all_frames.push_back(img);
    progress.Add();
  }
  progress.Finish();
  SPLASH_RETURN_IF_ERROR(WriteFrameStacks(dir, all_frames, scene.camera));

  // The visible rows in the samples format (SI).
  const core::CameraCalibration cal = CalibrationOf(scene);
  core::SamplesFile samples;
  samples.calibration = cal.ToSamplesCalibration();
  const auto& in_sheet = truth.Get("in_sheet").values;
  for (const char* name : {"particle", "frame", "t", "x", "z", "vx", "vz"}) {
    const core::Column& src = truth.Get(name);
    core::Column& dst = samples.table.AddColumn(name, src.unit, src.integer);
    for (size_t i = 0; i < src.values.size(); ++i) {
      if (in_sheet[i] != 0) dst.values.push_back(src.values[i]);
    }
  }
  core::Column& mass_col = samples.table.AddColumn("mass", "kg");
  for (size_t i = 0; i < truth_mass.size(); ++i) {
    if (in_sheet[i] != 0) mass_col.values.push_back(truth_mass[i]);
  }

  summary.frames = static_cast<int>(frames);
  summary.truth_rows = truth.num_rows();
  for (double v : in_sheet) summary.visible_rows += v != 0;
  summary.truth_gamma = SamplesWindowGamma(samples, &summary.gamma_samples);
  summary.dem_gamma_code = SamplesWindowGamma(dem, &summary.dem_gamma_samples);
  summary.dem_gamma = summary.dem_gamma_code * U * U * U / o.d_m;

  const std::vector<std::string> header = {
      fmt::format("splash synth --from-dem truth (docs/formats/synth.md) of {}; d = {} m, "
                  "U = {} m/s, time unit {} s, frame stride {}, box {} d, field of view {} d",
                  source, o.d_m, U, T, o.frame_stride, L, summary.fov_width_d),
      fmt::format("truth gamma(13d +- 5d) = {} m^2/s^3 over {} visible samples; DEM gamma = {} "
                  "m^2/s^3 ({} U^3/d) over {} DEM samples",
                  summary.truth_gamma, summary.gamma_samples, summary.dem_gamma,
                  summary.dem_gamma_code, summary.dem_gamma_samples)};
  const std::vector<TruthScalar> extra = {{"dem_gamma", summary.dem_gamma, "m^2/s^3"},
                                          {"dem_gamma_code", summary.dem_gamma_code, "U^3/d"},
                                          {"velocity_scale", U, "m/s"},
                                          {"time_scale", T, "s"},
                                          {"box_length", L, "d"}};
  SPLASH_RETURN_IF_ERROR(WriteSynthRecord(dir, truth, samples, cal, header, summary.truth_gamma,
                                          summary.gamma_samples, extra, provenance));
  return summary;
}

}  // namespace splash::synth
