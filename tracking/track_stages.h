// The stages of RunTracking and LinkDetections (tracking/track_pipeline.h), in the order they run:
//   1. settings: the background mode, the first frames' measurement of the detector's settings
//      (SuggestFromFrames) and what the calibration's exposure says of streaks (ResolveDetector),
//      the linker's settings (ResolveLinker);
//   2. per frame: background (FrameBackground), detection, the region-of-interest and bed masks
//      (MaskDetections), linking, overlays (OverlayWriter);
//   3. finished tracks to rows of /tracks and /samples (TrackRows), written to track.h5
//      (TrackFile) with the summary and provenance, then the CSV copies.
// Internal to tracking/. Units: px and frames up to the one conversion to SI (ToSi). Not
// thread-safe.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <chrono>
#include <deque>
#include <filesystem>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/hdf5_file.h"
#include "core/progress.h"
#include "core/provenance.h"
#include "core/samples.h"
#include "tracking/track_pipeline.h"

namespace splash::tracking::pipeline_internal {

// Wall-clock laps, s.
class Stopwatch {
 public:
  double Lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

// The first `count` frames of `source` (fewer if it ends), with their indices; kData naming
// `input` when there is none.
core::Status ReadFirstFrames(FrameSource* source, const FrameInput& input, int count,
                             std::vector<cv::Mat>* frames, std::vector<int>* indices);

// The background of the chosen mode (tracking/background.h) for the frame processed.
class FrameBackground {
 public:
  FrameBackground(BackgroundMode mode, int window, int update, int half_width)
      : mode_(mode), median_(window, update), half_width_(half_width) {}
  BackgroundMode mode() const { return mode_; }
  void set_half_width(int h) { half_width_ = h; }
  void Add(const cv::Mat& frame) {
    if (mode_ == BackgroundMode::kMedian) median_.Add(frame);
  }
  // The temporal median of the frames added, or `frame`'s own spatial background.
  const cv::Mat& For(const cv::Mat& frame) {
    if (mode_ == BackgroundMode::kMedian) return median_.Current();
    if (mode_ == BackgroundMode::kBandpass) {
      BandpassBackground(frame, half_width_, &own_);
    } else {
      UniformBackground(frame, &own_);
    }
    return own_;
  }
  // Frames the median reads ahead of the one processed.
  size_t Lookahead(int window) const {
    return mode_ == BackgroundMode::kMedian ? static_cast<size_t>(window / 2) : 0;
  }

