#include "tracking/track_pipeline.h"

#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <limits>
#include <map>
#include <optional>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/output_folder.h"
#include "core/progress.h"
#include "core/samples.h"

namespace splash::tracking {
namespace {

using core::ErrorCode;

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

int LengthBin(size_t n) {
  if (n <= 1) return 0;
  if (n == 2) return 1;
  if (n <= 4) return 2;
  if (n <= 9) return 3;
  if (n <= 19) return 4;
  if (n <= 49) return 5;
  return 6;
}

// Image -> SI conversion at one boundary.
struct ToSi {
  core::CameraCalibration c;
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

// The columns of DetectionsTable (tracking/detector.h), in its order.
const std::vector<core::ExtendibleTable::ColumnSpec>& DetectionSpecs() {
  static const std::vector<core::ExtendibleTable::ColumnSpec> s = [] {
    std::vector<core::ExtendibleTable::ColumnSpec> v;
    const std::vector<Detection> none;
    const core::Table t = DetectionsTable(none);
    for (const core::Column& c : t.columns()) {
      v.push_back({c.name, c.unit, c.integer});
    }
    return v;
  }();
  return s;
}

}  // namespace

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

double TrackOptions::NewTrackRadius(const std::optional<core::CameraCalibration>& c) {
  if (!c || !(c->u_star > 0)) return kNewTrackRadiusPx;
  return std::max(kNewTrackRadiusPx,
                  kNewTrackSpeedUstar * c->u_star / (c->frame_rate_hz * c->pixel_size_m));
}

core::Status TrackOptions::Validate() const {
  SPLASH_RETURN_IF_ERROR(input.Validate());
  int x0, y0, x1, y1;
  SPLASH_RETURN_IF_ERROR(ParseRoi(roi, &x0, &y0, &x1, &y1));
  SPLASH_RETURN_IF_ERROR(StartDetector().Validate());
  {
    LinkerOptions l = link;
    if (l.new_track_radius_px == 0) l.new_track_radius_px = kNewTrackRadiusPx;  // auto
    SPLASH_RETURN_IF_ERROR(l.Validate());
  }
  SPLASH_RETURN_IF_ERROR(velocity.Validate());
  if (background_window < 3) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.window must be >= 3");
  }
  SPLASH_RETURN_IF_ERROR(ParseBackgroundMode(background, "background.mode").map([](auto) {}));
  if (motion != "auto") {
    SPLASH_RETURN_IF_ERROR(ParseMotionModel(motion, "link.motion").map([](auto) {}));
  }
  if (streaks != "auto" && streaks != "on" && streaks != "off") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.streaks must be \"auto\", \"on\" or \"off\", got \"{}\"", streaks);
  }
  SPLASH_RETURN_IF_ERROR(selection.Validate());
  if (grain_image != "auto" && grain_image != "gaussian" && grain_image != "flat") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.grain_image must be \"auto\", \"gaussian\" or \"flat\", got \"{}\"",
                      grain_image);
  }
  if (bandpass_px < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.bandpass_px must be >= 0");
  }
  if (background_update < 1) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.update must be >= 1");
  }
  if (min_track_length < 3) {
    return core::Fail(ErrorCode::kInvalidArgument, "min_track_length must be >= 3");
  }
  if (min_streak_track_length != 0 &&
      (min_streak_track_length < 3 || min_streak_track_length > min_track_length)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "min_streak_track_length must be 0 (off) or in [3, min_track_length = {}], "
                      "got {}",
                      min_track_length, min_streak_track_length);
  }
  if (!(streak_confirm_px > 0) || !(streak_confirm_rel >= 0) ||
      !(streak_confirm_deg > 0 && streak_confirm_deg <= 90)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "streak_confirm_px must be > 0, streak_confirm_rel >= 0 and "
                      "streak_confirm_deg in (0, 90]");
  }
  if (!(max_accel > 0)) return core::Fail(ErrorCode::kInvalidArgument, "max_accel must be > 0");
  if (!(max_residual_px > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "max_residual_px must be > 0");
  }
  if (!(max_residual_rel >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "max_residual_rel must be >= 0");
  }
  if (end_points_dropped < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "end_points_dropped must be >= 0");
  }
  if (overlay_frames < 0) {
    return core::Fail(ErrorCode::kInvalidArgument, "overlay_frames must be >= 0");
  }
  return core::Ok();
}

DetectorOptions TrackOptions::StartDetector() const {
  DetectorOptions d = detect;
  if (d.spot_sigma_px == 0) d.spot_sigma_px = kStartSpotSigmaPx;
  if (d.streak_ecc < 0) d.streak_ecc = kRoundEcc;
  return d;
}

