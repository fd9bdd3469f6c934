// `splash track`: image sequence -> detections -> tracks -> velocities -> samples table.
//
// Streams the frames (memory bounded by the background window, not the sequence length):
// background (tracking/background.h: a sliding temporal median half a window ahead of the frame
// processed, a spatial band-pass, or none), detection (tracking/detector.h), linking
// (tracking/linker.h, with a motion model), per-track quadratic fits (tracking/velocity_fit.h),
// and one conversion to SI with the calibration. Without a calibration (pixel mode) everything
// stays in pixels and frames: no bed line, no heights, no samples table. Output: one HDF5 file
// `track.h5` with the tables `detections`, `tracks` (every track, of any length) and, with a
// calibration, `samples` (the samples table and `/calibration` make the file a valid `splash
// gamma` input), provenance and the summary; plus `summary.json` (written last), optional CSV
// copies (samples.csv readable by `splash gamma`) and overlay images. Written atomically. Not
// thread-safe.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/calibration_file.h"
#include "core/error.h"
#include "core/provenance.h"
#include "core/table.h"
#include "tracking/background.h"
#include "tracking/detector.h"
#include "tracking/frame_source.h"
#include "tracking/linker.h"
#include "tracking/selection.h"
#include "tracking/velocity_fit.h"

namespace splash::tracking {

struct TrackOptions {
  FrameSourceOptions input;
  // Measured from the first frames as `--suggest` does (SuggestDetector), reported in the
  // summary, unless given: detect.spot_sigma_px = 0 (the default here; the measurement starts
  // from kStartSpotSigmaPx) and detect.streak_ecc < 0 (the default here: kStreakyEcc where at
  // least kStreakyFraction of the strong detections are streaks, else kRoundEcc).
  DetectorOptions detect = AutoDetector();
  // gravity_px is filled from the calibration; link.motion from `motion`; new_track_radius_px 0
  // (the default here): NewTrackRadius() of the calibration.
  LinkerOptions link = AutoLinker();
  // Short tracks (< 5 points) fitted whole with gravity as their acceleration (see
  // min_streak_track_length; VelocityFitOptions::short_track_points).
  VelocityFitOptions velocity = [] {
    VelocityFitOptions v;
    v.short_track_points = 5;
    return v;
  }();
  // "auto": ballistic with a calibration, constant-velocity in pixel mode; or "ballistic",
  // "constant-velocity", "nearest" (LinkerOptions::motion).
  std::string motion = "auto";
  // "auto": the temporal median with a calibration and at least kMinMedianFrames frames, else
  // the band-pass; or "median", "bandpass", "none" (tracking/background.h).
  std::string background = "auto";
  int background_window = 15;  // frames in the median
  int background_update = 5;   // recompute every this many frames
  int bandpass_px = 0;         // band-pass box half-width, px (0: the fit window's diameter)
  // "auto": with a calibration, streak fits unless the exposure is 0 or, where u_star is known,
  // too short to blur a grain at kMaxSpeedUstar u* by min_streak_sigmas spot sigmas; in pixel
  // mode where the first frames show streaks (at least kStreakyFraction of the strong
  // detections are streaks elongated beyond kStreakNoiseSigmas x the noise's rms eccentricity,
  // Detection::ecc_sigmas); "on", "off" (DetectorOptions::streaks).
  std::string streaks = "auto";
  // The one-grain image model beside the Gaussian (DetectorOptions::flat_grains): "auto": flat
  // where most of the strong round detections of the first frames fit a Gaussian spot poorly
  // (residual above split_streak_chi2 x the noise: grains imaged as discs), else Gaussian;
  // "gaussian", "flat".
  std::string grain_image = "auto";
  // Called on every frame (CV_32F, full scale 1, as read; after the first frames' measurement)
  // before it is background-subtracted and detected: the selection measurement injects
  // synthetic grains here (tracking/selection.h). Empty: none.
  std::function<void(int index, cv::Mat& frame)> frame_hook;
  // selection.per_frame > 0 (calibrated only): after the run, its selection is measured by
  // injection (tracking/selection.h) with the settings the run resolved, into selection.h5.
  SelectionOptions selection;
  // Region of interest: detections whose centre lies outside "x0,y0,x1,y1" (px, inclusive; an
  // x1 or y1 < 0 reaches the frame's edge) are dropped before linking. "": the whole frame.
  std::string roi;
  // Bed mask (needs a calibration's bed line, given or estimated): detections whose centre lies
  // more than this many px below the bed line are dropped (the bright, textured bed band holds
  // most false detections). < 0: off.
  double bed_mask_px = -1;
  int min_track_length = 5;  // shorter tracks give no samples (but see below)
  // Short tracks whose streaks confirm their motion: a grain rising fast through the window is in
  // view for only a few frames, and its track breaks where its long streak's centre errs, so a
  // fixed minimum length selects against the fastest grains (the fast preset's selection alone
  // made gamma 22 % too small, bench/results/2026-12-24-tracking-selection-stages.md). With
  // min_streak_track_length > 0, tracks of [min_streak_track_length, min_track_length) points give
  // samples too when at every point the detection's streak agrees with the fitted velocity x the
  // exposure: length within max(streak_confirm_px, streak_confirm_rel x the expected length),
  // axis within streak_confirm_deg of the velocity, and the expected length >= 2 x
  // streak_confirm_px (a shorter streak has no measurable axis; tracks of round spots are never
  // confirmed). A chance chain of three detections of different grains rarely passes (their
  // streaks point along their own motions). 0: off. Default 3 (with max_residual_rel 0.05 and
  // the short-track fit): on 4 000-frame recordings, 3 seeds of the fast preset and 2 of the
  // disc preset, the tracked gamma's bias went from -8.3 % to -4.1 % (fast, mean) and from
  // -7.2 % to -3.9 % (disc), vz error 1.1 -> 1.6 % and 1.5 -> 1.9 % of sd(vz), purity within
  // 0.06 points; the fine preset (no streaks) is unchanged
  // (bench/results/2026-12-24-tracking-selection-stages.md).
  int min_streak_track_length = 3;
  double streak_confirm_px = 2;
  double streak_confirm_rel = 0.25;
  double streak_confirm_deg = 15;
  double max_accel = 10;  // flag samples with |a_z + g~| > max_accel * g~
  // The first and last `end_points_dropped` points of a track stay in /tracks only; the other
  // points whose fit window was shifted at a track end go to /samples, flagged 2. The end point
  // itself is where a track most often ends on a neighbour's image or a grain leaving the sheet
  // (fine preset, 400 frames, measured when this default became 1, before the linker's streak
  // tests: vz rms error 9.5 % of sd(vz) with every point kept, 1.73 % with one dropped, 1.54 %
  // with two; the target is 2 %), while every point dropped under-samples the short-lived fast
  // grains: gamma(13d) from 10 000 tracked fine frames -3.138 m^2/s^3 with one dropped, -3.096
  // with two, truth -3.262 [-3.408, -3.139]. 0: keep every point.
  int end_points_dropped = 1;
  double max_residual_px = 0.3;  // flag samples whose local fit leaves a larger rms residual
  // ... plus this fraction of the track's median streak length (px): a streak's fitted centre
  // errs along it by about 2 % of its length (robust sd on the fast preset: 0.10 px at 0-5 px,
  // 0.25 at 10-15, 0.54 at 20-30 px), so a fixed threshold flags fast grains' samples more often
  // than slow ones' (a selection against the grains that decide gamma's third moment). 0: the
  // fixed threshold alone.
  double max_residual_rel = 0.05;
  // (a mis-link or an overlap inside the window)
  // An output folder that holds an earlier run (any of TrackOutputs()) is refused
  // (kInvalidArgument), so that two runs' files are never mixed; with `overwrite` those files are
  // removed first.
  bool overwrite = false;
  bool write_csv = false;
  int overlay_frames = 0;      // draw detections and tracks on the first N frames
  bool overlay_video = false;  // write them as overlay.avi (MJPG, 25 frames/s) instead of PNGs
  core::Status Validate() const;

