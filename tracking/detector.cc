#include "tracking/detector.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>

#include "tracking/detector_stages.h"

namespace splash::tracking {
namespace {

using namespace detector_internal;

// Per-thread buffers reused across frames: fresh multi-megabyte images each frame cost more in
// page faults than the filtering itself.
struct Workspace {
  cv::Mat sub, smooth;
  std::vector<float> sample;
  Candidates candidates;
  std::vector<std::array<Detection, 2>> refined;
  std::vector<char> count;
};

}  // namespace

core::Status DetectorOptions::Validate() const {
  using core::ErrorCode;
  if (!(spot_sigma_px > 0.2 && spot_sigma_px < 50)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.spot_sigma_px must be in (0.2, 50), got {}", spot_sigma_px);
  }
  if (!(threshold_sigma > 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.threshold_sigma must be > 0");
  }
  if (!(weak_threshold_sigma == 0 ||
        (weak_threshold_sigma > 0 && weak_threshold_sigma < threshold_sigma))) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.weak_threshold_sigma must be 0 (off) or in (0, threshold_sigma = "
                      "{}), got {}",
                      threshold_sigma, weak_threshold_sigma);
  }
  if (!(max_size_px >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.max_size_px must be >= 0 (0: max(6, 3 spot sigmas)), got {}",
                      max_size_px);
  }
  if (!(separation_px >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.separation_px must be >= 0");
  }
  if (radius_px < 0)
    return core::Fail(ErrorCode::kInvalidArgument, "detect.radius_px must be >= 0");
  if (!(split_saddle >= 0 && split_saddle < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.split_saddle must be in [0, 1), got {}",
                      split_saddle);
  }
  if (edge_margin_px < -1) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.edge_margin_px must be >= 0 (or -1: the fit radius), got {}",
                      edge_margin_px);
  }
  if (!(streak_ecc >= 0 && streak_ecc < 1)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.streak_ecc must be in [0, 1), got {}",
                      streak_ecc);
  }
  if (!(streak_noise_sigmas >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.streak_noise_sigmas must be >= 0");
  }
  if (!(min_streak_sigmas >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.min_streak_sigmas must be >= 0");
  }
  if (!(split_streak_chi2 > 0) || !(split_evidence >= 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.split_streak_chi2 must be > 0 and detect.split_evidence >= 0");
  }
  if (centroid_iterations < 1) {
    return core::Fail(ErrorCode::kInvalidArgument, "detect.centroid_iterations must be >= 1");
  }
  if (!(oriented_max_length_px >= 0) || oriented_angles < 1 || oriented_angles > 180) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.oriented_max_length_px must be >= 0 (0: off) and "
                      "detect.oriented_angles in [1, 180], got {} and {}",
                      oriented_max_length_px, oriented_angles);
  }
  if (candidates != "maxima" && candidates != "trackpy") {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.candidates must be \"maxima\" or \"trackpy\", got \"{}\"",
                      candidates);
  }
  if (trackpy_diameter < 0 || (trackpy_diameter > 0 && trackpy_diameter % 2 == 0)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.trackpy_diameter must be odd (trackpy's rule), or 0 for the fit "
                      "window, got {}",
                      trackpy_diameter);
  }
  if (!(trackpy_percentile >= 0 && trackpy_percentile <= 100)) {
    return core::Fail(ErrorCode::kInvalidArgument,
                      "detect.trackpy_percentile must lie in [0, 100], got {}", trackpy_percentile);
  }
  return core::Ok();
}

std::vector<Detection> DetectGrains(const cv::Mat& frame, const cv::Mat& background, int index,
                                    const DetectorOptions& o, FrameNoise* noise_out) {
  thread_local Workspace ws;
  cv::subtract(frame, background, ws.sub);
  cv::GaussianBlur(ws.sub, ws.smooth, cv::Size(0, 0), o.spot_sigma_px);
  const FrameNoise noise = MeasureNoise(ws.sub, ws.smooth, &ws.sample);
  if (noise_out) *noise_out = noise;
  const double threshold = noise.median + o.threshold_sigma * noise.sigma;
  const int radius = FitRadius(o);
  // Candidates from the weak threshold where there is one (their detections flagged weak).
  const float thr = static_cast<float>(
      o.weak_threshold_sigma > 0 ? noise.median + o.weak_threshold_sigma * noise.sigma : threshold);
  // Candidates at least edge_margin from the frame edge (-1: the fit radius, so that every
  // window is whole; with a smaller margin the windows are clipped to the image).
  const int margin = o.edge_margin_px >= 0 ? o.edge_margin_px : radius;
  const int keep = std::min(margin, radius);  // refined centres must stay this far inside
  Candidates& c = ws.candidates;
  c.pos.clear();
  if (o.candidates == "trackpy") {
    TrackpyCandidates(frame, o, radius, &c.pos);
  } else {
    MaximaCandidates(ws.smooth, thr, margin, o.separation_px, &c.pos);
  }
  AddOrientedCandidates(ws.smooth, noise, o, radius, margin, &c);
  // A strong candidate is measured as if the weak ones were not there: it takes no weak
  // neighbour as separate, and every strong detection comes before every weak one in the
  // suppression, so the strong detections are those of the frame without a weak threshold.
  MarkWeak(ws.smooth, threshold, o, &c);
  FindSeparate(ws.smooth, o.split_saddle, radius, &c);
  const CandidateRefiner refiner(frame, ws.sub, ws.smooth, noise, c, o, index, radius, keep);
  RefineCandidates(refiner, c, o, &ws.refined, &ws.count);
  return SuppressDuplicates(ws.refined, ws.count, c.is_weak, o, radius);
}