std::string TrackSummary::ToJson() const {
  nlohmann::json j;
  j["units"] = pixel_mode ? "pixel" : "calibrated";
  j["background"] = background;
  j["motion"] = motion;
  j["streaks"] = {
      {"on", streaks},
      {"why", streaks_reason},
      {"elongated_beyond_noise",
       elongated_fraction >= 0 ? nlohmann::json(elongated_fraction) : nlohmann::json(nullptr)}};
  j["polarity"] = polarity;
  j["calibration_defaults"] = calibration_defaults;
  j["frames"] = frames;
  j["skipped_frames"] = skipped_frames;
  j["detections"] = detections;
  j["masked_detections"] = masked_detections;
  j["new_track_radius_px"] = new_track_radius_px;
  j["detections_per_frame"] = frames > 0 ? static_cast<double>(detections) / frames : 0.0;
  j["tracks"] = tracks;
  j["tracks_kept"] = tracks_kept;
  j["samples"] = samples;
  j["flagged_samples"] = flagged;
  j["links"] = {{"links", link.links},
                {"gap_links", link.gap_links},
                {"tracks_started", link.tracks_started},
                {"largest_component", link.largest_component},
                {"greedy_components", link.greedy_components},
                {"backward_cuts", link.backward_cuts},
                {"tail_cuts", link.tail_cuts},
                {"stitches", link.stitches},
                {"partial_ends", link.partial_ends},
                {"weak_links", link.weak_links},
                {"weak_unlinked", link.weak_unlinked},
                {"weak_trimmed", link.weak_trimmed}};
  j["motion_check"] = {{"predictions", link.predictions},
                       {"hits_ballistic", link.hits_ballistic},
                       {"hits_constant_velocity", link.hits_constant_velocity},
                       {"hits_nearest", link.hits_nearest}};
  j["track_length_histogram"] = {{"bins", {"1", "2", "3-4", "5-9", "10-19", "20-49", ">=50"}},
                                 {"counts", length_histogram}};
  j["median_sigma_vz_m_s"] = median_sigma_vz;
  j["median_detector_noise"] = median_noise;
  j["bed_line"] = {{"row_px", bed_row_px}, {"tilt", bed_tilt}, {"estimated", bed_estimated}};
  j["spot_sigma_px"] = {{"value", spot_sigma_px}, {"estimated", spot_sigma_estimated}};
  j["streaks"]["streak_ecc"] = streak_ecc;
  j["grain_image"] = {{"model", flat_grains ? "flat" : "gaussian"}, {"reason", grain_image_reason}};
  j["streaks"]["fraction_of_strong_detections"] =
      streak_fraction >= 0 ? nlohmann::json(streak_fraction) : nlohmann::json(nullptr);
  j["seconds"] = {{"read", seconds_read},
                  {"measure", seconds_measure},
                  {"background", seconds_background},
                  {"detect", seconds_detect},
                  {"link", seconds_link},
                  {"fit_and_write", seconds_fit_write + seconds_write},
                  {"total", seconds_total}};
  if (selection_injected >= 0) {
    j["selection"] = {{"injected_grain_frames", selection_injected},
                      {"in_window", selection_in_window},
                      {"found_fraction_in_window", selection_found_fraction}};
  }
  j["warnings"] = warnings;
  return j.dump(2);
}

const std::vector<std::string>& TrackOutputs() {
  static const std::vector<std::string> kOutputs = {
      "track.h5", "summary.json", "detections.csv",          "tracks.csv",   "samples.csv",
      "overlay",  "overlay.avi",  "trackpy_comparison.json", "selection.h5", ".selection-run"};
  return kOutputs;
}

core::Status EstimateBedLine(const cv::Mat& mean_image, double* row0, double* tilt) {
  const int h = mean_image.rows, w = mean_image.cols;
  std::vector<double> xs, ys;
  for (int c = 0; c < w; ++c) {
    std::vector<float> col(h);
    for (int r = 0; r < h; ++r) col[r] = mean_image.at<float>(r, c);
    std::vector<float> top(col.begin(), col.begin() + h / 4);
    std::vector<float> bottom(col.end() - std::max(1, h / 20), col.end());
    std::nth_element(top.begin(), top.begin() + top.size() / 2, top.end());
    std::nth_element(bottom.begin(), bottom.begin() + bottom.size() / 2, bottom.end());
    const double sky = top[top.size() / 2], bed = bottom[bottom.size() / 2];
    if (!(bed > sky + 0.05)) continue;
    // The edge: the steepest rise going down the column (the bed band's top), refined to a
    // fraction of a row by a parabola through the gradient peak.
    int best = -1;
    double best_g = 0;
    for (int r = 0; r + 1 < h; ++r) {
      const double g = col[r + 1] - col[r];
      if (g > best_g) {
        best_g = g;
        best = r;
      }
    }
    if (best < 1 || best + 2 >= h || best_g < 0.25 * (bed - sky)) continue;
    const double gm = col[best] - col[best - 1], g0 = best_g, gp = col[best + 2] - col[best + 1];
    const double den = gm - 2 * g0 + gp;
    const double delta = den != 0 ? std::clamp(0.5 * (gm - gp) / den, -0.5, 0.5) : 0.0;
    xs.push_back(c);
    ys.push_back(best + 0.5 + delta);  // gradient samples sit between rows
  }
  if (xs.size() < static_cast<size_t>(w / 4) || xs.size() < 2) {
    return core::Fail(ErrorCode::kData,
                      "cannot estimate the bed line: no bright bed band found in the "
                      "time-averaged image; give calibration.bed_row_px");
  }
  double mx = 0, my = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    mx += xs[i];
    my += ys[i];
  }
  mx /= xs.size();
  my /= xs.size();
  double sxy = 0, sxx = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    sxy += (xs[i] - mx) * (ys[i] - my);
    sxx += (xs[i] - mx) * (xs[i] - mx);
  }
  *tilt = sxx > 0 ? sxy / sxx : 0;
  *row0 = my - *tilt * mx;
  return core::Ok();
}

