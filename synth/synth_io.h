// Output helpers shared by the synthetic recordings (`splash synth`, synth/synth.h, and its
// DEM-driven variant, synth/dem_render.h): the output folder, the truth table's columns and its
// visible rows as samples, frame and stack writing, the calibration of a scene, and the
// truth/samples/calibration files of docs/formats/synth.md. SI units; every file is written
// atomically (core/atomic_file.h). Errors name the file. Free functions and FrameWriter,
// thread-compatible.
#pragma once

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/calibration_file.h"
#include "core/error.h"
#include "core/progress.h"
#include "core/provenance.h"
#include "core/samples.h"
#include "core/table.h"
#include "synth/renderer.h"
#include "synth/saltation_scene.h"
#include "synth/scene_options.h"

namespace splash::synth {

// The files and folders RunSynth and RunDemSynth write into their folder (core/output_folder.h).
// calibration.toml is written last: a folder without it is an incomplete run.
const std::vector<std::string>& SynthOutputs();

// Makes `dir` ready for a recording: an earlier run's files (SynthOutputs()) are refused with
// kInvalidArgument, or removed with `overwrite` (core::PrepareOutputFolder); then dir/frames is
// created (kIo naming `dir` when it cannot be).
core::Status PrepareRecordingFolder(const std::filesystem::path& dir, bool overwrite);

// Pointers into the columns of a truth table (stable: core::Table keeps columns in a deque).
struct TruthColumns {
  std::vector<double>*particle, *frame, *t, *x, *y, *z, *vx, *vy, *vz, *d_p, *x_px, *y_px,
      *brightness, *in_sheet, *snr;
};

// Adds the truth columns particle, frame, t [s], x, y, z [m], vx, vy, vz [m/s], d_p [m],
// x_px, y_px [px], brightness [full scale], in_sheet [1], snr [1] (Renderer::IdealSnr) to `t`.
TruthColumns MakeTruthTable(core::Table* t);

// Appends one row per grain that is in the image (ims[i] = projection of grains[i]).
void AppendTruth(const TruthColumns& c, int frame, double t, const std::vector<Grain>& grains,
                 const std::vector<GrainImage>& ims);

// The number of rows of `truth` with in_sheet != 0.
size_t CountVisible(const core::Table& truth);

// The visible rows (in_sheet != 0) of `truth` in the samples format (core/samples.h, SI):
// columns particle, frame, t, x, z, vx, vz copied from the truth and mass [kg] from `mass_kg`
// (one value per truth row), with the samples calibration of `cal`.
core::SamplesFile VisibleSamples(const core::Table& truth, const core::CameraCalibration& cal,
                                 const std::vector<double>& mass_kg);

// The camera calibration a recording of scene `o` is taken with.
core::CameraCalibration CalibrationOf(const SceneOptions& o);

// Writes one frame (format by the extension) atomically; kIo naming the path.
core::Status WriteImage(const std::filesystem::path& path, const cv::Mat& img);

// frames.tif (camera.multipage_tiff) and frames.avi (camera.video) in `dir` from all frames.
core::Status WriteFrameStacks(const std::filesystem::path& dir, const std::vector<cv::Mat>& frames,
                              const CameraOptions& camera);

// Writes a recording's frames as they are rendered, into dir/frames (which must exist):
// frame_NNNNNN.png or .tif (camera.format), frame numbers from 0; with camera.multipage_tiff or
// camera.video the frames are also kept and Finish() writes frames.tif / frames.avi. Reports one
// progress unit per frame (core/progress.h; `show_progress` false: silent). Not thread-safe.
class FrameWriter {
 public:
  FrameWriter(const std::filesystem::path& dir, const CameraOptions& camera, uint64_t frames,
              const std::string& label, bool show_progress);
  // Writes frame `frame` atomically; kIo naming the file.
  core::Status Write(long frame, const cv::Mat& img);
  // Ends the progress report and writes the frame stacks (WriteFrameStacks).
  core::Status Finish();

 private:
  std::filesystem::path dir_;
  CameraOptions camera_;
  std::string ext_;
  bool keep_;
  std::vector<cv::Mat> kept_;
  core::ProgressReporter progress_;
};

// A scalar written into truth.h5 beside truth_gamma (name, value, unit).
struct TruthScalar {
  std::string name;
  double value = 0;
  std::string unit;
};

// Writes truth.csv (`header` lines first, then the provenance comments), truth.h5 (truth table,
// truth_gamma [m^2/s^3], its sample count, `extra` scalars, provenance), samples_truth.h5
// (`samples`) and calibration.toml (`cal`) into `dir`.
core::Status WriteSynthRecord(const std::filesystem::path& dir, const core::Table& truth,
                              const core::SamplesFile& samples, const core::CameraCalibration& cal,
                              const std::vector<std::string>& header, double truth_gamma,
                              size_t gamma_samples, const std::vector<TruthScalar>& extra,
                              const core::Provenance& provenance);

}  // namespace splash::synth
