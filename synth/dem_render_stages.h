// The stages of RunDemSynth (synth/dem_render.h), in the order it runs them: the DEM's units in
// SI, the DEM rows of each camera frame, the periodic box length, the scene the camera renders,
// and the placement of DEM passages in the field of view. Internal to synth/ (declared here for
// their tests); the conventions and units are those of dem_render.h's header comment: DEM values
// in d, U and d/U, scene values SI.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/samples.h"
#include "synth/dem_render.h"
#include "synth/saltation_scene.h"
#include "synth/scene_options.h"

namespace splash::synth::dem_render {

// The DEM samples columns the rendering reads (dimensionless: d, U).
struct DemColumns {
  const std::vector<double>& particle;
  const std::vector<double>& frame;
  const std::vector<double>& x;
  const std::vector<double>& z;
  const std::vector<double>& vx;
  const std::vector<double>& vz;
  const std::vector<double>* mass;  // rho_p d^3; nullptr when the file has no mass column
};
// `t` must hold particle, frame, x, z, vx and vz (core::ValidateSamples checks them).
DemColumns ColumnsOf(const core::Table& t);

// A summary with the scales filled in: s, velocity_scale U = sqrt((s-1) g d_m) [m/s], time_scale
// d_m / U [s] and frame_rate_hz = the DEM frame rate / time scale / frame_stride.
DemSynthSummary Scales(const core::Calibration& dem, const DemRenderOptions& o);

// The rows of each camera frame: camera frame j shows DEM frame frame_min + j * stride (rows of
// other DEM frames are skipped), over frame_min..frame_max of `frame`, at most max_frames camera
// frames (0: all). `frame` is not empty. One entry per camera frame, rows in table order.
std::vector<std::vector<size_t>> RowsPerCameraFrame(const std::vector<double>& frame, int stride,
                                                    int max_frames);

// The periodic box length L_x [d]: box_length_d, or with 0 the largest x of the samples. kData
// naming `source` when x leaves [0, box_length_d].
core::Result<double> BoxLength(const std::vector<double>& x, double box_length_d,
                               const std::string& source);

// o.scene with the fields that come from the DEM and `o` (frames, sand.d_m, sand.rho_p,
// sand.rho_f = rho_p / s, sand.g, camera.frame_rate_hz), validated (kInvalidArgument naming the
// field).
core::Result<SceneOptions> DemScene(const DemRenderOptions& o, const DemSynthSummary& scales,
                                    long frames);

// Places one DEM passage (particle id) after another in the field of view, camera frame after
// camera frame: unwraps its x across the periodic box, wraps it into the image period W, gives a
// new truth id at its first sight and at each crossing of the image edge, and draws its y across
// the sheet and its reflectivity from (scene.seed, id). Call Place in increasing camera frame
// order. Not thread-safe.
class PassagePlacer {
 public:
  // `box_length_d`: L_x [d] (0: no unwrapping); `velocity_scale`: U [m/s].
  PassagePlacer(const SceneOptions& scene, double d_m, double velocity_scale, double box_length_d);
  // The grain of passage `id` at DEM position (x, z) [d] and velocity (vx, vz) [U], SI.
  Grain Place(long id, double x, double z, double vx, double vz);
  long truth_ids() const { return next_id_; }

 private:
  struct Passage {
    double offset = 0;  // added to the DEM x (multiples of L_x), d
    double last_x = 0;  // unwrapped x at the previous camera frame, d
    long tile = 0;      // floor(x_m / W) of the previous camera frame
    long truth_id = -1;
    double y = 0, reflectivity = 1;
  };
  uint64_t seed_;
  double reflectivity_sd_, y_max_, d_m_, velocity_scale_, box_length_d_, pixel_m_, fov_m_;
  std::map<long, Passage> passages_;
  long next_id_ = 0;
};

}  // namespace splash::synth::dem_render