double FitNoise2(double raw_sigma, double amplitude) {
  return raw_sigma * raw_sigma + kGaussianMismatch2 * amplitude * amplitude;
}

double RadiusOfGyration(const Detection& d) {
  const double s = d.sigma_fit > 0 ? d.sigma_fit : d.size;
  return std::sqrt(2 * s * s + d.streak_length * d.streak_length / 12);
}

core::Table DetectionsTable(const std::vector<Detection>& d, double full_scale) {
  const double fs = full_scale;
  core::Table t;
  auto add = [&](const char* name, const char* unit, bool integer, auto get) {
    auto& v = t.AddColumn(name, unit, integer).values;
    v.reserve(d.size());
    for (const Detection& x : d) v.push_back(get(x));
  };
  add("frame", "frame", true, [](const Detection& x) { return x.frame; });
  add("x", "px", false, [](const Detection& x) { return x.x; });
  add("y", "px", false, [](const Detection& x) { return x.y; });
  add("mass", "counts", false, [&](const Detection& x) { return fs * x.mass; });
  add("size", "px", false, [](const Detection& x) { return RadiusOfGyration(x); });
  add("ecc", "1", false, [](const Detection& x) { return x.ecc; });
  add("signal", "counts", false, [&](const Detection& x) { return fs * x.signal; });
  add("raw_mass", "counts", false, [&](const Detection& x) { return fs * x.raw_mass; });
  add("ep", "px", false, [](const Detection& x) { return x.ep; });
  add("amplitude", "counts", false, [&](const Detection& x) { return fs * x.amplitude; });
  add("sigma_fit", "px", false, [](const Detection& x) { return x.sigma_fit; });
  add("streak_length", "px", false, [](const Detection& x) { return x.streak_length; });
  add("streak_angle", "deg", false, [](const Detection& x) { return x.streak_angle; });
  add("fit_rms", "counts", false, [&](const Detection& x) { return fs * x.fit_rms; });
  add("weak", "1", true, [](const Detection& x) { return x.weak ? 1 : 0; });
  return t;
}

core::Result<std::vector<Detection>> DetectionsFromTable(const core::Table& t,
                                                         const std::string& name) {
  for (const char* c : {"frame", "x", "y"}) {
    if (!t.Has(c)) {
      return core::Fail(core::ErrorCode::kData,
                        "{}: no '{}' column (detections need frame, x, y; optional mass, "
                        "streak_length, streak_angle, weak)",
                        name, c);
    }
  }
  auto column = [&](const char* c) -> const std::vector<double>* {
    return t.Has(c) ? &t.Get(c).values : nullptr;
  };
  // The columns DetectionsTable writes as they are (in counts where it scales by full scale).
  struct Field {
    const char* name;
    double Detection::*member;
  };
  static const Field kFields[] = {
      {"x", &Detection::x},
      {"y", &Detection::y},
      {"mass", &Detection::mass},
      {"ecc", &Detection::ecc},
      {"signal", &Detection::signal},
      {"raw_mass", &Detection::raw_mass},
      {"ep", &Detection::ep},
      {"amplitude", &Detection::amplitude},
      {"sigma_fit", &Detection::sigma_fit},
      {"streak_length", &Detection::streak_length},
      {"streak_angle", &Detection::streak_angle},
      {"fit_rms", &Detection::fit_rms},
  };
  std::vector<const std::vector<double>*> cols;
  for (const Field& f : kFields) cols.push_back(column(f.name));
  const std::vector<double>& frame = t.Get("frame").values;
  const std::vector<double>* size = column("size");
  const std::vector<double>* weak = column("weak");
  std::vector<Detection> out(frame.size());
  for (size_t i = 0; i < frame.size(); ++i) {
    const double f = frame[i];
    if (!(f >= 0) || f != std::floor(f) || f > 1e9) {
      return core::Fail(
          core::ErrorCode::kData,
          "{}: row {} (counting from 1): frame must be a non-negative integer, got {}", name, i + 1,
          f);
    }
    Detection& d = out[i];
    d.frame = static_cast<int>(f);
    for (size_t k = 0; k < cols.size(); ++k) {
      if (cols[k] != nullptr) d.*kFields[k].member = (*cols[k])[i];
    }
    if (!std::isfinite(d.x) || !std::isfinite(d.y)) {
      return core::Fail(core::ErrorCode::kData,
                        "{}: row {} (counting from 1): x and y must be finite", name, i + 1);
    }
    // The table's size is the radius of gyration (RadiusOfGyration); the width it implies.
    if (size != nullptr) {
      const double rg = (*size)[i];
      d.size = std::sqrt(std::max(0.0, 0.5 * (rg * rg - d.streak_length * d.streak_length / 12)));
    }
    if (weak != nullptr) d.weak = (*weak)[i] != 0;
  }
  return out;
}

}  // namespace splash::tracking
