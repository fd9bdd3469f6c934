#include "tracking/track_pipeline.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <optional>

#include "core/atomic_file.h"
#include "core/hdf5_file.h"
#include "core/progress.h"
#include "core/samples.h"

namespace splash::tracking {
namespace {

using core::ErrorCode;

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
  CameraCalibration c;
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

core::Status TrackOptions::Validate() const {
  SPLASH_RETURN_IF_ERROR(input.Validate());
  SPLASH_RETURN_IF_ERROR(StartDetector().Validate());
  SPLASH_RETURN_IF_ERROR(link.Validate());
  SPLASH_RETURN_IF_ERROR(velocity.Validate());
  if (background_window < 3) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.window must be >= 3");
  }
  if (background_update < 1) {
    return core::Fail(ErrorCode::kInvalidArgument, "background.update must be >= 1");
  }
  if (min_track_length < 3) {
    return core::Fail(ErrorCode::kInvalidArgument, "min_track_length must be >= 3");
  }
  if (!(max_accel > 0)) return core::Fail(ErrorCode::kInvalidArgument, "max_accel must be > 0");
  if (!(max_residual_px > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "max_residual_px must be > 0");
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
  j["frames"] = frames;
  j["skipped_frames"] = skipped_frames;
  j["detections"] = detections;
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
  j["track_length_histogram"] = {{"bins", {"1", "2", "3-4", "5-9", "10-19", "20-49", ">=50"}},
                                 {"counts", length_histogram}};
  j["median_sigma_vz_m_s"] = median_sigma_vz;
  j["median_detector_noise"] = median_noise;
  j["bed_line"] = {{"row_px", bed_row_px}, {"tilt", bed_tilt}, {"estimated", bed_estimated}};
  j["spot_sigma_px"] = {{"value", spot_sigma_px}, {"estimated", spot_sigma_estimated}};
  j["streaks"] = {
      {"streak_ecc", streak_ecc},
      {"fraction_of_strong_detections",
       streak_fraction >= 0 ? nlohmann::json(streak_fraction) : nlohmann::json(nullptr)}};
  j["warnings"] = warnings;
  return j.dump(2);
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
core::Status ReadFirstFrames(FrameSource* source, const std::filesystem::path& input, int count,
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

// SuggestDetector on frames already read (the first background_window + frames of a recording).
DetectorSuggestion SuggestFromFrames(const std::vector<cv::Mat>& kept, const TrackOptions& options,
                                     int frames) {
  BackgroundModel background(options.background_window, options.background_window);
  for (const cv::Mat& f : kept) background.Add(f);
  DetectorSuggestion out;
  DetectorOptions loose = options.StartDetector();
  loose.threshold_sigma = 4;
  std::vector<double> sigmas, signals, noises;
  long n_strong = 0, n_streaks = 0;
  const int start = std::max(0, static_cast<int>(kept.size()) - frames);
  for (int k = start; k < static_cast<int>(kept.size()); ++k) {
    FrameNoise noise;
    for (const Detection& d : DetectGrains(kept[k], background.Current(), k, loose, &noise)) {
      signals.push_back((d.signal - noise.median) / noise.sigma);
      if (d.signal > noise.median + 12 * noise.sigma) {
        ++n_strong;
        n_streaks += d.streak_length > 0;
        const bool described = d.ecc < 0.1 || d.streak_length > 0;  // a round spot or a streak
        if (described) sigmas.push_back(d.sigma_fit);
      }
    }
    noises.push_back(noise.sigma);
    ++out.frames;
  }
  auto median = [](std::vector<double> v) {
    if (v.empty()) return 0.0;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
  };
  out.noise = median(noises);
  out.spot_sigma_px = sigmas.empty() ? loose.spot_sigma_px : median(sigmas);
  out.streak_fraction = n_strong > 0 ? static_cast<double>(n_streaks) / n_strong : 0.0;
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

core::Result<DetectorSuggestion> SuggestDetector(const std::filesystem::path& input,
                                                 const TrackOptions& options, int frames) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  auto source = FrameSource::Open(input, options.input);
  if (!source) return tl::unexpected(source.error());
  std::vector<cv::Mat> kept;
  std::vector<int> indices;
  SPLASH_RETURN_IF_ERROR(
      ReadFirstFrames(source->get(), input, options.background_window + frames, &kept, &indices));
  return SuggestFromFrames(kept, options, frames);
}

core::Result<TrackSummary> RunTracking(const std::filesystem::path& input,
                                       const CameraCalibration& calibration,
                                       const TrackOptions& options,
                                       const std::filesystem::path& output_dir,
                                       const core::Provenance& provenance, bool show_progress) {
  SPLASH_RETURN_IF_ERROR(options.Validate());
  SPLASH_RETURN_IF_ERROR(calibration.Validate());
  auto source = FrameSource::Open(input, options.input);
  if (!source) return tl::unexpected(source.error());
  std::error_code ec;
  std::filesystem::create_directories(output_dir, ec);
  if (ec) {
    return core::Fail(ErrorCode::kIo, "{}: cannot create output folder: {}", output_dir.string(),
                      ec.message());
  }
  TrackSummary summary;
  summary.length_histogram.assign(7, 0);
  DetectorOptions detect = options.detect;
  // Frames read ahead for the measurement below; the main loop takes them before reading on.
  std::vector<cv::Mat> first_frames;
  std::vector<int> first_indices;
  if (detect.spot_sigma_px == 0 || detect.streak_ecc < 0) {  // measured from the first frames
    SPLASH_RETURN_IF_ERROR(ReadFirstFrames(source->get(), input,
                                           options.background_window + kSuggestFrames,
                                           &first_frames, &first_indices));
    const DetectorSuggestion suggestion = SuggestFromFrames(first_frames, options, kSuggestFrames);
    if (detect.spot_sigma_px == 0) {
      detect.spot_sigma_px = std::clamp(suggestion.spot_sigma_px, 0.3, 20.0);
      summary.spot_sigma_estimated = true;
    }
    if (detect.streak_ecc < 0) detect.streak_ecc = suggestion.streak_ecc;
    summary.streak_fraction = suggestion.streak_fraction;
  }
  summary.spot_sigma_px = detect.spot_sigma_px;
  summary.streak_ecc = detect.streak_ecc;
  CameraCalibration cal = calibration;
  const core::Calibration samples_cal = cal.ToSamplesCalibration();
  const double g_red = samples_cal.g_reduced();
  LinkerOptions lo = options.link;
  lo.gravity_px = (cal.up == "-y" ? 1 : -1) * g_red /
                  (cal.pixel_size_m * cal.frame_rate_hz * cal.frame_rate_hz);
  if (lo.exposure_frames == 0) lo.exposure_frames = cal.exposure_s * cal.frame_rate_hz;
  Linker linker(lo);
  BackgroundModel background(options.background_window, options.background_update);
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
  auto sample_table = core::ExtendibleTable::Create(root, "samples",
                                                    {{"particle", "1", true},
                                                     {"frame", "frame", true},
                                                     {"t", "s", false},
                                                     {"x", "m", false},
                                                     {"z", "m", false},
                                                     {"z_over_d", "1", false},
                                                     {"vx", "m/s", false},
                                                     {"vz", "m/s", false},
                                                     {"sigma_vx", "m/s", false},
                                                     {"sigma_vz", "m/s", false},
                                                     {"flags", "1", true}});
  if (!sample_table) return tl::unexpected(sample_table.error());

  ToSi si{cal};
  auto flush_tracks = [&](std::vector<Track> tracks) -> core::Status {
    std::vector<std::vector<double>> tc(13), sc(11);
    for (const Track& t : tracks) {
      ++summary.tracks;
      ++summary.length_histogram[LengthBin(t.points.size())];
      if (static_cast<int>(t.points.size()) < options.min_track_length) continue;
      ++summary.tracks_kept;
      const std::vector<FittedPoint> fit = FitTrack(t, options.velocity);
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
        const double z = si.Z(f.x, f.y);
        const double vz = si.Vz(f.vx, f.vy);
        const double az = si.Az(f.ax, f.ay);
        const double sv = f.sigma_vy * cal.pixel_size_m * cal.frame_rate_hz;
        int flags = 0;
        if (std::fabs(az + g_red) > options.max_accel * g_red) flags |= 1;
        if (f.at_end) flags |= 2;
        if (f.residual_rms > options.max_residual_px) flags |= 4;
        const double svals[11] = {static_cast<double>(t.id),
                                  static_cast<double>(f.frame),
                                  f.frame / cal.frame_rate_hz,
                                  si.X(f.x),
                                  z,
                                  z / cal.d_m,
                                  si.Vx(f.vx),
                                  vz,
                                  f.sigma_vx * cal.pixel_size_m * cal.frame_rate_hz,
                                  sv,
                                  static_cast<double>(flags)};
        const int from_end = static_cast<int>(std::min(k, fit.size() - 1 - k));
        if ((flags & (1 | 4)) || from_end < options.end_points_dropped) {
          if (flags & (1 | 4)) ++summary.flagged;
          continue;  // implausible accelerations, bad fits and end points stay in /tracks only
        }
        for (int c = 0; c < 11; ++c) sc[c].push_back(svals[c]);
        sigma_vz.push_back(sv);
        ++summary.samples;
      }
    }
    SPLASH_RETURN_IF_ERROR(track_table->Append(tc));
    return sample_table->Append(sc);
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
  auto process = [&](int index, const cv::Mat& frame) -> core::Status {
    const cv::Mat& bg = background.Current();
    FrameNoise noise;
    std::vector<Detection> dets = DetectGrains(frame, bg, index, detect, &noise);
    noise_levels.push_back(noise.sigma);
    summary.detections += static_cast<long>(dets.size());
    ++summary.frames;
    core::Table dt = DetectionsTable(dets);
    std::vector<std::vector<double>> cols;
    for (const core::Column& c : dt.columns()) cols.push_back(c.values);
    SPLASH_RETURN_IF_ERROR(det_table->Append(cols));
    linker.AddFrame(index, dets);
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
    return flush_tracks(linker.TakeFinished());
  };

  core::ProgressReporter::Options po;
  po.label = "track frames";
  po.enabled = show_progress;
  core::ProgressReporter progress(source->get()->size() > 0 ? source->get()->size() : 1, po);
  const size_t lookahead = static_cast<size_t>(options.background_window / 2);
  bool bed_done = cal.bed_row_px >= 0;
  cv::Mat frame;
  int index = 0;
  size_t next_first = 0;
  while (true) {
    if (next_first < first_frames.size()) {
      frame = first_frames[next_first];
      index = first_indices[next_first];
      first_frames[next_first++].release();
    } else {
      auto more = source->get()->Next(&frame, &index);
      if (!more) return tl::unexpected(more.error());
      if (!*more) break;
    }
    if (frame.cols != cal.width_px && cal.width_px > 0) {
      return core::Fail(ErrorCode::kInvalidArgument,
                        "frame {}: width {} px differs from calibration.width_px = {}", index,
                        frame.cols, cal.width_px);
    }
    background.Add(frame);
    ++frames_read;
    pending.emplace_back(index, frame.clone());
    if (!bed_done && frames_read >= options.background_window) {
      // The temporal median rather than the mean: grains resting on or hopping off the bed
      // would pull the mean's edge up.
      SPLASH_RETURN_IF_ERROR(EstimateBedLine(background.Current(), &cal.bed_row_px, &cal.bed_tilt));
      si.c = cal;
      summary.bed_estimated = bed_done = true;
    }
    if (pending.size() > lookahead && bed_done) {
      SPLASH_RETURN_IF_ERROR(process(pending.front().first, pending.front().second));
      pending.pop_front();
      progress.Add();
    }
  }
  if (!bed_done && frames_read > 0) {
    SPLASH_RETURN_IF_ERROR(EstimateBedLine(background.Current(), &cal.bed_row_px, &cal.bed_tilt));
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
  summary.skipped_frames = source->get()->skipped();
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
  if (summary.link.greedy_components > 0) {
    summary.warnings.push_back(fmt::format("{} dense link components were solved greedily",
                                           summary.link.greedy_components));
  }
  core::Calibration out_cal = samples_cal;
  SPLASH_RETURN_IF_ERROR(core::WriteCalibrationGroup(root, out_cal));
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("summary_json", summary.ToJson()));
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("bed_row_px", cal.bed_row_px));
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("bed_tilt", cal.bed_tilt));
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("pixel_size_m", cal.pixel_size_m));
  SPLASH_RETURN_IF_ERROR(core::WriteProvenance(root, provenance));
  SPLASH_RETURN_IF_ERROR(file->Close().map_error([&](const core::Error& e) {
    return core::Error{e.code, final_h5.string() + ": close failed"};
  }));
  SPLASH_RETURN_IF_ERROR(h5_out.Commit());
  SPLASH_RETURN_IF_ERROR(
      core::WriteTextAtomically(output_dir / "summary.json", summary.ToJson() + "\n"));
  if (options.write_csv) {
    auto f = core::H5File::Open(final_h5);
    if (!f) return tl::unexpected(f.error());
    for (const char* name : {"detections", "tracks", "samples"}) {
      auto t = f->root().ReadTable(name);
      if (!t) return tl::unexpected(t.error());
      SPLASH_RETURN_IF_ERROR(core::WriteCsv(*t, output_dir / (std::string(name) + ".csv"),
                                            provenance.ToCsvComments()));
    }
  }
  if (video.isOpened()) {
    video.release();
    SPLASH_RETURN_IF_ERROR(video_out->Commit());
  }
  return summary;
}

}  // namespace splash::tracking
