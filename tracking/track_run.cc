// TrackRun (tracking/track_stages.h): the frame loop of the tracking pipeline.
#include <algorithm>
#include <deque>

#include "tracking/track_stages.h"

namespace splash::tracking::pipeline_internal {
namespace {

using core::ErrorCode;

// The median of v (0 for none).
double MedianOrZero(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

core::Status TrackRun::Frames(const FrameInput* input, FirstFrames* first, bool show_progress) {
  core::ProgressReporter::Options po;
  po.label = "track frames";
  po.enabled = show_progress;
  const int total_frames = source_ ? source_->size() : static_cast<int>(given_->frames.size());
  core::ProgressReporter progress(total_frames > 0 ? total_frames : 1, po);
  if (!source_) {  // given detections: every frame, no image
    const cv::Mat none;
    for (const int f : given_->frames) {
      SPLASH_RETURN_IF_ERROR(Process(f, none));
      progress.Add();
    }
  } else {
    SPLASH_RETURN_IF_ERROR(SourceFrames(*input, first, &progress));
  }
  progress.Finish();
  return core::Ok();
}

core::Status TrackRun::SourceFrames(const FrameInput& input, FirstFrames* first,
                                    core::ProgressReporter* progress) {
  std::deque<std::pair<int, cv::Mat>> pending;
  const size_t lookahead = background_.Lookahead(o_.background_window);
  // The bed line only where heights are asked for (a calibration), estimated from the temporal
  // median of the first background_window frames whatever the background mode (released once
  // estimated).
  bool bed_done = !calibrated_ || cal_.bed_row_px >= 0;
  BackgroundModel bed_median(o_.background_window, o_.background_window);
  cv::Mat frame;
  int index = 0, frames_read = 0;
  size_t next_first = 0;
  while (true) {
    if (next_first < first->frames.size()) {
      frame = first->frames[next_first];
      index = first->indices[next_first];
      first->frames[next_first++].release();
    } else {
      Stopwatch read_sw;
      auto more = source_->Next(&frame, &index);
      summary_->seconds_read += read_sw.Lap();
      if (!more) return tl::unexpected(more.error());
      if (!*more) break;
    }
    if (o_.frame_hook) o_.frame_hook(index, frame);
    if (frame.cols != cal_.width_px && cal_.width_px > 0) {
      return core::Fail(ErrorCode::kData,
                        "{} frame {}: width {} px differs from calibration.width_px = {}",
                        input.string(), index, frame.cols, cal_.width_px);
    }
    background_.Add(frame);
    if (!bed_done) bed_median.Add(frame);
    ++frames_read;
    pending.emplace_back(index, frame.clone());
    if (!bed_done && frames_read >= o_.background_window) {
      SPLASH_RETURN_IF_ERROR(EstimateBed(&bed_median));
      bed_done = true;
      bed_median = BackgroundModel(o_.background_window, o_.background_window);
    }
    if (pending.size() > lookahead && bed_done) {
      SPLASH_RETURN_IF_ERROR(Process(pending.front().first, pending.front().second));
      pending.pop_front();
      progress->Add();
    }
  }
  if (!bed_done && frames_read > 0) SPLASH_RETURN_IF_ERROR(EstimateBed(&bed_median));
  while (!pending.empty()) {
    SPLASH_RETURN_IF_ERROR(Process(pending.front().first, pending.front().second));
    pending.pop_front();
    progress->Add();
  }
  return core::Ok();
}

// The temporal median rather than the mean: grains resting on or hopping off the bed would pull
// the mean's edge up.
core::Status TrackRun::EstimateBed(BackgroundModel* bed_median) {
  SPLASH_RETURN_IF_ERROR(EstimateBedLine(bed_median->Current(), &cal_.bed_row_px, &cal_.bed_tilt));
  summary_->bed_estimated = true;
  return core::Ok();
}

std::vector<Detection> TrackRun::Detect(int index, const cv::Mat& frame) {
  std::vector<Detection> dets;
  if (source_) {
    Stopwatch sw;
    const cv::Mat& bg = background_.For(frame);
    summary_->seconds_background += sw.Lap();
    FrameNoise noise;
    dets = DetectGrains(frame, bg, index, detect_, &noise);
    noise_levels_.push_back(noise.sigma);
  } else if (const auto it = given_->by_frame.find(index); it != given_->by_frame.end()) {
    dets = it->second;
  }
  if (!o_.roi.empty() || o_.bed_mask_px >= 0) {
    summary_->masked_detections +=
        MaskDetections(o_, roi_x0_, roi_y0_, roi_x1_, roi_y1_, frame, cal_, &dets);
  }
  return dets;
}

core::Status TrackRun::Process(int index, const cv::Mat& frame) {
  if (!min_mass_scaled_) {
    // Given detections carry their masses in counts already.
    full_scale_ = source_ && source_->full_scale() > 0 ? source_->full_scale() : 1.0;
    detect_.min_mass = o_.detect.min_mass / full_scale_;
    detect_.full_scale = full_scale_;
    min_mass_scaled_ = true;
  }
  Stopwatch sw;
  const std::vector<Detection> dets = Detect(index, frame);
  summary_->seconds_detect += sw.Lap();
  summary_->detections += static_cast<long>(dets.size());
  ++summary_->frames;
  SPLASH_RETURN_IF_ERROR(file_.AppendDetections(dets, full_scale_));
  summary_->seconds_write += sw.Lap();
  linker_.AddFrame(index, dets);
  summary_->seconds_link += sw.Lap();
  if (overlay_.Wants()) SPLASH_RETURN_IF_ERROR(overlay_.Write(frame, dets, linker_));
  summary_->seconds_write += sw.Lap();
  std::vector<Track> finished = linker_.TakeFinished();
  summary_->seconds_link += sw.Lap();
  const core::Status st = Flush(finished);
  summary_->seconds_fit_write += sw.Lap();
  return st;
}

core::Status TrackRun::Flush(const std::vector<Track>& tracks) {
  std::vector<std::vector<double>> tc, sc;
  rows_.Add(tracks, full_scale_, &tc, &sc, summary_, &sigma_vz_, &box_);
  return file_.AppendTracks(tc, sc);
}

core::Status TrackRun::Finish() {
  linker_.Finish();
  SPLASH_RETURN_IF_ERROR(Flush(linker_.TakeFinished()));
  TrackSummary& summary = *summary_;
  summary.skipped_frames = source_ ? source_->skipped() : 0;
  summary.link = linker_.stats();
  summary.bed_row_px = cal_.bed_row_px;
  summary.bed_tilt = cal_.bed_tilt;
  summary.median_sigma_vz = MedianOrZero(sigma_vz_);
  summary.median_noise = MedianOrZero(noise_levels_);
  if (summary.frames == 0) summary.warnings.push_back("no frames were read");
  if (summary.detections == 0) summary.warnings.push_back("no grains detected: empty tables");
  if (const std::string advice = MotionAdvice(summary.link, motion_); !advice.empty()) {
    summary.warnings.push_back(advice);
  }
  if (summary.link.greedy_components > 0) {
    summary.warnings.push_back(fmt::format("{} dense link components were solved greedily",
                                           summary.link.greedy_components));
  }
  return core::Ok();
}

}  // namespace splash::tracking::pipeline_internal