namespace {

// The first `count` frames of `source` (fewer if it ends), with their indices; kData naming
// `input` when there is none.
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
int BandpassHalfWidth(const TrackOptions& o, double spot_sigma_px) {
  if (o.bandpass_px > 0) return o.bandpass_px;
  const int radius = o.detect.radius_px > 0
                         ? o.detect.radius_px
                         : static_cast<int>(std::lround(2.5 * spot_sigma_px)) + 1;
  return 2 * radius + 1;
}

// "auto" resolved: the temporal median needs a calibrated recording (a static bed, moving
// grains) of at least kMinMedianFrames frames.
BackgroundMode ResolveBackground(const TrackOptions& o, bool calibrated, int frames) {
  const BackgroundMode m = *ParseBackgroundMode(o.background, "background.mode");
  if (m != BackgroundMode::kAuto) return m;
  const bool enough = frames < 0 || frames >= TrackOptions::kMinMedianFrames;
  return calibrated && enough ? BackgroundMode::kMedian : BackgroundMode::kBandpass;
}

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

// SuggestDetector on frames already read (the first background_window + frames of a recording).
// `measure_size` false: the spot size is given, and the measurement is of streaks and polarity.
DetectorSuggestion SuggestFromFrames(const std::vector<cv::Mat>& kept, const TrackOptions& options,
                                     BackgroundMode mode, bool calibrated, bool measure_size,
                                     double full_scale, int frames) {
  DetectorOptions loose = options.StartDetector();
  loose.threshold_sigma = 4;
  loose.min_mass = options.detect.min_mass / std::max(full_scale, 1e-300);  // given in counts
  loose.full_scale = full_scale;
  // The measurement needs widths and elongations of single images, not two grains' streaks
  // (whose pair fits, tried on every poorly fitting round image, made it 6x slower on round
  // tracers, and which cut flat-topped images of one grain in two before it is known whether
  // the grains are flat-topped).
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

}  // namespace

core::Result<DetectorSuggestion> SuggestDetector(const FrameInput& input,
                                                 const TrackOptions& options, bool calibrated,
                                                 int frames) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  auto source = input.Open(options.input);
  if (!source) return tl::unexpected(source.error());
  const BackgroundMode mode = ResolveBackground(options, calibrated, source->get()->size());
  std::vector<cv::Mat> kept;
  std::vector<int> indices;
  const int ahead = mode == BackgroundMode::kMedian ? options.background_window : 0;
  SPLASH_RETURN_IF_ERROR(ReadFirstFrames(source->get(), input, ahead + frames, &kept, &indices));
  return SuggestFromFrames(kept, options, mode, calibrated, /*measure_size=*/true,
                           source->get()->full_scale(), frames);
}

namespace {
// The selection of the run just made (TrackOptions::selection): the same recording with injected
// grains, tracked with the settings it resolved (spot size, streaks, grain image, bed line, gates,
// motion model), into output_dir/.selection-run (removed afterwards), scored into selection.h5.
core::Status MeasureSelection(const FrameInput& input, const core::CameraCalibration& cal,
                              const TrackOptions& options, const DetectorOptions& detect,
                              const LinkerOptions& link, double full_scale,
                              const core::SamplesFile& real,
                              const std::filesystem::path& output_dir,
                              const core::Provenance& provenance, bool show_progress,
                              TrackSummary* summary) {
  constexpr double kWindowLo = 8, kWindowHi = 18;  // the gamma window (docs/statistics.md)
  auto box = InjectionBoxOf(real, kWindowLo, kWindowHi, options.selection);
  if (!box) {
    return core::Fail(ErrorCode::kData, "{}: selection: {}", input.string(), box.error().message);
  }
  TrackOptions o = options;
  o.selection.per_frame = 0;
  o.detect = detect;
  o.streaks = detect.streaks ? "on" : "off";
  o.grain_image = detect.flat_grains ? "flat" : "gaussian";
  o.link = link;
  o.motion = MotionModelName(link.motion);
  o.write_csv = false;
  o.overlay_frames = 0;
  Injector injector(options.selection, *box, cal, detect.spot_sigma_px, detect.flat_grains,
                    full_scale);
  o.frame_hook = [&](int index, cv::Mat& frame) { injector.Inject(index, frame); };
  const std::filesystem::path run_dir = output_dir / ".selection-run";
  std::error_code ec;
  std::filesystem::remove_all(run_dir, ec);
  std::filesystem::create_directories(run_dir, ec);
  if (ec)
    return core::Fail(ErrorCode::kIo, "{}: cannot create: {}", run_dir.string(), ec.message());
  if (show_progress) {
    spdlog::info("track: measuring the selection: {} injected grains per frame",
                 options.selection.per_frame);
  }
  auto run = RunTracking(input, cal, o, run_dir, provenance, show_progress);
  if (!run) return tl::unexpected(run.error());
  auto injected_samples = core::ReadSamples(run_dir / "track.h5");
  if (!injected_samples) return tl::unexpected(injected_samples.error());
  std::vector<InjectedPoint>& points = injector.points();
  MatchInjected(*injected_samples, cal, options.selection.match_px, &points);
  long in_window = 0, found = 0;
  for (const InjectedPoint& p : points) {
    const double zd = p.z / cal.d_m;
    if (zd > kWindowLo && zd < kWindowHi) {
      ++in_window;
      found += p.found;
    }
  }
  SPLASH_RETURN_IF_ERROR(WriteSelectionFile(output_dir / "selection.h5", points, cal, *box,
                                            options.selection, provenance));
  std::filesystem::remove_all(run_dir, ec);
  summary->selection_injected = static_cast<long>(points.size());
  summary->selection_in_window = in_window;
  summary->selection_found_fraction = in_window > 0 ? static_cast<double>(found) / in_window : 0;
  return core::Ok();
}
}  // namespace

namespace {

// Detections given as a table (LinkDetections), by frame, and the frames to link.
struct GivenDetections {
  std::map<int, std::vector<Detection>> by_frame;  // frames without detections absent
  std::vector<int> frames;                         // every frame linked, in order
};

core::Result<GivenDetections> ReadGivenDetections(const core::Table& t, const std::string& name) {
  auto dets = DetectionsFromTable(t, name);
  if (!dets) return tl::unexpected(dets.error());
  GivenDetections g;
  for (Detection& d : *dets) g.by_frame[d.frame].push_back(std::move(d));
  if (g.by_frame.empty()) return g;
  // Every frame from the first to the last, stepped by the smallest difference between frames
  // that hold detections (a run with input.stride k links every k-th frame).
  int step = 0;
  for (auto it = std::next(g.by_frame.begin()); it != g.by_frame.end(); ++it) {
    const int diff = it->first - std::prev(it)->first;
    step = step == 0 ? diff : std::min(step, diff);
  }
  if (step == 0) step = 1;
  for (int f = g.by_frame.begin()->first; f <= g.by_frame.rbegin()->first; f += step) {
    g.frames.push_back(f);
  }
  return g;
}

core::Result<TrackSummary> TrackInputs(const FrameInput* input, const GivenDetections* given,
                                       const std::optional<core::CameraCalibration>& calibration,
                                       const TrackOptions& options,
                                       const std::filesystem::path& output_dir,
                                       const core::Provenance& provenance, bool show_progress);

}  // namespace

