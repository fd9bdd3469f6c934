// `splash synth --config scene.toml --output-dir DIR`: a synthetic wind-tunnel PTV recording
// with exact ground truth (synth/synth.h). Every SceneOptions field is a config key; the
// common ones also have flags. With `--from-dem RUN/samples.h5 --d D --frame-stride K` the grains
// of a DEM run are rendered instead of the scene's own (synth/dem_render.h); sand.d_m, sand.g
// and sand.rho_p give the physical scale, the camera/optics/noise options apply as usual.
#include <spdlog/spdlog.h>

#include "core/provenance.h"
#include "core/samples.h"
#include "synth/dem_render.h"
#include "synth/synth.h"
#include "tools/command.h"
#include "tools/option_binder.h"

namespace splash::tools {
namespace {

class SynthCommand : public Command {
 public:
  void Register(CLI::App* sub) override {
    binder_ = std::make_unique<OptionBinder>(sub);
    auto& o = o_;
    sub->add_option("--config", config_, "TOML scene file (presets in data_samples/synth_*.toml)");
    binder_->Add("output_dir", "-o,--output-dir", &output_dir_, "output folder");
    sub->add_flag("--overwrite", overwrite_,
                  "write into a folder that holds an earlier run (its files are removed first)");
    binder_->Add("frames", "--frames", &o.frames, "number of frames");
    binder_->Add("seed", "--seed", &o.seed, "random seed");
    binder_->Add("spinup_s", "", &o.spinup_s, "simulated time before frame 0, s");
    binder_->Add("dt_s", "", &o.dt_s, "integration step, s (0: automatic)");
    binder_->Add("sand.d_m", "--d", &o.sand.d_m, "mean grain diameter, m");
    binder_->Add("sand.d_spread", "", &o.sand.d_spread, "diameters uniform in d (1 +- spread)");
    binder_->Add("sand.d_distribution", "--d-distribution", &o.sand.d_distribution,
                 "grain diameters: uniform (d_spread) or lognormal (d_sigma_log)");
    binder_->Add("sand.d_sigma_log", "", &o.sand.d_sigma_log, "lognormal: sd of ln d");
    binder_->Add("sand.rho_p", "", &o.sand.rho_p, "grain density, kg/m^3");
    binder_->Add("sand.rho_f", "", &o.sand.rho_f, "air density, kg/m^3");
    binder_->Add("sand.nu", "", &o.sand.nu, "air kinematic viscosity, m^2/s");
    binder_->Add("sand.g", "", &o.sand.g, "gravity, m/s^2");
    binder_->Add("sand.drag", "", &o.sand.drag, "drag on (false: ballistic)");
    binder_->Add("wind.u_star", "--u-star", &o.wind.u_star, "friction velocity, m/s");
    binder_->Add("wind.kappa", "", &o.wind.kappa, "von Karman constant");
    binder_->Add("wind.z0_m", "", &o.wind.z0_m, "roughness length, m (0: d/30)");
    binder_->Add("wind.turbulence", "--turbulence", &o.wind.turbulence,
                 "sd of the wind fluctuation a grain sees, in u* (0: steady log law)");
    binder_->Add("launch.grains_in_flight", "--grains", &o.launch.grains_in_flight,
                 "grains in the simulated domain");
    binder_->Add("launch.speed_mean", "", &o.launch.speed_mean, "mean launch speed, m/s");
    binder_->Add("launch.angle_mean_deg", "", &o.launch.angle_mean_deg, "mean launch angle, deg");
    binder_->Add("launch.angle_sd_deg", "", &o.launch.angle_sd_deg, "sd of launch angle, deg");
    binder_->Add("launch.vy_ratio", "", &o.launch.vy_ratio,
                 "sd of the cross-sheet velocity per launch speed (drift through the sheet)");
    binder_->Add("camera.pixel_size_m", "--pixel-size", &o.camera.pixel_size_m, "m per pixel");
    binder_->Add("camera.width_px", "--width", &o.camera.width_px, "image width, px");
    binder_->Add("camera.height_px", "--height", &o.camera.height_px, "image height, px");
    binder_->Add("camera.frame_rate_hz", "--frame-rate", &o.camera.frame_rate_hz, "frames per s");
    binder_->Add("camera.exposure_s", "--exposure", &o.camera.exposure_s, "exposure time, s");
    binder_->Add("camera.bed_row_px", "--bed-row", &o.camera.bed_row_px, "bed surface row");
    binder_->Add("camera.bed_tilt", "", &o.camera.bed_tilt, "bed tilt, rows per column");
    binder_->Add("camera.bit_depth", "--bit-depth", &o.camera.bit_depth, "8 or 16");
    binder_->Add("camera.format", "--format", &o.camera.format, "png or tiff");
    binder_->Add("camera.multipage_tiff", "--multipage-tiff", &o.camera.multipage_tiff,
                 "also write frames.tif");
    binder_->Add("camera.video", "--video", &o.camera.video, "also write frames.avi (MJPG)");
    binder_->Add("optics.psf_sigma_px", "", &o.optics.psf_sigma_px, "optical blur, px");
    binder_->Add("optics.spot_scale", "", &o.optics.spot_scale, "spot sigma per grain diameter");
    binder_->Add("optics.grain_image", "--grain-image", &o.optics.grain_image,
                 "gaussian (the detector's model) or disc (a blurred disc of the grain's size)");
    binder_->Add("optics.disc_scale", "", &o.optics.disc_scale,
                 "disc: image diameter per grain diameter");
    binder_->Add("optics.peak_intensity", "", &o.optics.peak_intensity, "peak of a grain (0..1)");
    binder_->Add("optics.sheet_sigma_m", "--sheet-sigma", &o.optics.sheet_sigma_m,
                 "laser sheet profile sd, m");
    binder_->Add("optics.sheet_cutoff", "", &o.optics.sheet_cutoff, "visible within cutoff sd");
    binder_->Add("optics.reflectivity_sd", "", &o.optics.reflectivity_sd, "per-grain spread");
    binder_->Add("background.level", "", &o.background.level, "mean background (0..1)");
    binder_->Add("background.illumination_variation", "", &o.background.illumination_variation,
                 "relative illumination variation");
    binder_->Add("background.bed_brightness", "", &o.background.bed_brightness,
                 "bed band level (0..1)");
    binder_->Add("background.bed_texture", "", &o.background.bed_texture, "bed texture");
    binder_->Add("background.reflections", "", &o.background.reflections, "static reflections");
    binder_->Add("noise.enabled", "", &o.noise.enabled, "add noise");
    binder_->Add("noise.snr", "--snr", &o.noise.snr, "peak signal / read noise");
    binder_->Add("noise.photons_at_full_scale", "", &o.noise.photons_at_full_scale,
                 "shot noise photons at full scale");
    binder_->Add("dem.samples", "--from-dem", &from_dem_,
                 "render the grains of a DEM run's samples.h5 (dimensionless) instead");
    binder_->Add("dem.frame_stride", "--frame-stride", &dem_.frame_stride,
                 "--from-dem: every k-th DEM sample frame becomes a camera frame");
    binder_->Add("dem.max_frames", "--max-frames", &dem_.max_frames,
                 "--from-dem: at most this many camera frames (0: all)");
    binder_->Add("dem.box_length_d", "--box-length", &dem_.box_length_d,
                 "--from-dem: periodic DEM box length L_x, d (0: max x of the samples)");
  }

