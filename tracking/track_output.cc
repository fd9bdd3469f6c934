// The output stages of the tracking pipeline (tracking/track_stages.h): rows of /tracks and
// /samples from finished tracks, track.h5 and its CSV copies, overlays.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/output_folder.h"
#include "tracking/track_stages.h"

namespace splash::tracking::pipeline_internal {
namespace {

using core::ErrorCode;

constexpr int kTrackColumns = 13, kSampleColumns = 12;

// Appends one row of `n` values to the columns *cols.
void AppendRow(const double* vals, int n, std::vector<std::vector<double>>* cols) {
  for (int c = 0; c < n; ++c) (*cols)[c].push_back(vals[c]);
}

// One row of /tracks: the measured position of p, the rest from f.
void AppendTrackRow(long id, const TrackPoint& p, const FittedPoint& f,
                    std::vector<std::vector<double>>* tc) {
  const double vals[kTrackColumns] = {static_cast<double>(id),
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
  AppendRow(vals, kTrackColumns, tc);
}

// The median of v (the upper one of an even count); v is reordered.
double UpperMedian(std::vector<double>* v) {
  std::nth_element(v->begin(), v->begin() + v->size() / 2, v->end());
  return (*v)[v->size() / 2];
}

int LengthBin(size_t n) {
  if (n <= 1) return 0;
  if (n == 2) return 1;
  if (n <= 4) return 2;
  if (n <= 9) return 3;
  if (n <= 19) return 4;
  if (n <= 49) return 5;
  return 6;
}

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

BoxSamples::BoxSamples(const core::Calibration& cal) {
  file.calibration = cal;
  z = &file.table.AddColumn("z", "m");
  vx = &file.table.AddColumn("vx", "m/s");
  vz = &file.table.AddColumn("vz", "m/s");
  flux = &file.table.AddColumn("flux", "counts");
}

TrackRows::TrackRows(const TrackOptions& options, const VelocityFitOptions& velocity,
                     double exposure_frames, bool calibrated, const core::CameraCalibration& cal,
                     double g_red)
    : o_(options),
      velocity_(velocity),
      exposure_frames_(exposure_frames),
      calibrated_(calibrated),
      cal_(cal),
      g_red_(g_red) {}

void TrackRows::Add(const std::vector<Track>& tracks, double full_scale,
                    std::vector<std::vector<double>>* tc, std::vector<std::vector<double>>* sc,
                    TrackSummary* summary, std::vector<double>* sigma_vz, BoxSamples* box) const {
  tc->assign(kTrackColumns, {});
  sc->assign(kSampleColumns, {});
  for (const Track& t : tracks) {
    ++summary->tracks;
    ++summary->length_histogram[LengthBin(t.points.size())];
    if (t.points.size() < 3) {
      AddShort(t, tc);
    } else {
      AddFitted(t, full_scale, tc, sc, summary, sigma_vz, box);
    }
  }
}

// Too short for a velocity fit: written as measured (velocity from the one step of a two-point
// track, NaN otherwise), never a sample.
void TrackRows::AddShort(const Track& t, std::vector<std::vector<double>>* tc) const {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (size_t k = 0; k < t.points.size(); ++k) {
    const TrackPoint& p = t.points[k];
    FittedPoint f;  // the measured position, no fit
    f.frame = p.frame;
    f.x = p.x;
    f.y = p.y;
    f.vx = f.vy = f.ax = f.ay = f.sigma_vx = f.residual_rms = nan;
    if (t.points.size() == 2) {
      const TrackPoint &a = t.points[0], &b = t.points[1];
      f.vx = (b.x - a.x) / (b.frame - a.frame);
      f.vy = (b.y - a.y) / (b.frame - a.frame);
    }
    f.at_end = true;
    AppendTrackRow(t.id, p, f, tc);
  }
}

void TrackRows::AddFitted(const Track& t, double full_scale, std::vector<std::vector<double>>* tc,
                          std::vector<std::vector<double>>* sc, TrackSummary* summary,
                          std::vector<double>* sigma_vz, BoxSamples* box) const {
  const TrackOptions& options = o_;
  const core::CameraCalibration& cal = cal_;
  const ToSi si{cal_};
  const std::vector<FittedPoint> fit = FitTrack(t, velocity_);
  const int n_points = static_cast<int>(t.points.size());
  const bool gives_samples =
      calibrated_ &&
      (n_points >= options.min_track_length ||
       (options.min_streak_track_length > 0 && n_points >= options.min_streak_track_length &&
        StreaksConfirmMotion(t, fit, exposure_frames_, options)));
  if (n_points >= options.min_track_length) ++summary->tracks_kept;
  // The grain's brightness, a covariate of the selection (tracking/selection.h): the median
  // of its detections' integrated intensities, in counts.
  double flux = 0;
  if (gives_samples) {
    std::vector<double> m;
    for (const TrackPoint& p : t.points) m.push_back(p.mass);
    flux = UpperMedian(&m) * full_scale;
  }
  const bool short_fit = n_points < velocity_.short_track_points;
  // The residual threshold, grown with the track's median streak length.
  double max_residual = options.max_residual_px;
  if (options.max_residual_rel > 0 && gives_samples) {
    std::vector<double> len;
    for (const TrackPoint& p : t.points) len.push_back(p.streak_length);
    max_residual += options.max_residual_rel * UpperMedian(&len);
  }
  for (size_t k = 0; k < fit.size(); ++k) {
    const FittedPoint& f = fit[k];
    const TrackPoint& p = t.points[k];
    AppendTrackRow(t.id, p, f, tc);
    if (!gives_samples) continue;
    const double z = si.Z(f.x, f.y);
    const double vz = si.Vz(f.vx, f.vy);
    const double az = si.Az(f.ax, f.ay);
    const double sv = f.sigma_vy * cal.pixel_size_m * cal.frame_rate_hz;
    int flags = 0;
    if (std::fabs(az + g_red_) > options.max_accel * g_red_) flags |= 1;
    if (f.at_end) flags |= 2;
    if (f.residual_rms > max_residual) flags |= 4;
    const double svals[kSampleColumns] = {static_cast<double>(t.id),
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
    const int from_end =
        short_fit ? options.end_points_dropped : static_cast<int>(std::min(k, fit.size() - 1 - k));
    if ((flags & (1 | 4)) || from_end < options.end_points_dropped) {
      if (flags & (1 | 4)) ++summary->flagged;
      continue;  // implausible accelerations, bad fits and end points stay in /tracks only
    }
    AppendRow(svals, kSampleColumns, sc);
    if (options.selection.per_frame > 0) {
      box->z->values.push_back(z);
      box->vx->values.push_back(si.Vx(f.vx));
      box->vz->values.push_back(vz);
      box->flux->values.push_back(flux);
    }
    sigma_vz->push_back(sv);
    ++summary->samples;
  }
}

core::Status TrackFile::Create(bool calibrated, const core::Calibration& samples_cal) {
  auto file = core::H5File::Create(out_.temp_path());
  if (!file) return tl::unexpected(file.error());
  file_.emplace(std::move(*file));
  core::H5Group& root = file_->root();
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("splash_format", "track"));
  auto det_table = core::ExtendibleTable::Create(root, "detections", DetectionSpecs());
  if (!det_table) return tl::unexpected(det_table.error());
  detections_.emplace(std::move(*det_table));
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
  tracks_.emplace(std::move(*track_table));
  if (calibrated) {
    // The columns in the order TrackRows fills them; units from core/samples.h.
    auto created = core::ExtendibleTable::Create(
        root, "samples",
        core::SampleColumnSpecs({"particle", "frame", "t", "x", "z", "z_over_d", "vx", "vz",
                                 "sigma_vx", "sigma_vz", "flux", "flags"},
                                samples_cal));
    if (!created) return tl::unexpected(created.error());
    samples_.emplace(std::move(*created));
  }
  return core::Ok();
}

core::Status TrackFile::AppendDetections(const std::vector<Detection>& dets, double full_scale) {
  core::Table dt = DetectionsTable(dets, full_scale);
  std::vector<std::vector<double>> cols;
  for (const core::Column& c : dt.columns()) cols.push_back(c.values);
  return detections_->Append(cols);
}

core::Status TrackFile::AppendTracks(const std::vector<std::vector<double>>& tc,
                                     const std::vector<std::vector<double>>& sc) {
  SPLASH_RETURN_IF_ERROR(tracks_->Append(tc));
  return samples_ ? samples_->Append(sc) : core::Ok();
}

core::Status TrackFile::Commit(const TrackSummary& summary, bool calibrated,
                               const core::CameraCalibration& cal,
                               const core::Calibration& samples_cal,
                               const core::Provenance& provenance) {
  core::H5Group& root = file_->root();
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("units", calibrated ? "calibrated" : "pixel"));
  if (calibrated) {
    SPLASH_RETURN_IF_ERROR(core::WriteCalibrationGroup(root, samples_cal));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("bed_row_px", cal.bed_row_px));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("bed_tilt", cal.bed_tilt));
    SPLASH_RETURN_IF_ERROR(root.SetAttribute("pixel_size_m", cal.pixel_size_m));
  }
  SPLASH_RETURN_IF_ERROR(root.SetAttribute("summary_json", summary.ToJson()));
  SPLASH_RETURN_IF_ERROR(core::WriteProvenance(root, provenance));
  SPLASH_RETURN_IF_ERROR(file_->Close().map_error([&](const core::Error& e) {
    return core::Error{e.code,
                       out_.final_path().string() +
                           ": close failed (disk full or write error); nothing was written"};
  }));
  return out_.Commit();
}

