// `splash track`: image sequence -> detections -> tracks -> velocities -> samples table.
//
// Streams the frames (memory bounded by the background window, not the sequence length):
// background = sliding temporal median (half the window ahead of the frame processed), detection
// (tracking/detector.h), linking (tracking/linker.h), per-track quadratic fits
// (tracking/velocity_fit.h), and one conversion to SI with the calibration. Output: one HDF5 file
// `track.h5` with the tables `detections`, `tracks` and `samples` (the samples table and
// `/calibration` make the file a valid `splash gamma` input), provenance and the summary; plus
// `summary.json`, optional CSV copies and overlay images. Written atomically. Not thread-safe.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/provenance.h"
#include "tracking/calibration_file.h"
#include "tracking/detector.h"
#include "tracking/frame_source.h"
#include "tracking/linker.h"
#include "tracking/velocity_fit.h"

namespace splash::tracking {

struct TrackOptions {
  FrameSourceOptions input;
  // Measured from the first frames as `--suggest` does (SuggestDetector), reported in the
  // summary, unless given: detect.spot_sigma_px = 0 (the default here; the measurement starts
  // from kStartSpotSigmaPx) and detect.streak_ecc < 0 (the default here: kStreakyEcc where at
  // least kStreakyFraction of the strong detections are streaks, else kRoundEcc).
  DetectorOptions detect = AutoDetector();
  LinkerOptions link;  // gravity_px is filled from the calibration
  VelocityFitOptions velocity;
  int background_window = 15;  // frames in the median
  int background_update = 5;   // recompute every this many frames
  int min_track_length = 5;    // shorter tracks give no samples
  double max_accel = 10;       // flag samples with |a_z + g~| > max_accel * g~
  // The first and last `end_points_dropped` points of a track stay in /tracks only; the other
  // points whose fit window was shifted at a track end go to /samples, flagged 2. The end point
  // itself is where a track most often ends on a neighbour's image or a grain leaving the sheet
  // (fine preset, 400 frames, measured when this default became 1, before the linker's streak
  // tests: vz rms error 9.5 % of sd(vz) with every point kept, 1.73 % with one dropped, 1.54 %
  // with two; issue 4: 2 %), while every point dropped under-samples the short-lived fast
  // grains: gamma(13d) from 10 000 tracked fine frames -3.138 m^2/s^3 with one dropped, -3.096
  // with two, truth -3.262 [-3.408, -3.139]. 0: keep every point.
  int end_points_dropped = 1;
  double max_residual_px = 0.3;  // flag samples whose local fit leaves a larger rms residual
                                 // (a mis-link or an overlap inside the window)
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
  static DetectorOptions AutoDetector() {
    DetectorOptions d;
    d.spot_sigma_px = 0;
    d.streak_ecc = -1;
    return d;
  }
  // detect with the automatic values replaced by the measurement's starting values.
  DetectorOptions StartDetector() const;
};

struct TrackSummary {
  int frames = 0, skipped_frames = 0;
  long detections = 0, tracks = 0, tracks_kept = 0, samples = 0, flagged = 0;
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
  std::vector<std::string> warnings;
  std::string ToJson() const;
};

// Estimates the bed line (row at column 0, tilt) from a time-averaged image (the pipeline passes
// the temporal median, which moving grains do not disturb): per column, the top
// of the bright band (the steepest downward rise, refined by a parabola), then a least-squares
// line. kData when no band is found.
core::Status EstimateBedLine(const cv::Mat& mean_image, double* row0, double* tilt);

struct DetectorSuggestion {
  double spot_sigma_px = 0;    // median fitted sigma of the brighter detections
  double streak_fraction = 0;  // of the brighter detections: fitted streaks
  double streak_ecc = 0;       // from streak_fraction (TrackOptions::kStreakyFraction rule)
  double threshold_sigma = 0;  // a threshold that keeps the dimmest real grains
  double noise = 0;            // median noise of the smoothed, background-subtracted frames
  long detections = 0;         // at the suggested settings, over the frames looked at
  int frames = 0;
};

// `--suggest`: looks at up to `frames` frames (after a background window) and proposes the spot
// size and threshold: the median fitted width of the detections that stand well above the
// noise (> 12 noise sd): round ones (eccentricity < 0.1) and streaks (the streak fit's width
// across; short streaks of eccentricity 0.1-0.3, fit as round spots widened by the blur, are
// left out), and a threshold of 0.3 times the signal (in noise sd) of the dimmest
// third of those, clamped to [5, 10] (5 sd keeps noise maxima to well under one per frame).
constexpr int kSuggestFrames = 10;
core::Result<DetectorSuggestion> SuggestDetector(const std::filesystem::path& input,
                                                 const TrackOptions& options,
                                                 int frames = kSuggestFrames);

core::Result<TrackSummary> RunTracking(const std::filesystem::path& input,
                                       const CameraCalibration& calibration,
                                       const TrackOptions& options,
                                       const std::filesystem::path& output_dir,
                                       const core::Provenance& provenance,
                                       bool show_progress = false);

}  // namespace splash::tracking