  static constexpr double kStartSpotSigmaPx = 1.2;  // the guess the measurement starts from
  // A streak longer than the fit window looks round in it; in recordings with streaks, images
  // of lower eccentricity are measured again on a grown window. In recordings without, that
  // second look turns touching grains into short "streaks", so it is kept for the clearly
  // elongated ones.
  static constexpr double kStreakyFraction = 0.25, kStreakyEcc = 0.15, kRoundEcc = 0.3;
  static constexpr double kMaxSpeedUstar = 30;     // fastest grain, in u*, for the blur bound
  static constexpr int kMinMedianFrames = 5;       // fewer: no temporal median by default
  static constexpr double kStreakNoiseSigmas = 2;  // the measurement's elongation test
  // The new-track gate where link.new_track_radius_px = 0: with a calibration whose u_star is
  // known, max(kNewTrackRadiusPx, kNewTrackSpeedUstar u* / (frame rate x pixel size)), the step
  // of a grain at 10 u* (twice the 99th percentile of the window's speeds on the disc preset; a
  // fixed 25 px gate lost the fastest grains: bench/results/2026-12-21-tracking-disc-preset.md);
  // else kNewTrackRadiusPx.
  static constexpr double kNewTrackRadiusPx = 25, kNewTrackSpeedUstar = 10;
  static double NewTrackRadius(const std::optional<core::CameraCalibration>& c);
  static LinkerOptions AutoLinker() {
    LinkerOptions l;
    l.new_track_radius_px = 0;
    return l;
  }
  static DetectorOptions AutoDetector() {
    DetectorOptions d;
    d.spot_sigma_px = 0;
    d.streak_ecc = -1;
    return d;
  }
  // detect with the automatic values replaced by the measurement's starting values.
  DetectorOptions StartDetector() const;
};

// TrackOptions::min_streak_track_length's test: at every point of `t` the detection's streak
// agrees with the fitted velocity (`fit`, FitTrack's, one per point) x `exposure_frames` in
// length and axis, and the expected length is >= 2 x streak_confirm_px. False for an empty
// track, a fit of another size or no exposure.
bool StreaksConfirmMotion(const Track& t, const std::vector<FittedPoint>& fit,
                          double exposure_frames, const TrackOptions& o);

struct TrackSummary {
  bool pixel_mode = false;         // no calibration: pixels and frames, no samples
  std::string background, motion;  // as used (resolved from "auto")
  bool streaks = true;             // streak fits on
  std::string streaks_reason;      // why (auto) or "given"
  bool flat_grains = false;        // one grain's image may be flat-topped (grain_image)
  std::string grain_image_reason;  // why (auto) or "given"
  double polarity = 0;  // (bright - dark) / (bright + dark) outliers of the first frames, [-1, 1]
  std::vector<std::string> calibration_defaults;  // core::CameraCalibration::defaulted
  int frames = 0, skipped_frames = 0;
  long detections = 0, tracks = 0, tracks_kept = 0, samples = 0, flagged = 0;
  long masked_detections = 0;      // dropped outside the region of interest or below the bed mask
  double new_track_radius_px = 0;  // the new-track gate used (TrackOptions::NewTrackRadius)
  LinkStats link;
  std::vector<long> length_histogram;  // tracks of length 1, 2, 3-4, 5-9, 10-19, 20-49, >= 50
  double median_sigma_vz = 0;          // m/s
  double median_noise = 0;             // detector noise (full scale)
  double bed_row_px = 0, bed_tilt = 0;
  bool bed_estimated = false;
  double spot_sigma_px = 0;  // used by the detector
  bool spot_sigma_estimated = false;
  double streak_ecc = 0;        // used by the detector
  double streak_fraction = -1;  // of the strong detections in the first frames (-1: not measured)
  double elongated_fraction = -1;  // ... elongated beyond noise (DetectorSuggestion)
  std::vector<std::string> warnings;
  // Wall-clock time of the parts (frame reading and decoding, background, detection, linking,
  // track fits and table writing) and of the whole call, s. The only non-reproducible fields.
  double seconds_read = 0, seconds_background = 0, seconds_detect = 0, seconds_link = 0;
  double seconds_write = 0, seconds_fit_write = 0, seconds_total = 0;
  double seconds_measure = 0;  // the spot size and streak measurement of the first frames
  // The selection measurement (selection.per_frame > 0): injected grain-frames in the window
  // 8 < z/d < 18 and the fraction of them found in a sample.
  long selection_injected = -1, selection_in_window = 0;
  double selection_found_fraction = 0;
  std::string ToJson() const;
};

// Estimates the bed line (row at column 0, tilt) from a time-averaged image (the pipeline passes
// the temporal median, which moving grains do not disturb): per column, the top
// of the bright band (the steepest downward rise, refined by a parabola), then a least-squares
// line. kData when no band is found.
core::Status EstimateBedLine(const cv::Mat& mean_image, double* row0, double* tilt);

// The files and folders `splash track` writes into its output folder.
const std::vector<std::string>& TrackOutputs();

struct DetectorSuggestion {
  double spot_sigma_px = 0;    // median fitted sigma of the brighter detections
  double streak_fraction = 0;  // of the brighter detections: fitted streaks
  double streak_ecc = 0;       // from streak_fraction (TrackOptions::kStreakyFraction rule)
  double threshold_sigma = 0;  // a threshold that keeps the dimmest real grains
  // Of the strong detections: streaks whose round-window eccentricity is beyond
  // kStreakNoiseSigmas x the noise's (Detection::ecc_sigmas).
  double elongated_fraction = 0;
  bool streaks = true;  // elongated_fraction >= kStreakyFraction (decides in pixel mode)
  // Of the strong round detections (eccentricity < 0.1, no streak): those whose Gaussian spot
  // fit leaves more than split_streak_chi2 x the noise (flat-topped images of large grains);
  // -1 where none was fitted. flat: more than kFlatFraction of at least kFlatMinimum of them.
  double poor_round_fraction = -1;
  bool flat = false;
  // (bright - dark) / (bright + dark) pixels beyond 8 noise sd of the smoothed frames as the
  // detector sees them (inverted with dark_particles): near -1 the particles are dark on a
  // bright background (toggle --dark), near +1 bright.
  double polarity = 0;
  std::string background;  // the background it used
  double noise = 0;        // median noise of the smoothed, background-subtracted frames
  long detections = 0;     // at the suggested settings, over the frames looked at
  int frames = 0;
};

// `--suggest`: looks at up to `frames` frames (after a background window) and proposes the spot
// size and threshold: the median fitted width of the detections that stand well above the
// noise (> 12 noise sd): round ones (eccentricity < 0.1) and streaks (the streak fit's width
// across; short streaks of eccentricity 0.1-0.3, fit as round spots widened by the blur, are
// left out), and a threshold of 0.3 times the signal (in noise sd) of the dimmest
// third of those, clamped to [5, 10] (5 sd keeps noise maxima to well under one per frame).
constexpr int kSuggestFrames = 10;
constexpr double kFlatFraction = 0.5;
constexpr long kFlatMinimum = 10;
// ... or, in pixel mode, fewer (at least 2) once this many strong detections, or four times as
// many of any brightness, are seen (dense recordings).
constexpr long kSuggestEnoughStrong = 500;
// `calibrated`: as RunTracking would be (it decides the "auto" background).
core::Result<DetectorSuggestion> SuggestDetector(const FrameInput& input,
                                                 const TrackOptions& options, bool calibrated,
                                                 int frames = kSuggestFrames);

// A polarity below this (mostly dark outliers in the frames as the detector sees them, that is
// after the inversion of dark_particles) gets a warning naming --dark.
constexpr double kWrongPolarity = -0.5;

// `calibration` empty: pixel mode. `input`: a path or frames in memory (tracking/frame_source.h).
core::Result<TrackSummary> RunTracking(const FrameInput& input,
                                       const std::optional<core::CameraCalibration>& calibration,
                                       const TrackOptions& options,
                                       const std::filesystem::path& output_dir,
                                       const core::Provenance& provenance,
                                       bool show_progress = false);

// `splash track --detections`: links detections given as a table instead of detecting them in
// frames (trackpy's features, or the /detections of an earlier track.h5, to link them again with
// other options), and writes what RunTracking writes: the same tables, with the detections as
// given. Columns: frame, x, y (px; required), mass, size, ecc, signal, raw_mass, ep (trackpy's),
// amplitude, sigma_fit, streak_length, streak_angle, fit_rms, weak (splash's; optional, 0 where
// absent); masses in counts. Frames linked: every index from the table's first frame to its
// last, stepped by the smallest difference between frames that hold detections (frames without
// detections count as missed). No image stage: no background, no measurement of the first
// frames, no overlays, no selection measurement (kInvalidArgument if asked for); with a
// calibration its bed line must be given (bed_row_px). `name` names the table in messages.
// In pixel mode the tracks equal RunTracking's on the frames the detections came from
// (python/tests/test_track.py checks it).
core::Result<TrackSummary> LinkDetections(const core::Table& detections, const std::string& name,
                                          const std::optional<core::CameraCalibration>& calibration,
                                          const TrackOptions& options,
                                          const std::filesystem::path& output_dir,
                                          const core::Provenance& provenance,
                                          bool show_progress = false);

}  // namespace splash::tracking