  std::vector<std::string> ConfigKeys() const override { return binder_->Keys(); }

  int Run(const GlobalFlags& global) override {
    if (auto st = ApplyConfigs(binder_.get(), config_, global); !st) return ReportError(st.error());
    if (output_dir_.empty()) {
      return ReportError({core::ErrorCode::kInvalidArgument, "--output-dir is required"});
    }
    if (!from_dem_.empty()) return RunFromDem(global);
    if (auto st = o_.Validate(); !st) return ReportError(st.error());
    if (o_.launch.grains_in_flight < 1) {
      return ReportError({core::ErrorCode::kInvalidArgument,
                          fmt::format("--grains (launch.grains_in_flight) must be >= 1, got {:g}: "
                                      "a scene without grains has no truth",
                                      o_.launch.grains_in_flight)});
    }
    core::Provenance prov = core::Provenance::Current(global.command_line, binder_->ResolvedToml());
    prov.seeds["scene"] = o_.seed;
    auto s = synth::RunSynth(o_, output_dir_, prov, !global.quiet, overwrite_);
    if (!s) return ReportError(s.error());
    if (s->visible_rows == 0) {
      return ReportError(
          {core::ErrorCode::kData,
           fmt::format("{}: no grain was in the image and the laser sheet in any of the {} frames "
                       "({:g} grains, u* = {:g} m/s, launch speed {:g} m/s): the recording has no "
                       "truth; check --grains, --u-star, --frames and the camera",
                       output_dir_, s->frames, o_.launch.grains_in_flight, o_.wind.u_star,
                       o_.launch.speed_mean)});
    }
    if (s->gamma_samples == 0) {
      spdlog::warn(
          "no visible grain was 8d-18d above the bed: the truth gamma(13d +- 5d) is "
          "undefined (more frames or grains give it)");
    }
    fmt::print(Out(),
               "wrote {} frames, {} truth rows ({} in the sheet) to {}\n"
               "truth gamma(13d +- 5d) = {:.6g} m^2/s^3 over {} samples\n",
               s->frames, s->truth_rows, s->visible_rows, output_dir_, s->truth_gamma,
               s->gamma_samples);
    return 0;
  }

 private:
  int RunFromDem(const GlobalFlags& global) {
    dem_.d_m = o_.sand.d_m;
    dem_.g = o_.sand.g;
    dem_.rho_p = o_.sand.rho_p;
    dem_.scene = o_;
    if (auto st = dem_.Validate(); !st) return ReportError(st.error());
    auto dem = core::ReadSamples(from_dem_);
    if (!dem) return ReportError(dem.error());
    core::Provenance prov = core::Provenance::Current(global.command_line, binder_->ResolvedToml());
    prov.seeds["scene"] = o_.seed;
    auto s =
        synth::RunDemSynth(*dem, dem_, output_dir_, prov, from_dem_, !global.quiet, overwrite_);
    if (!s) return ReportError(s.error());
    fmt::print(
        Out(),
        "wrote {} frames ({:.6g} Hz, d = {:.6g} m, U = {:.6g} m/s), {} truth rows ({} in the "
        "sheet) to {}\n"
        "truth gamma(13d +- 5d) = {:.6g} m^2/s^3 over {} samples\n"
        "DEM gamma(13d +- 5d) = {:.6g} m^2/s^3 ({:.6g} U^3/d, number-weighted) over {} samples\n",
        s->frames, s->frame_rate_hz, dem_.d_m, s->velocity_scale, s->truth_rows, s->visible_rows,
        output_dir_, s->truth_gamma, s->gamma_samples, s->dem_gamma, s->dem_gamma_code,
        s->dem_gamma_samples);
    return 0;
  }

  std::unique_ptr<OptionBinder> binder_;
  std::string config_;
  std::string output_dir_;
  synth::SceneOptions o_;
  std::string from_dem_;
  bool overwrite_ = false;
  synth::DemRenderOptions dem_;
};

}  // namespace

std::unique_ptr<Command> MakeSynthCommand() { return std::make_unique<SynthCommand>(); }

}  // namespace splash::tools