core::Status WriteCsvCopies(const std::filesystem::path& output_dir, bool calibrated,
                            const core::Calibration& samples_cal,
                            const core::Provenance& provenance) {
  auto f = core::H5File::Open(output_dir / "track.h5");
  if (!f) return tl::unexpected(f.error());
  for (const char* name : {"detections", "tracks"}) {
    auto t = f->root().ReadTable(name);
    if (!t) return tl::unexpected(t.error());
    SPLASH_RETURN_IF_ERROR(
        core::WriteCsv(*t, output_dir / (std::string(name) + ".csv"), provenance.ToCsvComments()));
  }
  if (calibrated) {  // with its `# calibration:` line: a `splash gamma` input
    auto t = f->root().ReadTable("samples");
    if (!t) return tl::unexpected(t.error());
    SPLASH_RETURN_IF_ERROR(core::WriteSamplesCsv(output_dir / "samples.csv",
                                                 core::SamplesFile{*t, samples_cal}, provenance));
  }
  return core::Ok();
}

OverlayWriter::OverlayWriter(const TrackOptions& options, const std::filesystem::path& output_dir)
    : o_(options), dir_(output_dir) {
  if (o_.overlay_frames <= 0) return;
  if (o_.overlay_video) {
    video_out_.emplace(output_dir / "overlay.avi");
  } else {
    std::error_code ec;
    std::filesystem::create_directories(output_dir / "overlay", ec);
  }
}

