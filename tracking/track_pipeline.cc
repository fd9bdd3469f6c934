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
#include "tracking/segment_geometry.h"
#include "tracking/track_stages.h"

namespace splash::tracking {
namespace {

using core::ErrorCode;
using namespace pipeline_internal;

}  // namespace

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
    if (AxisDifference(p.streak_angle, v_deg, 180.0) > o.streak_confirm_deg) return false;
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
  SPLASH_RETURN_IF_ERROR(CheckCalibrationNeeds(options, calibration));
  // Frames (RunTracking), or none: given detections (LinkDetections) need no image stage.
  std::unique_ptr<FrameSource> source;
  if (input != nullptr) {
    auto opened = input->Open(options.input);
    if (!opened) return tl::unexpected(opened.error());
    source = std::move(*opened);
  }
  const BackgroundMode bg_mode =
      source ? ResolveBackground(options, calibrated, source->size()) : BackgroundMode::kNone;
  // Never two runs' files in one folder: an earlier run's are refused, or removed with overwrite.
  core::OutputFolderOptions folder;
  folder.overwrite = options.overwrite;
  SPLASH_RETURN_IF_ERROR(core::PrepareOutputFolder(output_dir, TrackOutputs(), folder));
  TrackSummary summary;
  summary.length_histogram.assign(7, 0);
  summary.pixel_mode = !calibrated;
  summary.background = source ? BackgroundModeName(bg_mode) : "none (detections given)";
  if (calibrated) summary.calibration_defaults = calibration->defaulted;
  DetectorOptions detect;
  FirstFrames first;
  SPLASH_RETURN_IF_ERROR(ResolveDetector(source.get(), input, options, bg_mode, calibration,
                                         show_progress, &detect, &summary, &first));
  // Pixel mode: `cal` stays default-constructed (pixel size and frame rate 0) and is never used
  // for a conversion: no gravity, no exposure, no samples, no bed line.
  core::CameraCalibration cal;
  if (calibrated) cal = *calibration;
  const core::Calibration samples_cal =
      calibrated ? cal.ToSamplesCalibration() : core::Calibration{};
  const double g_red = calibrated ? samples_cal.g_reduced() : 0.0;
  const LinkerOptions lo = ResolveLinker(options, calibration, cal, g_red, &summary);
  TrackRun run(source.get(), given, options, detect, lo, bg_mode, cal, samples_cal, g_red,
               calibrated, output_dir, &summary);
  SPLASH_RETURN_IF_ERROR(run.Open(samples_cal));
  SPLASH_RETURN_IF_ERROR(run.Frames(input, &first, show_progress));
  SPLASH_RETURN_IF_ERROR(run.Finish());
  SPLASH_RETURN_IF_ERROR(
      run.file().Commit(summary, calibrated, run.cal(), samples_cal, provenance));
  if (options.write_csv) {
    SPLASH_RETURN_IF_ERROR(WriteCsvCopies(output_dir, calibrated, samples_cal, provenance));
  }
  SPLASH_RETURN_IF_ERROR(run.overlay().Commit());
  if (calibrated && options.selection.per_frame > 0) {
    SPLASH_RETURN_IF_ERROR(MeasureSelection(*input, run.cal(), options, run.detect(), lo,
                                            run.full_scale(), run.box_samples(), output_dir,
                                            provenance, show_progress, &summary));
  }
  // Last: the file that marks the run complete.
  summary.seconds_total = total_sw.Lap();
  SPLASH_RETURN_IF_ERROR(
      core::WriteTextAtomically(output_dir / "summary.json", summary.ToJson() + "\n"));
  return summary;
}
}  // namespace
}  // namespace splash::tracking