 private:
  BackgroundMode mode_;
  BackgroundModel median_;
  int half_width_;
  cv::Mat own_;
};

// The band-pass half-width: given, or the fit window's diameter (trackpy: the feature diameter).
int BandpassHalfWidth(const TrackOptions& o, double spot_sigma_px);

// "auto" resolved: the temporal median needs a calibrated recording (a static bed, moving
// grains) of at least kMinMedianFrames frames (`frames` < 0: unknown, enough).
BackgroundMode ResolveBackground(const TrackOptions& o, bool calibrated, int frames);

// SuggestDetector on frames already read (the first background_window + frames of a recording).
// `measure_size` false: the spot size is given, and the measurement is of streaks and polarity.
DetectorSuggestion SuggestFromFrames(const std::vector<cv::Mat>& kept, const TrackOptions& options,
                                     BackgroundMode mode, bool calibrated, bool measure_size,
                                     double full_scale, int frames);

// TrackOptions::roi, "x0,y0,x1,y1" in px (x1, y1 < 0: to the edge), parsed; empty: the whole
// frame (0, 0, -1, -1). kInvalidArgument naming --roi for anything else.
core::Status ParseRoi(const std::string& s, int* x0, int* y0, int* x1, int* y1);

// What needs a calibration has one, and the calibration is valid; kInvalidArgument naming the
// option otherwise.
core::Status CheckCalibrationNeeds(const TrackOptions& options,
                                   const std::optional<core::CameraCalibration>& calibration);

// Frames read ahead for the first frames' measurement; the main loop takes them before reading
// on.
struct FirstFrames {
  std::vector<cv::Mat> frames;
  std::vector<int> indices;
};

// The detector's settings (*detect) from the options (TrackOptions::detect, streaks,
// grain_image), the first frames of `source` (read into
// *first; null `source`: detections given, no measurement, no streaks) and the calibration's
// exposure, with the reasons for each decision, the polarity warning and the settings chosen in
// *summary.
core::Status ResolveDetector(FrameSource* source, const FrameInput* input,
                             const TrackOptions& options, BackgroundMode bg_mode,
                             const std::optional<core::CameraCalibration>& calibration,
                             bool show_progress, DetectorOptions* detect, TrackSummary* summary,
                             FirstFrames* first);

// The linker's settings: the new-track radius, the motion model and, with a calibration
// (`cal`, reduced gravity `g_red`), gravity in px/frame^2 and the exposure in frames; the radius
// and model chosen in *summary.
LinkerOptions ResolveLinker(const TrackOptions& options,
                            const std::optional<core::CameraCalibration>& calibration,
                            const core::CameraCalibration& cal, double g_red,
                            TrackSummary* summary);

// Removes the detections outside the region of interest (TrackOptions::roi, px, with half a
// pixel's margin; an open edge at the frame's, or infinity where there is no frame) or more than
// bed_mask_px below the bed line of `cal`; returns how many.
long MaskDetections(const TrackOptions& options, int roi_x0, int roi_y0, int roi_x1, int roi_y1,
                    const cv::Mat& frame, const core::CameraCalibration& cal,
                    std::vector<Detection>* dets);

// Image -> SI conversion at one boundary (the calibration's pixel size, frame rate, bed line,
// flow direction and up).
struct ToSi {
  const core::CameraCalibration& c;
  double X(double x_px) const {
    return (c.flow_direction == "+x" ? 1 : -1) * x_px * c.pixel_size_m;
  }
  double Vx(double vx_px) const {
    return (c.flow_direction == "+x" ? 1 : -1) * vx_px * c.pixel_size_m * c.frame_rate_hz;
  }
  double Z(double x_px, double y_px) const {
    const double h = c.bed_row_px + c.bed_tilt * x_px - y_px;
    return (c.up == "-y" ? h : -h) * c.pixel_size_m;
  }
  double Vz(double vx_px, double vy_px) const {
    const double h = c.bed_tilt * vx_px - vy_px;
    return (c.up == "-y" ? h : -h) * c.pixel_size_m * c.frame_rate_hz;
  }
  double Az(double ax_px, double ay_px) const {
    const double h = c.bed_tilt * ax_px - ay_px;
    return (c.up == "-y" ? h : -h) * c.pixel_size_m * c.frame_rate_hz * c.frame_rate_hz;
  }
};

// The run's samples (z, vx, vz, flux) for the selection's injection box (tracking/selection.h).
struct BoxSamples {
  core::SamplesFile file;
  core::Column *z, *vx, *vz, *flux;
  explicit BoxSamples(const core::Calibration& cal);
};

// Finished tracks to rows of the /tracks table (13 columns: particle, frame, x, y, x_fit, y_fit,
// vx, vy, ax, ay, sigma_v, residual_rms, at_end) and, with a calibration, the /samples table (12
// columns, core/samples.h), counting them in the summary. Tracks shorter than 3 points are
// written as measured, never a sample; longer ones are fitted (tracking/velocity_fit.h) and give
// samples when long enough (TrackOptions::min_track_length) or confirmed by their streaks
// (StreaksConfirmMotion), except flagged points and end points.
class TrackRows {
 public:
  // `cal` (read at each call: the bed line may be estimated later) and `velocity` outlive it.
  TrackRows(const TrackOptions& options, const VelocityFitOptions& velocity, double exposure_frames,
            bool calibrated, const core::CameraCalibration& cal, double g_red);
  // Appends the rows of `tracks` to *tc and *sc; counts in *summary; each sample's sigma_vz in
  // *sigma_vz, and (with a selection) its z, vx, vz, flux in *box. `full_scale`: of the frames.
  void Add(const std::vector<Track>& tracks, double full_scale,
           std::vector<std::vector<double>>* tc, std::vector<std::vector<double>>* sc,
           TrackSummary* summary, std::vector<double>* sigma_vz, BoxSamples* box) const;

 private:
  void AddShort(const Track& t, std::vector<std::vector<double>>* tc) const;
  void AddFitted(const Track& t, double full_scale, std::vector<std::vector<double>>* tc,
                 std::vector<std::vector<double>>* sc, TrackSummary* summary,
                 std::vector<double>* sigma_vz, BoxSamples* box) const;
  const TrackOptions& o_;
  const VelocityFitOptions& velocity_;
  const double exposure_frames_;
  const bool calibrated_;
  const core::CameraCalibration& cal_;
  const double g_red_;
};

// track.h5 while it is written (under a temporary name until Commit): the detections, tracks and
// (calibrated) samples tables.
class TrackFile {
 public:
  explicit TrackFile(const std::filesystem::path& final_h5) : out_(final_h5) {}
  core::Status Create(bool calibrated, const core::Calibration& samples_cal);
  core::Status AppendDetections(const std::vector<Detection>& dets, double full_scale);
  core::Status AppendTracks(const std::vector<std::vector<double>>& tc,
                            const std::vector<std::vector<double>>& sc);
  // The attributes (units, calibration, bed line, summary, provenance), then closes the file and
  // renames it to its final name.
  core::Status Commit(const TrackSummary& summary, bool calibrated,
                      const core::CameraCalibration& cal, const core::Calibration& samples_cal,
                      const core::Provenance& provenance);