core::Status OverlayWriter::Write(const cv::Mat& frame, const std::vector<Detection>& dets,
                                  const Linker& linker) {
  cv::Mat o8;
  frame.convertTo(o8, CV_8U, 255.0);
  cv::cvtColor(o8, o8, cv::COLOR_GRAY2BGR);
  for (const Detection& d : dets) {
    if (d.streak_length > 0) {
      const double a = d.streak_angle * M_PI / 180, h = 0.5 * d.streak_length;
      const cv::Point2d u(h * std::cos(a), h * std::sin(a)), c(d.x, d.y);
      cv::line(o8, c - u, c + u, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    } else {
      cv::circle(o8, cv::Point2d(d.x, d.y), 4, cv::Scalar(0, 0, 255), 1, cv::LINE_AA);
    }
  }
  linker.ForEachLive([&](const Track& t) {
    const size_t n = t.points.size();
    for (size_t k = n > 15 ? n - 15 : 1; k < n; ++k) {
      cv::line(o8, cv::Point2d(t.points[k - 1].x, t.points[k - 1].y),
               cv::Point2d(t.points[k].x, t.points[k].y), cv::Scalar(0, 200, 0), 1, cv::LINE_AA);
    }
  });
  SPLASH_RETURN_IF_ERROR(WriteImage(o8));
  ++written_;
  return core::Ok();
}

core::Status OverlayWriter::WriteImage(const cv::Mat& o8) {
  if (!o_.overlay_video) {
    const auto path = dir_ / "overlay" / fmt::format("overlay_{:06d}.png", written_);
    return core::WriteAtomically(path, [&](const std::filesystem::path& tmp) {
      return cv::imwrite(tmp.string(), o8)
                 ? core::Ok()
                 : core::Fail(ErrorCode::kIo, "{}: cannot write", path.string());
    });
  }
  if (!video_.isOpened() &&
      !video_.open(video_out_->temp_path().string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'),
                   25.0, o8.size(), true)) {
    return core::Fail(ErrorCode::kIo, "{}: cannot open a video writer",
                      video_out_->final_path().string());
  }
  video_.write(o8);
  return core::Ok();
}

core::Status OverlayWriter::Commit() {
  if (!video_.isOpened()) return core::Ok();
  video_.release();
  return video_out_->Commit();
}

}  // namespace splash::tracking::pipeline_internal
