// The settings stages of the tracking pipeline (tracking/track_stages.h): the background mode, the
// first frames' measurement, the detector's and the linker's settings.
#include <spdlog/spdlog.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "tracking/track_stages.h"

namespace splash::tracking::pipeline_internal {
namespace {

using core::ErrorCode;

// (bright - dark) / (bright + dark) of the pixels beyond 8 noise sd of the smoothed difference.
double Polarity(const cv::Mat& frame, const cv::Mat& background, double sigma) {
  cv::Mat sub, smooth;
  cv::subtract(frame, background, sub);
  cv::GaussianBlur(sub, smooth, cv::Size(0, 0), sigma);
  std::vector<float> v;
  for (int r = 0; r < smooth.rows; r += 2) {
    const float* p = smooth.ptr<float>(r);
    for (int c = 0; c < smooth.cols; c += 2) v.push_back(p[c]);
  }
  if (v.empty()) return 0;
  std::vector<float> a = v;
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  const float med = a[a.size() / 2];
  for (float& x : a) x = std::fabs(x - med);
  std::nth_element(a.begin(), a.begin() + a.size() / 2, a.end());
  const double mad = std::max(1.4826 * a[a.size() / 2], 1e-9);
  long bright = 0, dark = 0;
  for (float x : v) {
    bright += x > med + 8 * mad;
    dark += x < med - 8 * mad;
  }
  return bright + dark > 0 ? static_cast<double>(bright - dark) / (bright + dark) : 0.0;
}

// The detector's settings where the first frames decide them (`suggestion`), with their reasons
// and the polarity warning in *summary.
void ApplySuggestion(const DetectorSuggestion& suggestion, const TrackOptions& options,
                     bool calibrated, DetectorOptions* detect, TrackSummary* summary) {
  if (detect->spot_sigma_px == 0) {
    detect->spot_sigma_px = std::clamp(suggestion.spot_sigma_px, 0.3, 20.0);
    summary->spot_sigma_estimated = true;
  }
  if (detect->streak_ecc < 0) detect->streak_ecc = suggestion.streak_ecc;
  if (options.grain_image == "auto") {
    detect->flat_grains = suggestion.flat;
    summary->grain_image_reason =
        suggestion.poor_round_fraction < 0
            ? "no round detection in the first frames was fitted"
            : fmt::format(
                  "{:.1f} % of the strong round detections in the first frames fit a Gaussian "
                  "spot poorly (flat-topped images need {:.0f} % of at least {})",
                  100 * suggestion.poor_round_fraction, 100 * kFlatFraction, kFlatMinimum);
  }
  summary->streak_fraction = suggestion.streak_fraction;
  summary->polarity = suggestion.polarity;
  // In pixel mode the first frames decide; with a calibration the exposure does (below).
  summary->elongated_fraction = suggestion.elongated_fraction;
  if (options.streaks == "auto" && !suggestion.streaks && !calibrated) {
    detect->streaks = false;
    summary->streaks_reason = fmt::format(
        "{:.1f} % of the strong detections in the first frames are elongated beyond noise "
        "(streaks need {:.0f} %)",
        100 * suggestion.elongated_fraction, 100 * TrackOptions::kStreakyFraction);
  }
  // The polarity is that of the frames as the detector sees them (inverted with --dark).
  if (suggestion.polarity < kWrongPolarity) {
    summary->warnings.push_back(fmt::format(
        "the particles look {} on a {} background in the first frames (polarity {:.2f}): {}",
        options.input.dark_particles ? "bright" : "dark",
        options.input.dark_particles ? "dark" : "bright", suggestion.polarity,
        options.input.dark_particles ? "drop --dark" : "use --dark"));
  }
}

// The first frames measured (SuggestFromFrames) for what the options leave open, read into
// *first.
core::Status MeasureFirstFrames(FrameSource* source, const FrameInput& input,
                                const TrackOptions& options, BackgroundMode bg_mode,
                                bool calibrated, bool show_progress, DetectorOptions* detect,
                                TrackSummary* summary, FirstFrames* first) {
  const int ahead = bg_mode == BackgroundMode::kMedian ? options.background_window : 0;
  if (show_progress) {
    spdlog::info("track: measuring the spot size, streaks and polarity on the first {} frames",
                 ahead + kSuggestFrames);
  }
  Stopwatch sw;
  SPLASH_RETURN_IF_ERROR(
      ReadFirstFrames(source, input, ahead + kSuggestFrames, &first->frames, &first->indices));
  summary->seconds_read += sw.Lap();
  const DetectorSuggestion suggestion = SuggestFromFrames(
      first->frames, options, bg_mode, calibrated,
      /*measure_size=*/detect->spot_sigma_px == 0, source->full_scale(), kSuggestFrames);
  summary->seconds_measure = sw.Lap();
  ApplySuggestion(suggestion, options, calibrated, detect, summary);
  return core::Ok();
}

// With a calibration and streaks "auto": no streaks where the exposure cannot blur a grain into
// one (no exposure, or the longest blur at kMaxSpeedUstar u* shorter than a streak).
void DecideStreaksByExposure(const std::optional<core::CameraCalibration>& calibration,
                             const TrackOptions& options, DetectorOptions* detect,
                             TrackSummary* summary) {
  const bool calibrated = calibration.has_value();
  if (calibrated && options.streaks == "auto" && detect->streaks) {
    // The longest blur the exposure allows a grain at kMaxSpeedUstar u*, where u* is known.
    const core::CameraCalibration& c = *calibration;
    const double blur_px = TrackOptions::kMaxSpeedUstar * c.u_star * c.exposure_s / c.pixel_size_m;
    if (c.exposure_s == 0 ||
        (c.u_star > 0 && blur_px < detect->min_streak_sigmas * detect->spot_sigma_px)) {
      detect->streaks = false;
      summary->streaks_reason = fmt::format(
          "the exposure ({} s) blurs a grain at {:.0f} u* by {:.2f} px, less than a streak's "
          "{:.2f} px",
          c.exposure_s, TrackOptions::kMaxSpeedUstar, blur_px,
          detect->min_streak_sigmas * detect->spot_sigma_px);
    } else if (c.u_star > 0) {
      summary->streaks_reason =
          fmt::format("the exposure ({} s) blurs a grain at {:.0f} u* by up to {:.1f} px",
                      c.exposure_s, TrackOptions::kMaxSpeedUstar, blur_px);
    }
  }
}

}  // namespace

core::Status ReadFirstFrames(FrameSource* source, const FrameInput& input, int count,
                             std::vector<cv::Mat>* frames, std::vector<int>* indices) {
  cv::Mat frame;
  int index = 0;
  while (static_cast<int>(frames->size()) < count) {
    auto more = source->Next(&frame, &index);
    if (!more) return tl::unexpected(more.error());
    if (!*more) break;
    frames->push_back(frame.clone());
    indices->push_back(index);
  }
  if (frames->empty()) return core::Fail(ErrorCode::kData, "{}: no frames", input.string());
  return core::Ok();
}

int BandpassHalfWidth(const TrackOptions& o, double spot_sigma_px) {
  if (o.bandpass_px > 0) return o.bandpass_px;
  const int radius = o.detect.radius_px > 0
                         ? o.detect.radius_px
                         : static_cast<int>(std::lround(2.5 * spot_sigma_px)) + 1;
  return 2 * radius + 1;
}

BackgroundMode ResolveBackground(const TrackOptions& o, bool calibrated, int frames) {
  const BackgroundMode m = *ParseBackgroundMode(o.background, "background.mode");
  if (m != BackgroundMode::kAuto) return m;
  const bool enough = frames < 0 || frames >= TrackOptions::kMinMedianFrames;
  return calibrated && enough ? BackgroundMode::kMedian : BackgroundMode::kBandpass;
}

DetectorSuggestion SuggestFromFrames(const std::vector<cv::Mat>& kept, const TrackOptions& options,
                                     BackgroundMode mode, bool calibrated, bool measure_size,
                                     double full_scale, int frames) {
  DetectorOptions loose = options.StartDetector();
  loose.threshold_sigma = 4;
  loose.min_mass = options.detect.min_mass / std::max(full_scale, 1e-300);  // given in counts
  loose.full_scale = full_scale;
  // The measurement needs widths and elongations of single images, not two grains' streaks
  // (whose pair fits, tried on every poorly fitting round image, would dominate its time on
  // round tracers, and which cut flat-topped images of one grain in two before it is known
  // whether the grains are flat-topped).
  loose.split_evidence = 0;
  // With the spot size given, whether the images are streaks is told by their moments alone
  // (and the spot fits are needed only to tell flat-topped images).
  if (!measure_size && options.grain_image != "auto") loose.gaussian_fit = false;
  loose.flat_grains = false;
  if (options.streaks == "off") loose.streaks = false;
  FrameBackground background(mode, options.background_window, options.background_window,
                             BandpassHalfWidth(options, loose.spot_sigma_px));
  for (const cv::Mat& f : kept) background.Add(f);
  DetectorSuggestion out;
  out.background = BackgroundModeName(mode);
  std::vector<double> sigmas, signals, noises;
  // Streaks as the run measures them set streak_ecc; those elongated beyond noise in the round
  // window (a round tracer's noisy moments are not a streak) decide whether there are streaks.
  long n_strong = 0, n_streaks = 0, n_streaks_beyond_noise = 0, n_round = 0, n_poor_round = 0;
  const int start = std::max(0, static_cast<int>(kept.size()) - frames);
  double polarity = 0;
  for (int k = start; k < static_cast<int>(kept.size()); ++k) {
    FrameNoise noise;
    const cv::Mat& bg = background.For(kept[k]);
    polarity += Polarity(kept[k], bg, loose.spot_sigma_px);
    for (const Detection& d : DetectGrains(kept[k], bg, k, loose, &noise)) {
      signals.push_back((d.signal - noise.median) / noise.sigma);
      if (d.signal > noise.median + 12 * noise.sigma) {
        ++n_strong;
        n_streaks += d.streak_length > 0;
        n_streaks_beyond_noise +=
            d.streak_length > 0 && d.ecc_sigmas > TrackOptions::kStreakNoiseSigmas;
        const bool described = d.ecc < 0.1 || d.streak_length > 0;  // a round spot or a streak
        if (described) sigmas.push_back(d.sigma_fit);
        if (loose.gaussian_fit && d.ecc < 0.1 && d.streak_length == 0 && d.fit_rms > 0) {
          ++n_round;  // as the detector judges a poor fit (DetectorOptions::split_streak_chi2)
          const double floor2 = FitNoise2(noise.raw_sigma, d.amplitude);
          n_poor_round += d.fit_rms * d.fit_rms > loose.split_streak_chi2 * floor2;
        }
      }
    }
    noises.push_back(noise.sigma);
    ++out.frames;
    // Dense frames in pixel mode: enough (a calibrated recording is measured as before).
    if (!calibrated && out.frames >= 2 &&
        (n_strong >= kSuggestEnoughStrong || signals.size() >= 4 * kSuggestEnoughStrong)) {
      break;
    }
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  out.polarity = out.frames > 0 ? polarity / out.frames : 0.0;
  out.noise = median(noises);
  out.spot_sigma_px = sigmas.empty() ? loose.spot_sigma_px : median(sigmas);
  out.streak_fraction = n_strong > 0 ? static_cast<double>(n_streaks) / n_strong : 0.0;
  out.elongated_fraction =
      n_strong > 0 ? static_cast<double>(n_streaks_beyond_noise) / n_strong : 0.0;
  out.streaks = out.elongated_fraction >= TrackOptions::kStreakyFraction;
  if (n_round > 0) out.poor_round_fraction = static_cast<double>(n_poor_round) / n_round;
  out.flat = n_round >= kFlatMinimum && out.poor_round_fraction > kFlatFraction;
  out.streak_ecc = out.streak_fraction >= TrackOptions::kStreakyFraction ? TrackOptions::kStreakyEcc
                                                                         : TrackOptions::kRoundEcc;
  std::vector<double> strong;
  for (double s : signals) {
    if (s > 12) strong.push_back(s);
  }
  std::sort(strong.begin(), strong.end());
  const double dim = strong.empty() ? 12 : strong[strong.size() / 3];
  out.threshold_sigma = std::clamp(0.3 * dim, 5.0, 10.0);
  for (double s : signals) out.detections += s >= out.threshold_sigma;
  return out;
}

core::Status ParseRoi(const std::string& s, int* x0, int* y0, int* x1, int* y1) {
  *x0 = *y0 = 0;
  *x1 = *y1 = -1;
  if (s.empty()) return core::Ok();
  int v[4];
  char tail = 0;
  if (std::sscanf(s.c_str(), "%d,%d,%d,%d%c", &v[0], &v[1], &v[2], &v[3], &tail) != 4 || v[0] < 0 ||
      v[1] < 0 || (v[2] >= 0 && v[2] < v[0]) || (v[3] >= 0 && v[3] < v[1])) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "roi (--roi) must be \"x0,y0,x1,y1\" in px with 0 <= x0 <= x1 and 0 <= y0 "
                      "<= y1 (x1, y1 < 0: to the edge), got \"{}\"",
                      s);
  }
  *x0 = v[0];
  *y0 = v[1];
  *x1 = v[2];
  *y1 = v[3];
  return core::Ok();
}