bool StreaksConfirmMotion(const Track& t, const std::vector<FittedPoint>& fit,
                          double exposure_frames, const TrackOptions& o) {
  if (!(exposure_frames > 0) || fit.size() != t.points.size() || fit.empty()) return false;
  for (size_t k = 0; k < fit.size(); ++k) {
    const double expected = std::hypot(fit[k].vx, fit[k].vy) * exposure_frames;
    if (expected < 2 * o.streak_confirm_px) return false;
    const TrackPoint& p = t.points[k];
    if (std::fabs(p.streak_length - expected) >
        std::max(o.streak_confirm_px, o.streak_confirm_rel * expected)) {
      return false;
    }
    // Axis against the velocity's direction, modulo 180 degrees.
    const double v_deg = std::atan2(fit[k].vy, fit[k].vx) * 180 / M_PI;
    double diff = std::fmod(std::fabs(p.streak_angle - v_deg), 180.0);
    diff = std::min(diff, 180 - diff);
    if (diff > o.streak_confirm_deg) return false;
  }
  return true;
}

core::Result<TrackSummary> RunTracking(const FrameInput& input,
                                       const std::optional<core::CameraCalibration>& calibration,
                                       const TrackOptions& options,
                                       const std::filesystem::path& output_dir,
                                       const core::Provenance& provenance, bool show_progress) {
  return TrackInputs(&input, nullptr, calibration, options, output_dir, provenance, show_progress);
}

core::Result<TrackSummary> LinkDetections(const core::Table& detections, const std::string& name,
                                          const std::optional<core::CameraCalibration>& calibration,
                                          const TrackOptions& options,
                                          const std::filesystem::path& output_dir,
                                          const core::Provenance& provenance, bool show_progress) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  auto given = ReadGivenDetections(detections, name);
  if (!given) return tl::unexpected(given.error());
  if (options.overlay_frames > 0) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "overlay_frames (--overlay) needs frames: linking given detections draws "
                      "nothing");
  }
  if (options.selection.per_frame > 0) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "selection.per_frame (--selection) needs frames to inject grains into");
  }
  if (calibration && calibration->bed_row_px < 0) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "linking given detections with a calibration needs its bed line "
                      "(bed_row_px): it cannot be estimated without images");
  }
  return TrackInputs(nullptr, &*given, calibration, options, output_dir, provenance, show_progress);
}

namespace {

// RunTracking (`input`: frames) or LinkDetections (`given`: detections), one of them non-null.
core::Result<TrackSummary> TrackInputs(const FrameInput* input, const GivenDetections* given,
                                       const std::optional<core::CameraCalibration>& calibration,
                                       const TrackOptions& options,
                                       const std::filesystem::path& output_dir,
                                       const core::Provenance& provenance, bool show_progress) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  Stopwatch total_sw;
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
  // Frames (RunTracking), or none: given detections (LinkDetections) need no image stage.
  std::unique_ptr<FrameSource> source;
  if (input != nullptr) {
    auto opened = input->Open(options.input);
    if (!opened) return tl::unexpected(opened.error());
    source = std::move(*opened);
  }
  const BackgroundMode bg_mode =
      source ? ResolveBackground(options, calibrated, source->size()) : BackgroundMode::kNone;
  std::error_code ec;
  // Never two runs' files in one folder: an earlier run's are refused, or removed with overwrite.
  core::OutputFolderOptions folder;
  folder.overwrite = options.overwrite;
  SPLASH_RETURN_IF_ERROR(core::PrepareOutputFolder(output_dir, TrackOutputs(), folder));
  TrackSummary summary;
  summary.length_histogram.assign(7, 0);
  summary.pixel_mode = !calibrated;
  summary.background = source ? BackgroundModeName(bg_mode) : "none (detections given)";
  if (calibrated) summary.calibration_defaults = calibration->defaulted;
  DetectorOptions detect = options.detect;
  detect.streaks = options.streaks != "off";
  summary.streaks_reason = options.streaks == "auto" ? "" : "given";
  detect.flat_grains = options.grain_image == "flat";
  summary.grain_image_reason = options.grain_image == "auto" ? "" : "given";
  // Frames read ahead for the measurement below; the main loop takes them before reading on.
  std::vector<cv::Mat> first_frames;
  std::vector<int> first_indices;
  // The first frames are measured only for what is left to them: the spot size, the streak
  // decision and threshold (only where streaks may be fitted), the grain image, and the polarity
  // check that names a forgotten --dark.
  const bool measure =
      source &&
      (detect.spot_sigma_px == 0 || (detect.streak_ecc < 0 && detect.streaks) ||
       options.streaks == "auto" || options.grain_image == "auto" || !options.input.dark_particles);
  if (!measure && detect.streak_ecc < 0) detect.streak_ecc = TrackOptions::kRoundEcc;  // unused
  if (!source) {
    detect.streaks = false;
    summary.streaks_reason = "detections given";
    summary.grain_image_reason = "detections given";
  }
  if (measure) {  // from the first frames
    const int ahead = bg_mode == BackgroundMode::kMedian ? options.background_window : 0;
    if (show_progress) {
      spdlog::info("track: measuring the spot size, streaks and polarity on the first {} frames",
                   ahead + kSuggestFrames);
    }
    Stopwatch sw;
    SPLASH_RETURN_IF_ERROR(ReadFirstFrames(source.get(), *input, ahead + kSuggestFrames,
                                           &first_frames, &first_indices));
    summary.seconds_read += sw.Lap();
    const DetectorSuggestion suggestion = SuggestFromFrames(
        first_frames, options, bg_mode, calibrated,
        /*measure_size=*/detect.spot_sigma_px == 0, source->full_scale(), kSuggestFrames);
    summary.seconds_measure = sw.Lap();
    if (detect.spot_sigma_px == 0) {
      detect.spot_sigma_px = std::clamp(suggestion.spot_sigma_px, 0.3, 20.0);
      summary.spot_sigma_estimated = true;
    }
    if (detect.streak_ecc < 0) detect.streak_ecc = suggestion.streak_ecc;
    if (options.grain_image == "auto") {
      detect.flat_grains = suggestion.flat;
      summary.grain_image_reason =
          suggestion.poor_round_fraction < 0
              ? "no round detection in the first frames was fitted"
              : fmt::format(
                    "{:.1f} % of the strong round detections in the first frames fit a Gaussian "
                    "spot poorly (flat-topped images need {:.0f} % of at least {})",
                    100 * suggestion.poor_round_fraction, 100 * kFlatFraction, kFlatMinimum);
    }
    summary.streak_fraction = suggestion.streak_fraction;
    summary.polarity = suggestion.polarity;
    // In pixel mode the first frames decide; with a calibration the exposure does (below).
    summary.elongated_fraction = suggestion.elongated_fraction;
    if (options.streaks == "auto" && !suggestion.streaks && !calibrated) {
      detect.streaks = false;
      summary.streaks_reason = fmt::format(
          "{:.1f} % of the strong detections in the first frames are elongated beyond noise "
          "(streaks need {:.0f} %)",
          100 * suggestion.elongated_fraction, 100 * TrackOptions::kStreakyFraction);
    }
    // The polarity is that of the frames as the detector sees them (inverted with --dark).
    if (suggestion.polarity < kWrongPolarity) {
      summary.warnings.push_back(fmt::format(
          "the particles look {} on a {} background in the first frames (polarity {:.2f}): {}",
          options.input.dark_particles ? "bright" : "dark",
          options.input.dark_particles ? "dark" : "bright", suggestion.polarity,
          options.input.dark_particles ? "drop --dark" : "use --dark"));
    }
  }
  if (calibrated && options.streaks == "auto" && detect.streaks) {
    // The longest blur the exposure allows a grain at kMaxSpeedUstar u*, where u* is known.
    const core::CameraCalibration& c = *calibration;
    const double blur_px = TrackOptions::kMaxSpeedUstar * c.u_star * c.exposure_s / c.pixel_size_m;
    if (c.exposure_s == 0 ||
        (c.u_star > 0 && blur_px < detect.min_streak_sigmas * detect.spot_sigma_px)) {
      detect.streaks = false;
      summary.streaks_reason = fmt::format(
          "the exposure ({} s) blurs a grain at {:.0f} u* by {:.2f} px, less than a streak's "
          "{:.2f} px",
          c.exposure_s, TrackOptions::kMaxSpeedUstar, blur_px,
          detect.min_streak_sigmas * detect.spot_sigma_px);
    } else if (c.u_star > 0) {
      summary.streaks_reason =
          fmt::format("the exposure ({} s) blurs a grain at {:.0f} u* by up to {:.1f} px",
                      c.exposure_s, TrackOptions::kMaxSpeedUstar, blur_px);
    }
  }
  if (detect.streaks && summary.streaks_reason.empty()) {
    summary.streaks_reason =
        summary.elongated_fraction >= 0
            ? fmt::format(
                  "{:.1f} % of the strong detections in the first frames are elongated "
                  "beyond noise",
                  100 * summary.elongated_fraction)
            : "given";
  }