 private:
  core::AtomicOutput out_;
  std::optional<core::H5File> file_;
  std::optional<core::ExtendibleTable> detections_, tracks_, samples_;
};

// The CSV copies of a committed track.h5 (detections.csv, tracks.csv and, calibrated, samples.csv
// with its calibration line) in `output_dir`.
core::Status WriteCsvCopies(const std::filesystem::path& output_dir, bool calibrated,
                            const core::Calibration& samples_cal,
                            const core::Provenance& provenance);

// Overlays of the first TrackOptions::overlay_frames frames: detections in red (round ones
// circled, streaks as their segment), the last 15 points of every live track in green; PNGs in
// output_dir/overlay written one by one, or the frames of output_dir/overlay.avi (Commit).
class OverlayWriter {
 public:
  OverlayWriter(const TrackOptions& options, const std::filesystem::path& output_dir);
  bool Wants() const { return written_ < o_.overlay_frames; }
  core::Status Write(const cv::Mat& frame, const std::vector<Detection>& dets,
                     const Linker& linker);
  core::Status Commit();  // the video's temporary to its name

 private:
  core::Status WriteImage(const cv::Mat& o8);
  const TrackOptions& o_;
  std::filesystem::path dir_;
  int written_ = 0;
  std::optional<core::AtomicOutput> video_out_;
  cv::VideoWriter video_;
};

// Detections given as a table (LinkDetections), by frame, and the frames to link.
struct GivenDetections {
  std::map<int, std::vector<Detection>> by_frame;  // frames without detections absent
  std::vector<int> frames;                         // every frame linked, in order
};

// One run's frame loop and its outputs: per frame the background, detection (or the given
// detections), masks, linking, overlays, and the finished tracks' rows; the bed line estimated
// from the temporal median of the first background_window frames where heights are asked for
// and the calibration has none.
class TrackRun {
 public:
  TrackRun(FrameSource* source, const GivenDetections* given, const TrackOptions& options,
           const DetectorOptions& detect, const LinkerOptions& lo, BackgroundMode bg_mode,
           const core::CameraCalibration& cal, const core::Calibration& samples_cal, double g_red,
           bool calibrated, const std::filesystem::path& output_dir, TrackSummary* summary)
      : source_(source),
        given_(given),
        o_(options),
        detect_(detect),
        calibrated_(calibrated),
        cal_(cal),
        linker_(lo),
        motion_(lo.motion),
        velocity_(ShortTrackVelocity(options, lo)),
        background_(bg_mode, options.background_window, options.background_update,
                    BandpassHalfWidth(options, detect.spot_sigma_px)),
        rows_(options, velocity_, lo.exposure_frames, calibrated, cal_, g_red),
        file_(output_dir / "track.h5"),
        overlay_(options, output_dir),
        box_(samples_cal),
        summary_(summary) {}

  core::Status Open(const core::Calibration& samples_cal) {
    SPLASH_RETURN_IF_ERROR(file_.Create(calibrated_, samples_cal));
    return ParseRoi(o_.roi, &roi_x0_, &roi_y0_, &roi_x1_, &roi_y1_);
  }
  // Every given frame, or the frames of the source after the first ones already read.
  core::Status Frames(const FrameInput* input, FirstFrames* first, bool show_progress);
  // The last tracks, then the summary's link statistics, bed line, medians and warnings.
  core::Status Finish();
  TrackFile& file() { return file_; }
  OverlayWriter& overlay() { return overlay_; }
  const core::CameraCalibration& cal() const { return cal_; }
  const DetectorOptions& detect() const { return detect_; }
  double full_scale() const { return full_scale_; }
  const core::SamplesFile& box_samples() const { return box_.file; }

 private:
  // Short tracks' velocity fits take gravity as known (VelocityFitOptions::short_track_points).
  static VelocityFitOptions ShortTrackVelocity(const TrackOptions& options,
                                               const LinkerOptions& lo) {
    VelocityFitOptions velocity = options.velocity;
    velocity.known_ax_px = 0;
    velocity.known_ay_px = lo.gravity_px;
    return velocity;
  }
  core::Status SourceFrames(const FrameInput& input, FirstFrames* first,
                            core::ProgressReporter* progress);
  core::Status EstimateBed(BackgroundModel* bed_median);
  core::Status Process(int index, const cv::Mat& frame);
  std::vector<Detection> Detect(int index, const cv::Mat& frame);
  core::Status Flush(const std::vector<Track>& tracks);

  FrameSource* source_;
  const GivenDetections* given_;
  const TrackOptions& o_;
  DetectorOptions detect_;
  const bool calibrated_;
  core::CameraCalibration cal_;  // the bed line may be estimated (EstimateBed)
  Linker linker_;
  const MotionModel motion_;
  const VelocityFitOptions velocity_;
  FrameBackground background_;
  const TrackRows rows_;
  TrackFile file_;
  OverlayWriter overlay_;
  BoxSamples box_;
  TrackSummary* summary_;
  bool min_mass_scaled_ = false;  // detect.min_mass is given in counts (trackpy's units)
  double full_scale_ = 1;         // of the frames' format (set from the first frame)
  int roi_x0_ = 0, roi_y0_ = 0, roi_x1_ = -1, roi_y1_ = -1;
  std::vector<double> sigma_vz_, noise_levels_;
};

}  // namespace splash::tracking::pipeline_internal