core::Status CheckCalibrationNeeds(const TrackOptions& options,
                                   const std::optional<core::CameraCalibration>& calibration) {
  const bool calibrated = calibration.has_value();
  if (calibrated) SPLASH_RETURN_IF_ERROR(calibration->Validate());
  if (options.bed_mask_px >= 0 && !calibrated) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "bed_mask_px (--bed-mask) needs the bed line of a calibration (--calib)");
  }
  if (options.selection.per_frame > 0 && !calibrated) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "selection.per_frame (--selection) needs a calibration (--calib): the "
                      "selection is measured for heights and velocities");
  }
  return core::Ok();
}

core::Status ResolveDetector(FrameSource* source, const FrameInput* input,
                             const TrackOptions& options, BackgroundMode bg_mode,
                             const std::optional<core::CameraCalibration>& calibration,
                             bool show_progress, DetectorOptions* detect, TrackSummary* summary,
                             FirstFrames* first) {
  const bool calibrated = calibration.has_value();
  *detect = options.detect;
  detect->streaks = options.streaks != "off";
  summary->streaks_reason = options.streaks == "auto" ? "" : "given";
  detect->flat_grains = options.grain_image == "flat";
  summary->grain_image_reason = options.grain_image == "auto" ? "" : "given";
  // The first frames are measured only for what is left to them: the spot size, the streak
  // decision and threshold (only where streaks may be fitted), the grain image, and the polarity
  // check that names a forgotten --dark.
  const bool measure =
      source &&
      (detect->spot_sigma_px == 0 || (detect->streak_ecc < 0 && detect->streaks) ||
       options.streaks == "auto" || options.grain_image == "auto" || !options.input.dark_particles);
  if (!measure && detect->streak_ecc < 0) detect->streak_ecc = TrackOptions::kRoundEcc;  // unused
  if (!source) {
    detect->streaks = false;
    summary->streaks_reason = "detections given";
    summary->grain_image_reason = "detections given";
  }
  if (measure) {
    SPLASH_RETURN_IF_ERROR(MeasureFirstFrames(source, *input, options, bg_mode, calibrated,
                                              show_progress, detect, summary, first));
  }
  DecideStreaksByExposure(calibration, options, detect, summary);
  if (detect->streaks && summary->streaks_reason.empty()) {
    summary->streaks_reason =
        summary->elongated_fraction >= 0
            ? fmt::format(
                  "{:.1f} % of the strong detections in the first frames are elongated "
                  "beyond noise",
                  100 * summary->elongated_fraction)
            : "given";
  }
  summary->streaks = detect->streaks;
  summary->flat_grains = detect->flat_grains;
  summary->spot_sigma_px = detect->spot_sigma_px;
  summary->streak_ecc = detect->streak_ecc;
  return core::Ok();
}