  summary.streaks = detect.streaks;
  summary.flat_grains = detect.flat_grains;
  summary.spot_sigma_px = detect.spot_sigma_px;
  summary.streak_ecc = detect.streak_ecc;
  // Pixel mode: `cal` stays default-constructed (pixel size and frame rate 0) and is never used
  // for a conversion: no gravity, no exposure, no samples, no bed line.
  core::CameraCalibration cal;
  if (calibrated) cal = *calibration;
  const core::Calibration samples_cal =
      calibrated ? cal.ToSamplesCalibration() : core::Calibration{};
  const double g_red = calibrated ? samples_cal.g_reduced() : 0.0;
  LinkerOptions lo = options.link;
  if (lo.new_track_radius_px == 0)
    lo.new_track_radius_px = TrackOptions::NewTrackRadius(calibration);
  summary.new_track_radius_px = lo.new_track_radius_px;
  lo.motion = options.motion == "auto"
                  ? (calibrated ? MotionModel::kBallistic : MotionModel::kConstantVelocity)
                  : *ParseMotionModel(options.motion, "link.motion");
  summary.motion = MotionModelName(lo.motion);
  if (calibrated) {
    lo.gravity_px = (cal.up == "-y" ? 1 : -1) * g_red /
                    (cal.pixel_size_m * cal.frame_rate_hz * cal.frame_rate_hz);
    if (lo.exposure_frames == 0) lo.exposure_frames = cal.exposure_s * cal.frame_rate_hz;
  }
  Linker linker(lo);
  // Short tracks' velocity fits take gravity as known (VelocityFitOptions::short_track_points).
  VelocityFitOptions velocity = options.velocity;
  velocity.known_ax_px = 0;
  velocity.known_ay_px = lo.gravity_px;
  FrameBackground background(bg_mode, options.background_window, options.background_update,
                             BandpassHalfWidth(options, detect.spot_sigma_px));
  bool min_mass_scaled = false;  // detect.min_mass is given in counts (trackpy's units)
  std::deque<std::pair<int, cv::Mat>> pending;
  std::vector<double> sigma_vz, noise_levels;
  const std::filesystem::path final_h5 = output_dir / "track.h5";
  core::AtomicOutput h5_out(final_h5);
  auto file = core::H5File::Create(h5_out.temp_path());
  if (!file) return tl::unexpected(file.error());
  core::H5Group& root = file->root();
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("splash_format", "track"));
  auto det_table = core::ExtendibleTable::Create(root, "detections", DetectionSpecs());
  if (!det_table) return tl::unexpected(det_table.error());
  auto track_table = core::ExtendibleTable::Create(root, "tracks",
                                                   {{"particle", "1", true},
                                                    {"frame", "frame", true},
                                                    {"x", "px", false},
                                                    {"y", "px", false},
                                                    {"x_fit", "px", false},
                                                    {"y_fit", "px", false},
                                                    {"vx", "px/frame", false},
                                                    {"vy", "px/frame", false},
                                                    {"ax", "px/frame^2", false},
                                                    {"ay", "px/frame^2", false},
                                                    {"sigma_v", "px/frame", false},
                                                    {"residual_rms", "px", false},
                                                    {"at_end", "1", true}});
  if (!track_table) return tl::unexpected(track_table.error());
  std::optional<core::ExtendibleTable> sample_table;  // calibrated only
  if (calibrated) {
    // The columns in the order the rows below fill them; units from core/samples.h.
    auto created = core::ExtendibleTable::Create(
        root, "samples",
        core::SampleColumnSpecs({"particle", "frame", "t", "x", "z", "z_over_d", "vx", "vz",
                                 "sigma_vx", "sigma_vz", "flux", "flags"},
                                samples_cal));
    if (!created) return tl::unexpected(created.error());
    sample_table.emplace(std::move(*created));
  }

  ToSi si{cal};
  // The run's samples (z, vx, vz, flux) for the selection's injection box.
  core::SamplesFile box_samples;
  box_samples.calibration = samples_cal;
  core::Column& box_z = box_samples.table.AddColumn("z", "m");
  core::Column& box_vx = box_samples.table.AddColumn("vx", "m/s");
  core::Column& box_vz = box_samples.table.AddColumn("vz", "m/s");
  core::Column& box_flux = box_samples.table.AddColumn("flux", "counts");
  double full_scale = 1;  // of the frames' format (set from the first frame)
  auto flush_tracks = [&](std::vector<Track> tracks) -> core::Status {
    std::vector<std::vector<double>> tc(13), sc(12);
    for (const Track& t : tracks) {
      ++summary.tracks;
      ++summary.length_histogram[LengthBin(t.points.size())];
      if (t.points.size() < 3) {
        // Too short for a velocity fit: written as measured (velocity from the one step of a
        // two-point track, NaN otherwise), never a sample.
        const double nan = std::numeric_limits<double>::quiet_NaN();
        for (size_t k = 0; k < t.points.size(); ++k) {
          const TrackPoint& p = t.points[k];
          double vx = nan, vy = nan;
          if (t.points.size() == 2) {
            const TrackPoint &a = t.points[0], &b = t.points[1];
            vx = (b.x - a.x) / (b.frame - a.frame);
            vy = (b.y - a.y) / (b.frame - a.frame);
          }
          const double vals[13] = {static_cast<double>(t.id),
                                   static_cast<double>(p.frame),
                                   p.x,
                                   p.y,
                                   p.x,
                                   p.y,
                                   vx,
                                   vy,
                                   nan,
                                   nan,
                                   nan,
                                   nan,
                                   1.0};
          for (int c = 0; c < 13; ++c) tc[c].push_back(vals[c]);
        }
        continue;
      }
      const std::vector<FittedPoint> fit = FitTrack(t, velocity);
      const int n_points = static_cast<int>(t.points.size());
      const bool gives_samples =
          calibrated &&
          (n_points >= options.min_track_length ||
           (options.min_streak_track_length > 0 && n_points >= options.min_streak_track_length &&
            StreaksConfirmMotion(t, fit, lo.exposure_frames, options)));
      if (n_points >= options.min_track_length) ++summary.tracks_kept;
      // The grain's brightness, a covariate of the selection (tracking/selection.h): the median
      // of its detections' integrated intensities, in counts.
      double flux = 0;
      if (gives_samples) {
        std::vector<double> m;
        for (const TrackPoint& p : t.points) m.push_back(p.mass);
        std::nth_element(m.begin(), m.begin() + m.size() / 2, m.end());
        flux = m[m.size() / 2] * full_scale;
      }
      const bool short_fit = n_points < velocity.short_track_points;
      // The residual threshold, grown with the track's median streak length.
      double max_residual = options.max_residual_px;
      if (options.max_residual_rel > 0 && gives_samples) {
        std::vector<double> len;
        for (const TrackPoint& p : t.points) len.push_back(p.streak_length);
        std::nth_element(len.begin(), len.begin() + len.size() / 2, len.end());
        max_residual += options.max_residual_rel * len[len.size() / 2];
      }
      for (size_t k = 0; k < fit.size(); ++k) {
        const FittedPoint& f = fit[k];
        const TrackPoint& p = t.points[k];
        const double vals[13] = {static_cast<double>(t.id),
                                 static_cast<double>(f.frame),
                                 p.x,
                                 p.y,
                                 f.x,
                                 f.y,
                                 f.vx,
                                 f.vy,
                                 f.ax,
                                 f.ay,
                                 f.sigma_vx,
                                 f.residual_rms,
                                 f.at_end ? 1.0 : 0.0};
        for (int c = 0; c < 13; ++c) tc[c].push_back(vals[c]);
        if (!gives_samples) continue;
        const double z = si.Z(f.x, f.y);
        const double vz = si.Vz(f.vx, f.vy);
        const double az = si.Az(f.ax, f.ay);
        const double sv = f.sigma_vy * cal.pixel_size_m * cal.frame_rate_hz;
        int flags = 0;
        if (std::fabs(az + g_red) > options.max_accel * g_red) flags |= 1;
        if (f.at_end) flags |= 2;
        if (f.residual_rms > max_residual) flags |= 4;
        const double svals[12] = {static_cast<double>(t.id),
                                  static_cast<double>(f.frame),
                                  f.frame / cal.frame_rate_hz,
                                  si.X(f.x),
                                  z,
                                  z / cal.d_m,
                                  si.Vx(f.vx),
                                  vz,
                                  f.sigma_vx * cal.pixel_size_m * cal.frame_rate_hz,
                                  sv,
                                  flux,
                                  static_cast<double>(flags)};
        // End points are dropped where the quadratic was fitted off its centre; a short track
        // fitted whole with a known acceleration has the same velocity error at every point.
        const int from_end = short_fit ? options.end_points_dropped
                                       : static_cast<int>(std::min(k, fit.size() - 1 - k));
        if ((flags & (1 | 4)) || from_end < options.end_points_dropped) {
          if (flags & (1 | 4)) ++summary.flagged;
          continue;  // implausible accelerations, bad fits and end points stay in /tracks only
        }
        for (int c = 0; c < 12; ++c) sc[c].push_back(svals[c]);
        if (options.selection.per_frame > 0) {
          box_z.values.push_back(z);
          box_vx.values.push_back(si.Vx(f.vx));
          box_vz.values.push_back(vz);
          box_flux.values.push_back(flux);
        }
        sigma_vz.push_back(sv);
        ++summary.samples;
      }
    }
    SPLASH_RETURN_IF_ERROR(track_table->Append(tc));
    return sample_table ? sample_table->Append(sc) : core::Ok();
  };

  int frames_read = 0;
  // Overlays are written as they are drawn: PNGs one by one, or frames of one video whose
  // temporary is renamed at the end.
  int overlays = 0;
  std::optional<core::AtomicOutput> video_out;
  cv::VideoWriter video;
  if (options.overlay_frames > 0) {
    if (options.overlay_video) {
      video_out.emplace(output_dir / "overlay.avi");
    } else {
      std::filesystem::create_directories(output_dir / "overlay", ec);
    }
  }
  auto write_overlay = [&](const cv::Mat& o8) -> core::Status {
    if (!options.overlay_video) {
      const auto path = output_dir / "overlay" / fmt::format("overlay_{:06d}.png", overlays);
      return core::WriteAtomically(path, [&](const std::filesystem::path& tmp) {
        return cv::imwrite(tmp.string(), o8)
                   ? core::Ok()
                   : core::Fail(ErrorCode::kIo, "{}: cannot write", path.string());
      });
    }
    if (!video.isOpened() &&
        !video.open(video_out->temp_path().string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                    25.0, o8.size(), true)) {
      return core::Fail(ErrorCode::kIo, "{}: cannot open a video writer",
                        video_out->final_path().string());
    }
    video.write(o8);
    return core::Ok();
  };
  int roi_x0, roi_y0, roi_x1, roi_y1;
  SPLASH_RETURN_IF_ERROR(ParseRoi(options.roi, &roi_x0, &roi_y0, &roi_x1, &roi_y1));
  const bool masked = !options.roi.empty() || options.bed_mask_px >= 0;
  auto process = [&](int index, const cv::Mat& frame) -> core::Status {
    if (!min_mass_scaled) {
      // Given detections carry their masses in counts already.
      full_scale = source && source->full_scale() > 0 ? source->full_scale() : 1.0;
      detect.min_mass = options.detect.min_mass / full_scale;
      detect.full_scale = full_scale;
      min_mass_scaled = true;
    }
    Stopwatch sw;
    std::vector<Detection> dets;
    if (source) {
      const cv::Mat& bg = background.For(frame);
      summary.seconds_background += sw.Lap();
      FrameNoise noise;
      dets = DetectGrains(frame, bg, index, detect, &noise);
      noise_levels.push_back(noise.sigma);
    } else if (const auto it = given->by_frame.find(index); it != given->by_frame.end()) {
      dets = it->second;
    }
    if (masked) {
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
      const size_t before = dets.size();
      dets.erase(std::remove_if(dets.begin(), dets.end(), outside), dets.end());
      summary.masked_detections += static_cast<long>(before - dets.size());
    }
    summary.seconds_detect += sw.Lap();
    summary.detections += static_cast<long>(dets.size());
    ++summary.frames;
    core::Table dt = DetectionsTable(dets, full_scale);
    std::vector<std::vector<double>> cols;
    for (const core::Column& c : dt.columns()) cols.push_back(c.values);
    SPLASH_RETURN_IF_ERROR(det_table->Append(cols));
    summary.seconds_write += sw.Lap();
    linker.AddFrame(index, dets);
    summary.seconds_link += sw.Lap();
    if (overlays < options.overlay_frames) {
      cv::Mat o8;
      frame.convertTo(o8, CV_8U, 255.0);
      cv::cvtColor(o8, o8, cv::COLOR_GRAY2BGR);
      // Detections in red: round ones circled, streaks as their fitted segment.
      for (const Detection& d : dets) {
        if (d.streak_length > 0) {
          const double a = d.streak_angle * M_PI / 180, h = 0.5 * d.streak_length;
          const cv::Point2d u(h * std::cos(a), h * std::sin(a)), c(d.x, d.y);
          cv::line(o8, c - u, c + u, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
        } else {
          cv::circle(o8, cv::Point2d(d.x, d.y), 4, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
        }
      }
      // The last 15 points of every live track, in green.
      linker.ForEachLive([&](const Track& t) {
        const size_t n = t.points.size();
        for (size_t k = n > 15 ? n - 15 : 1; k < n; ++k) {
          cv::line(o8, cv::Point2d(t.points[k - 1].x, t.points[k - 1].y),
                   cv::Point2d(t.points[k].x, t.points[k].y), cv::Scalar(0, 200, 0), 1,
                   cv::LINE_AA);
        }
      });
      SPLASH_RETURN_IF_ERROR(write_overlay(o8));
      ++overlays;
    }
    summary.seconds_write += sw.Lap();
    std::vector<Track> finished = linker.TakeFinished();
    summary.seconds_link += sw.Lap();
    const core::Status st = flush_tracks(std::move(finished));
    summary.seconds_fit_write += sw.Lap();
    return st;
  };

  core::ProgressReporter::Options po;
  po.label = "track frames";
  po.enabled = show_progress;
  const int total_frames = source ? source->size() : static_cast<int>(given->frames.size());
  core::ProgressReporter progress(total_frames > 0 ? total_frames : 1, po);
  const size_t lookahead = background.Lookahead(options.background_window);
  // The bed line only where heights are asked for (a calibration), estimated from the temporal
  // median of the first background_window frames whatever the background mode (released once
  // estimated).
  bool bed_done = !calibrated || cal.bed_row_px >= 0;
  BackgroundModel bed_median(options.background_window, options.background_window);
  cv::Mat frame;
  int index = 0;
  size_t next_first = 0;
  if (!source) {  // given detections: every frame, no image
    for (const int f : given->frames) {
      SPLASH_RETURN_IF_ERROR(process(f, frame));
      progress.Add();
    }
  }
  while (source) {
    if (next_first < first_frames.size()) {
      frame = first_frames[next_first];
      index = first_indices[next_first];
      first_frames[next_first++].release();
    } else {
      Stopwatch read_sw;
      auto more = source->Next(&frame, &index);
      summary.seconds_read += read_sw.Lap();
      if (!more) return tl::unexpected(more.error());
      if (!*more) break;
    }
    if (options.frame_hook) options.frame_hook(index, frame);
    if (frame.cols != cal.width_px && cal.width_px > 0) {
      return core::Fail(ErrorCode::kData,
                        "{} frame {}: width {} px differs from calibration.width_px = {}",
                        input->string(), index, frame.cols, cal.width_px);
    }
    background.Add(frame);
    if (!bed_done) bed_median.Add(frame);
    ++frames_read;
    pending.emplace_back(index, frame.clone());
    if (!bed_done && frames_read >= options.background_window) {
      // The temporal median rather than the mean: grains resting on or hopping off the bed
      // would pull the mean's edge up.
      SPLASH_RETURN_IF_ERROR(EstimateBedLine(bed_median.Current(), &cal.bed_row_px, &cal.bed_tilt));
      si.c = cal;
      summary.bed_estimated = bed_done = true;
      bed_median = BackgroundModel(options.background_window, options.background_window);
    }
    if (pending.size() > lookahead && bed_done) {
      SPLASH_RETURN_IF_ERROR(process(pending.front().first, pending.front().second));
      pending.pop_front();
      progress.Add();
    }
  }
  if (!bed_done && frames_read > 0) {
    SPLASH_RETURN_IF_ERROR(EstimateBedLine(bed_median.Current(), &cal.bed_row_px, &cal.bed_tilt));
    si.c = cal;
    summary.bed_estimated = true;
  }
  while (!pending.empty()) {
    SPLASH_RETURN_IF_ERROR(process(pending.front().first, pending.front().second));
    pending.pop_front();
    progress.Add();
  }
  progress.Finish();
  linker.Finish();
  SPLASH_RETURN_IF_ERROR(flush_tracks(linker.TakeFinished()));
  summary.skipped_frames = source ? source->skipped() : 0;
  summary.link = linker.stats();
  summary.bed_row_px = cal.bed_row_px;
  summary.bed_tilt = cal.bed_tilt;
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  summary.median_sigma_vz = median(sigma_vz);
  summary.median_noise = median(noise_levels);
  if (summary.frames == 0) summary.warnings.push_back("no frames were read");
  if (summary.detections == 0) summary.warnings.push_back("no grains detected: empty tables");
  if (const std::string advice = MotionAdvice(summary.link, lo.motion); !advice.empty()) {
    summary.warnings.push_back(advice);
  }
  if (summary.link.greedy_components > 0) {
    summary.warnings.push_back(fmt::format("{} dense link components were solved greedily",
                                           summary.link.greedy_components));
  }
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("units", calibrated ? "calibrated" : "pixel"));
  if (calibrated) {
    SPLASH_RETURN_IF_ERROR(core::WriteCalibrationGroup(root, samples_cal));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("bed_row_px", cal.bed_row_px));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("bed_tilt", cal.bed_tilt));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("pixel_size_m", cal.pixel_size_m));
  }
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("summary_json", summary.ToJson()));
  SPLASH_RETURN_IF_ERROR(core::WriteProvenance(root, provenance));
  SPLASH_RETURN_IF_ERROR(file->Close().map_error([&](const core::Error& e) {
    return core::Error{
        e.code,
        final_h5.string() + ": close failed (disk full or write error); nothing was written"};
  }));
  SPLASH_RETURN_IF_ERROR(h5_out.Commit());
  if (options.write_csv) {
    auto f = core::H5File::Open(final_h5);
    if (!f) return tl::unexpected(f.error());
    for (const char* name : {"detections", "tracks"}) {
      auto t = f->root().ReadTable(name);
      if (!t) return tl::unexpected(t.error());
      SPLASH_RETURN_IF_ERROR(core::WriteCsv(*t, output_dir / (std::string(name) + ".csv"),
                                            provenance.ToCsvComments()));
    }
    if (calibrated) {  // with its `# calibration:` line: a `splash gamma` input
      auto t = f->root().ReadTable("samples");
      if (!t) return tl::unexpected(t.error());
      SPLASH_RETURN_IF_ERROR(core::WriteSamplesCsv(output_dir / "samples.csv",
                                                   core::SamplesFile{*t, samples_cal}, provenance));
    }
  }
  if (video.isOpened()) {
    video.release();
    SPLASH_RETURN_IF_ERROR(video_out->Commit());
  }
  if (calibrated && options.selection.per_frame > 0) {
    SPLASH_RETURN_IF_ERROR(MeasureSelection(*input, cal, options, detect, lo, full_scale,
                                            box_samples, output_dir, provenance, show_progress,
                                            &summary));
  }
  // Last: the file that marks the run complete.
  summary.seconds_total = total_sw.Lap();
  SPLASH_RETURN_IF_ERROR(
      core::WriteTextAtomically(output_dir / "summary.json", summary.ToJson() + "\n"));
  return summary;
}

}  // namespace
}  // namespace splash::tracking
