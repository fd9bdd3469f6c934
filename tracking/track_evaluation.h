// Scores tracking output against the truth of a synthetic recording (`splash synth`): matches
// every track point to the nearest true grain image in the same frame, then counts link purity,
// completeness and velocity errors. For the accuracy tests and `bench/` reports. Pure function.
#pragma once

#include <cmath>
#include <string>
#include <unordered_map>
#include <unordered_set>
#include <vector>

#include "core/error.h"
#include "core/table.h"

namespace splash::tracking {

struct TrackScore {
  long track_points = 0, matched_points = 0;
  long links = 0, pure_links = 0;  // consecutive points of one track
  // Links whose points both lie >= 2 d above the bed: a landing grain re-launched in place
  // (rebound or ejection) takes a new truth id, so links at the bed are ambiguous.
  long links_above_bed = 0, pure_links_above_bed = 0;
  long truth_in_sheet = 0, truth_found = 0;         // in-sheet grain-frames; found in a right track
  long truth_detectable = 0, detectable_found = 0;  // those with brightness >= min_brightness
  // In-sheet grain-frames by the ideal matched-filter SNR of their image (truth column `snr`,
  // Renderer::IdealSnr; all zero when the truth has no such column): >= kVisibleSnr, and how
  // many of those were found; >= kCeilingSnr, the most any detector can find at a threshold
  // that passes ~13 noise peaks per frame.
  static constexpr double kVisibleSnr = 5, kCeilingSnr = 3;
  long truth_visible = 0, visible_found = 0, truth_above_ceiling = 0;
  double position_rms_px = 0;
  double vz_rms_error = 0, vz_sd = 0;  // m/s, over matched samples
  double vz_median_abs_error = 0;      // m/s
  double vz_rms_error_window = 0;      // m/s, samples with 8 < z/d < 18
  double vz_sd_window = 0;
  long vz_samples = 0;
  double purity() const { return links > 0 ? static_cast<double>(pure_links) / links : 0; }
  double purity_above_bed() const {
    return links_above_bed > 0 ? static_cast<double>(pure_links_above_bed) / links_above_bed : 0;
  }
  double completeness() const {
    return truth_in_sheet > 0 ? static_cast<double>(truth_found) / truth_in_sheet : 0;
  }
  double detectable_completeness() const {
    return truth_detectable > 0 ? static_cast<double>(detectable_found) / truth_detectable : 0;
  }
  double visible_completeness() const {
    return truth_visible > 0 ? static_cast<double>(visible_found) / truth_visible : 0;
  }
  double ceiling() const {  // share of the in-sheet grain-frames with ideal SNR >= kCeilingSnr
    return truth_in_sheet > 0 ? static_cast<double>(truth_above_ceiling) / truth_in_sheet : 0;
  }
};

// Track points matched to true grains: every grain within match_px (`matches`, one detection of
// two merged grains matches both) and the nearest (`match`, -1: none), for the scored tracks
// only: those of >= min_length points and those with rows in /samples (short tracks whose
// streaks confirm their motion, TrackOptions::min_streak_track_length); the others give no
// samples and their rows stay unmatched. Indexed by row of the tracks table; truth rows.
struct TrackPointMatches {
  std::vector<long> match;
  std::vector<std::vector<long>> matches;
  std::unordered_map<long, int> length;  // points per track
  std::unordered_set<long> with_samples;
  int min_length = 0;
  bool Scored(long id) const {
    auto it = length.find(id);
    return (it != length.end() && it->second >= min_length) || with_samples.count(id) > 0;
  }
  double se = 0;  // sum of the matched points' squared distances, px^2
  long scored = 0, matched = 0;
};

// The matches of ScoreTracking and ScoreSelection (tables as there), made once for both.
TrackPointMatches MatchTrackPoints(const core::Table& tracks, const core::Table& samples,
                                   const core::Table& truth, double match_px, int min_length);

// `tracks`: the /tracks table of track.h5 (particle, frame, x, y in px, at_end); `samples`: its
// /samples table (particle, frame, vz); `truth`: truth.h5's /truth table. A track point matches
// every true grain within `match_px` of its detected position (one detection of two crossing
// grains whose images merge matches both). A link is pure when its two points share a grain. A
// track follows the grain matched by most of its points; a true grain-frame is found when it is
// matched by a point of a track that follows that grain. Only tracks of >= min_length points
// are scored (positions, links, completeness): shorter ones give no samples. Velocity errors
// are taken against the followed grain where the point matches it, else the nearest grain.
TrackScore ScoreTracking(const core::Table& tracks, const core::Table& samples,
                         const core::Table& truth, double match_px = 1.5, int min_length = 5,
                         double min_brightness = 0.1, double d_m = 0);
// The same with the matches made (MatchTrackPoints of these tables).
TrackScore ScoreTracking(const core::Table& tracks, const core::Table& samples,
                         const core::Table& truth, const TrackPointMatches& matches,
                         double min_brightness = 0.1, double d_m = 0);

// Which of the true grain-frames that decide gamma(13d +- 5d) the run kept, and at which stage
// (the selection targets): the in-sheet grain-frames 8 < z/d < 18 with ideal SNR >=
// min_snr (truth column `snr`), by direction (rising vz > 0, falling vz < 0) and by the streak
// length their motion blur draws (|v| exposure / pixel size, px). A grain-frame is `detected`
// when a detection of its frame lies within match_px + streak length / 4 of its image centre
// (a streak's fitted centre may sit off the exposure's middle), and `sampled` when a point of a
// track that follows it (ScoreTracking's rule) is a row of /samples, the rows gamma uses.
// `gamma_ratio_*`: the true gamma over the detected / sampled grain-frames divided by the true
// gamma over all of them (g~ cancels), so 1 - ratio is the selection's own bias of gamma, before
// any velocity error.
struct SelectionClass {
  std::string name;
  long n = 0, detected = 0, sampled = 0;
  double detected_share() const { return n > 0 ? static_cast<double>(detected) / n : NAN; }
  double sampled_share() const { return n > 0 ? static_cast<double>(sampled) / n : NAN; }
};
struct SelectionScore {
  SelectionClass all;
  std::vector<SelectionClass> by_direction;  // "rising", "falling"
  std::vector<SelectionClass> by_streak;     // streak length bins, "0-2 px" ... ">= 30 px"
  double gamma_ratio_detected = NAN, gamma_ratio_sampled = NAN;
};
struct SelectionScoreOptions {
  double d_m = 0;           // grain diameter (z/d of the window); > 0
  double exposure_s = 0;    // >= 0 (0: every streak length is 0)
  double pixel_size_m = 0;  // > 0
  double min_snr = TrackScore::kVisibleSnr;
  double match_px = 1.5;
  int min_length = 5;
  // Upper edges of the streak-length bins, px (the last bin is open).
  std::vector<double> streak_edges_px = {2, 5, 10, 20, 30};
};
// `detections`: track.h5's /detections (frame, x, y); `tracks`, `samples`, `truth` as for
// ScoreTracking (the truth also needs snr, vx, vz, z). Frames beyond the last detection's frame
// are left out (a run of the first frames only). kInvalidArgument for options out of range.
core::Result<SelectionScore> ScoreSelection(const core::Table& detections,
                                            const core::Table& tracks, const core::Table& samples,
                                            const core::Table& truth,
                                            const SelectionScoreOptions& o);
// The same with the matches made (MatchTrackPoints of these tables with o.match_px and
// o.min_length; null: made here).
core::Result<SelectionScore> ScoreSelection(const core::Table& detections,
                                            const core::Table& tracks, const core::Table& samples,
                                            const core::Table& truth,
                                            const TrackPointMatches* matches,
                                            const SelectionScoreOptions& o);

// Both scores as one JSON object (`splash track --truth` writes it to truth_score.json): the
// TrackScore counts and shares, and the selection's classes with n, detected, sampled.
std::string ScoresJson(const TrackScore& t, const SelectionScore& s);

}  // namespace splash::tracking