LinkerOptions ResolveLinker(const TrackOptions& options,
                            const std::optional<core::CameraCalibration>& calibration,
                            const core::CameraCalibration& cal, double g_red,
                            TrackSummary* summary) {
  const bool calibrated = calibration.has_value();
  LinkerOptions lo = options.link;
  if (lo.new_track_radius_px == 0)
    lo.new_track_radius_px = TrackOptions::NewTrackRadius(calibration);
  summary->new_track_radius_px = lo.new_track_radius_px;
  lo.motion = options.motion == "auto"
                  ? (calibrated ? MotionModel::kBallistic : MotionModel::kConstantVelocity)
                  : *ParseMotionModel(options.motion, "link.motion");
  summary->motion = MotionModelName(lo.motion);
  if (calibrated) {
    lo.gravity_px = (cal.up == "-y" ? 1 : -1) * g_red /
                    (cal.pixel_size_m * cal.frame_rate_hz * cal.frame_rate_hz);
    if (lo.exposure_frames == 0) lo.exposure_frames = cal.exposure_s * cal.frame_rate_hz;
  }
  return lo;
}

long MaskDetections(const TrackOptions& options, int roi_x0, int roi_y0, int roi_x1, int roi_y1,
                    const cv::Mat& frame, const core::CameraCalibration& cal,
                    std::vector<Detection>* dets) {
  // (Given detections have no frame: an open edge reaches infinity.)
  const double open_edge = std::numeric_limits<double>::infinity();
  const double rx1 = roi_x1 >= 0 ? roi_x1 : (frame.empty() ? open_edge : frame.cols - 1);
  const double ry1 = roi_y1 >= 0 ? roi_y1 : (frame.empty() ? open_edge : frame.rows - 1);
  const auto outside = [&](const Detection& d) {
    if (d.x < roi_x0 - 0.5 || d.x > rx1 + 0.5 || d.y < roi_y0 - 0.5 || d.y > ry1 + 0.5) {
      return true;
    }
    return options.bed_mask_px >= 0 &&
           d.y > cal.bed_row_px + cal.bed_tilt * d.x + options.bed_mask_px;
  };
  const size_t before = dets->size();
  dets->erase(std::remove_if(dets->begin(), dets->end(), outside), dets->end());
  return static_cast<long>(before - dets->size());
}

}  // namespace splash::tracking::pipeline_internal
