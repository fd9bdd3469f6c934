#include "synth/dem_render_stages.h"

#include <algorithm>
#include <cmath>

namespace splash::synth::dem_render {
namespace {

// splitmix64 of (seed, id): the per-passage draws, independent of the row order.
double Uniform01(uint64_t seed, uint64_t id, uint64_t stream) {
  uint64_t z = seed * 0x9e3779b97f4a7c15ULL + id * 0xd1b54a32d192ed03ULL + stream + 1;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

}  // namespace

DemColumns ColumnsOf(const core::Table& t) {
  return {t.Get("particle").values,
          t.Get("frame").values,
          t.Get("x").values,
          t.Get("z").values,
          t.Get("vx").values,
          t.Get("vz").values,
          t.Has("mass") ? &t.Get("mass").values : nullptr};
}

DemSynthSummary Scales(const core::Calibration& dem, const DemRenderOptions& o) {
  DemSynthSummary s;
  s.s = dem.s();
  s.velocity_scale = std::sqrt((s.s - 1) * o.g * o.d_m);
  s.time_scale = o.d_m / s.velocity_scale;
  s.frame_rate_hz = dem.frame_rate / s.time_scale / o.frame_stride;
  return s;
}

std::vector<std::vector<size_t>> RowsPerCameraFrame(const std::vector<double>& frame, int stride,
                                                    int max_frames) {
  const double frame_min = *std::min_element(frame.begin(), frame.end());
  const double frame_max = *std::max_element(frame.begin(), frame.end());
  long frames = static_cast<long>((frame_max - frame_min) / stride) + 1;
  if (max_frames > 0) frames = std::min<long>(frames, max_frames);
  std::vector<std::vector<size_t>> rows_of(frames);
  for (size_t i = 0; i < frame.size(); ++i) {
    const long rel = static_cast<long>(frame[i] - frame_min);
    if (rel % stride != 0 || rel / stride >= frames) continue;
    rows_of[rel / stride].push_back(i);
  }
  return rows_of;
}

core::Result<double> BoxLength(const std::vector<double>& x, double box_length_d,
                               const std::string& source) {
  const double x_max = *std::max_element(x.begin(), x.end());
  const double x_min = *std::min_element(x.begin(), x.end());
  const double L = box_length_d > 0 ? box_length_d : x_max;
  if (box_length_d > 0 && (x_min < 0 || x_max > L)) {
    return core::Fail(core::ErrorCode::kData,
                      "{}: column x spans [{}, {}] d, outside the periodic box [0, {}] d "
                      "(box_length_d)",
                      source, x_min, x_max, L);
  }
  return L;
}

core::Result<SceneOptions> DemScene(const DemRenderOptions& o, const DemSynthSummary& scales,
                                    long frames) {
  SceneOptions scene = o.scene;
  scene.frames = static_cast<int>(frames);
  scene.sand.d_m = o.d_m;
  scene.sand.rho_p = o.rho_p;
  scene.sand.rho_f = o.rho_p / scales.s;
  scene.sand.g = o.g;
  scene.camera.frame_rate_hz = scales.frame_rate_hz;
  SPLASH_RETURN_IF_ERROR(scene.Validate());
  return scene;
}

PassagePlacer::PassagePlacer(const SceneOptions& scene, double d_m, double velocity_scale,
                             double box_length_d)
    : seed_(scene.seed),
      reflectivity_sd_(scene.optics.reflectivity_sd),
      y_max_(std::min(1.0, scene.optics.sheet_cutoff) * scene.optics.sheet_sigma_m),
      d_m_(d_m),
      velocity_scale_(velocity_scale),
      box_length_d_(box_length_d),
      pixel_m_(scene.camera.pixel_size_m),
      fov_m_(scene.camera.width_px * scene.camera.pixel_size_m) {}

Grain PassagePlacer::Place(long id, double x, double z, double vx, double vz) {
  const double L = box_length_d_, W = fov_m_;
  auto [it, fresh] = passages_.try_emplace(id);
  Passage& p = it->second;
  if (fresh) {
    p.y = y_max_ * (2 * Uniform01(seed_, static_cast<uint64_t>(id), 0) - 1);
    const double u = Uniform01(seed_, static_cast<uint64_t>(id), 1);
    p.reflectivity = std::max(0.2, 1 + reflectivity_sd_ * std::sqrt(3.0) * (2 * u - 1));
  } else if (L > 0) {
    const double dx = x + p.offset - p.last_x;
    if (dx > L / 2) p.offset -= L;
    if (dx < -L / 2) p.offset += L;
  }
  p.last_x = x + p.offset;
  const double x_m = p.last_x * d_m_;
  const long tile = static_cast<long>(std::floor(x_m / W));
  if (fresh || tile != p.tile) p.truth_id = next_id_++;
  p.tile = tile;
  Grain g;
  g.id = p.truth_id;
  g.state.x = (x_m - tile * W) - 0.5 * pixel_m_;
  g.state.y = p.y;
  g.state.z = z * d_m_;
  g.state.vx = vx * velocity_scale_;
  g.state.vz = vz * velocity_scale_;
  g.d_p = d_m_;
  g.reflectivity = p.reflectivity;
  return g;
}

}  // namespace splash::synth::dem_render
