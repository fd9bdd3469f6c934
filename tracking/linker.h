// Linking detections into tracks, frame by frame (streaming).
//
// Each live track predicts its next position with its motion model (MotionModel): ballistic, a
// constant-acceleration model: its own recent acceleration (second difference of the last three
// points) when it has three points, gravity (g~ in px/frame^2, +y down) otherwise; constant
// velocity; or nearest, the last position. One-point tracks use the mean-flow displacement prior
// (the running median of established links), or with nearest their own position and
// search_radius_px. Candidates are gated around the prediction (radius
// growing with the gap; for tracks with a history, gate_sigma times the rms of their own
// prediction errors, between min_search_radius_px and search_radius_px) through a uniform grid;
// each frame pair is solved as a global sparse linear assignment problem: connected components of
// the gated bipartite graph, each solved exactly by the Hungarian method, links costing their
// squared distance over the squared gate and "no link" 1 (components above `max_component` fall
// back to greedy by cost, counted). Tracks survive up to `max_gap` missing frames. A detection
// whose streak is longer than the track's speed allows is not linked to it. Finished tracks pass
// a forward-backward consistency check (backward_sigma): a link the backward prediction from the
// following points rejects splits the track, and a tail link the forward prediction from the
// three points before it rejects ends it; end points whose streak does not fit the speed are
// dropped. Ended tracks wait a few frames to be joined to a track starting after a longer gap
// (stitch_max_gap), so finished tracks come out up to ~10 frames late. Weak detections
// (Detection::weak, below the detector's main threshold) are gated only to tracks with >= 2
// points, and with exposure_frames > 0 only when their streak is at least as long as the
// track's speed implies (the lower bound of the end-point test below); they never start a
// track, and a finished track's leading weak points are cut (see TakeFinished). They bridge a
// grain's dim frames without adding tracks of noise. Not thread-safe.
#pragma once

#include <string>
#include <vector>

#include "core/error.h"
#include "tracking/detection_grid.h"
#include "tracking/detector.h"

namespace splash::tracking {

// How a track predicts its next position (LinkerOptions::motion).
enum class MotionModel {
  // Constant acceleration: the track's own from its last three points, gravity (gravity_px) with
  // two; saltating grains in a calibrated recording.
  kBallistic,
  // Constant velocity from the last two points, no acceleration: tracers carried by a flow.
  kConstantVelocity,
  // No motion: the last position (trackpy's default); Brownian or slow tracers. The
  // forward-backward check (backward_sigma) is off, the streak-length gate takes the speed of the
  // last step, and track pieces are joined at their ends.
  kNearest,
};
// "ballistic", "constant-velocity", "nearest"; kInvalidArgument naming `key` otherwise.
core::Result<MotionModel> ParseMotionModel(const std::string& name, const std::string& key);
const char* MotionModelName(MotionModel m);

struct LinkerOptions {
  MotionModel motion = MotionModel::kBallistic;
  double search_radius_px = 4.0;      // gate for tracks with >= 2 points
  double new_track_radius_px = 25.0;  // gate for one-point tracks (around the prior)
  int max_gap = 2;                    // missing frames a track may bridge
  double gap_radius_growth_px = 2.0;  // extra gate per missing frame
  // Adaptive gate of established tracks: gate_sigma x the rms of the track's own prediction
  // errors (running mean over its last few links), between min_search_radius_px and
  // search_radius_px; 0: always search_radius_px.
  double gate_sigma = 4;
  double min_search_radius_px = 1.5;
  double gravity_px = 0;                    // g~ / (fps^2 px), +y down
  double prior_dx_px = 0, prior_dy_px = 0;  // initial mean-flow displacement per frame
  int max_component = 400;
  // Shape gate: a detection whose fitted streak is longer than the track's speed x the exposure
  // (in frames) x (1 + streak_excess_rel) + streak_excess_px is not this grain's image alone
  // (two grains' images fitted as one streak, whose centre lies between them) and is not linked
  // to it. Tracks with >= 2 points. At a finished track's first and last point, where a track
  // most often meets another grain or the sheet's edge, the test is tighter (end_streak_excess_*)
  // and two-sided: a streak shorter than the speed x the exposure x (1 - streak_excess_rel) -
  // streak_excess_px is a grain lit for part of the exposure only, entering or leaving the sheet,
  // whose image centre is off its position. Such an end point is dropped. exposure_frames 0: off
  // (splash track sets it from the calibration's exposure_s).
  double exposure_frames = 0;
  double streak_excess_px = 3;
  double streak_excess_rel = 0.2;
  double end_streak_excess_px = 2;
  double end_streak_excess_rel = 0.1;
  // Streak prior of one-point tracks: a detection drawn as a streak of length L at angle theta
  // gives its own displacement per frame, L / exposure_frames along theta, with the sign
  // nearer the mean-flow prior. A one-point track then predicts from it with the gate
  // search_radius_px + streak_prior_rel x the displacement (at most new_track_radius_px), when
  // the streak is at least streak_prior_min_px long and its axis lies within 60 degrees of the
  // mean-flow prior (otherwise the sign is not known: the mean-flow prior and its wide gate).
  // Needs exposure_frames > 0; streak_prior_rel 0: off.
  double streak_prior_rel = 0.15;
  double streak_prior_min_px = 4;
  bool established_first = false;  // assign tracks with >= 2 points before one-point tracks
  // Costs of the assignment: (distance / gate)^2 per link and 1 per track left unlinked or
  // detection starting a track (default), or distance^2 and gate^2 (false). With the latter a
  // new track's wide gate makes leaving it unlinked so costly that it takes an established
  // track's detection (fine preset purity 99.11 % -> 99.37 %, completeness of grains with
  // brightness >= 0.1 92.1 % -> 93.1 %; fast 97.64 % -> 97.59 %, 77.4 % -> 78.3 %).
  bool normalised_cost = true;
  // Forward-backward consistency of finished tracks: a link whose first point the backward
  // prediction from the next three points misses by more than backward_sigma x the track's rms
  // backward error (clamped to min_search_radius_px .. search_radius_px) splits the track
  // there. The last two links, which have no three points after them, must pass the forward
  // prediction from the three points before them under the same rule, or the track ends
  // before them. 0: both off.
  double backward_sigma = 4;
  // Joining track pieces: a track ended (gap beyond max_gap, or cut by the checks above) and a
  // track started at most stitch_max_gap missing frames later are joined when, at its third
  // point, the new one and the ended one, each extrapolated by a straight line under gravity
  // through its five points nearest the gap, meet within stitch_radius_px +
  // stitch_radius_growth_px x (missing frames + 1) both ways (greedy by cost). -1: off.
  int stitch_max_gap = 4;
  double stitch_radius_px = 1.5;
  double stitch_radius_growth_px = 0.5;
  core::Status Validate() const;
};

struct TrackPoint {
  int frame;
  int detection;  // index into the detections of that frame (as passed to AddFrame)
  double x, y;
  double streak_length = 0;  // px, the detection's
  double streak_angle = 0;   // degrees, the detection's (image axes: x right, y down)
  bool weak = false;         // the detection's (Detection::weak)
  double mass = 0;           // the detection's (Detection::mass, full scale)
};

struct Track {
  long id = 0;
  std::vector<TrackPoint> points;
};

struct LinkStats {
  long links = 0, gap_links = 0, tracks_started = 0, greedy_components = 0;
  long largest_component = 0;
  long backward_cuts = 0;  // links removed by the forward-backward consistency check
  long tail_cuts = 0;      // last links removed by the forward check of the track's tail
  long stitches = 0;       // ended tracks joined to a later one (stitch_max_gap)
  long partial_ends = 0;   // first or last points dropped as partly lit streaks
  long weak_links = 0;     // links to weak detections (DetectorOptions::weak_threshold_sigma)
  long weak_unlinked = 0;  // weak detections no track took (they start none)
  long weak_trimmed = 0;   // weak points cut from the start of finished tracks (and pieces)
  // The motion check: for tracks with >= 2 points, how often a detection lay within
  // search_radius_px (+ the gap growth) of each model's prediction ("hits"), out of `predictions`.
  // A chosen model that hits much less often than another is the wrong one (MotionAdvice).
  long predictions = 0;
  long hits_ballistic = 0, hits_constant_velocity = 0, hits_nearest = 0;
};

// A warning when the chosen motion model's predictions miss much more often than another
// model's would (misses of the chosen > 2 x the best one's, and 10 points more, over at least
// 200 predictions), naming the model to try; empty otherwise.
std::string MotionAdvice(const LinkStats& s, MotionModel chosen);

class Linker {
 public:
  explicit Linker(const LinkerOptions& o) : o_(o) {}
  void AddFrame(int frame, const std::vector<Detection>& detections);
  // Tracks that can no longer grow (returned once each); Finish() closes all the others. Every
  // track returned starts with a strong point: weak points at the start of a piece left by the
  // checks below are cut (weak_trimmed), and a piece of weak points only is not returned.
  std::vector<Track> TakeFinished();
  void Finish();
  const LinkStats& stats() const { return stats_; }
  // Calls `f` for every live track (for overlays): the points so far.
  template <typename F>
  void ForEachLive(F&& f) const {
    for (const Live& t : live_) f(t.track);
  }

 private:
  struct Live {
    Track track;
    int last_frame;
    double innovation2 = 0;  // running mean of squared prediction errors (>= 3-point predictions)
    int innovations = 0;
  };
  struct Edge {
    int t, d;
    double cost;
  };
  struct Workspace {  // per-frame buffers, kept to avoid reallocation
    DetectionGrid grid;
    std::vector<int> fill, comp_start, comp_edges, tpos, dpos, ts, ds;
    std::vector<Edge> edges, stage_edges;
    std::vector<double> gate2, cost, det_gate, dxs, dys, pred_x, pred_y;
  };
  void Predict(const Live& t, int frame, double* px, double* py, double* gate) const;
  // The stages of AddFrame, in order. GateLinks: the live tracks' predictions (pred_x, pred_y),
  // squared gates (gate2) and the candidate links within them (edges) with their costs.
  void GateLinks(int frame, const std::vector<Detection>& dets);
  void CountMotionHits(int frame);  // LinkStats::predictions and hits_*
  // The links of `edges`: the matching cascade (established tracks first) over the components
  // of the bipartite graph (linker_assignment.cc).
  void Assign(int nd, std::vector<int>* det_to_track, std::vector<int>* track_to_det);
  // One component's links (edges e0..e1 of comp_edges): exact, or greedy beyond max_component.
  void AssignComponent(const std::vector<Edge>& edges, int e0, int e1,
                       std::vector<int>* det_to_track, std::vector<int>* track_to_det);
  // Linked tracks extended, unlinked ones ended beyond max_gap (Emit), new tracks from the
  // unlinked strong detections, young tracks stitched, the mean-flow displacements kept.
  void ApplyLinks(int frame, const std::vector<Detection>& dets,
                  const std::vector<int>& det_to_track, const std::vector<int>& track_to_det);
  // The longest streak a grain moving `speed` px/frame may draw (LinkerOptions::exposure_frames).
  double MaxStreakLength(double speed) const;
  // The shortest streak a grain moving `speed` px/frame lit for the whole exposure draws: a
  // shorter one was lit for part of it or measured off its centre.
  double MinStreakLength(double speed) const;
  void Emit(Track&& t);  // tail cut and split (below); the last piece to Park
  // Split where forward and backward disagree: the earlier pieces to finished_, the last returned.
  Track SplitBackward(Track&& t);
  void Park(Track&& t);  // to ended_ (a candidate for stitching) or finished_
  // Joins the live tracks `young` (just at three points) to ended tracks; retires old ended ones.
  void Stitch(int frame, const std::vector<int>& young);
  LinkerOptions o_;
  Workspace ws_;
  double prior_dx_ = 0, prior_dy_ = 0;  // mean-flow prior of this frame
  std::vector<Live> live_;
  std::vector<Track> finished_;
  std::vector<Track> ended_;  // ended recently: may still be joined to a young track
  long next_id_ = 0;
  LinkStats stats_;
  std::vector<double> recent_dx_, recent_dy_;
};

// Exact min-cost assignment of a rows x cols cost matrix (row-major), with rows <= cols:
// returns for each row its column. Hungarian method (Kuhn-Munkres, O(n^3)).
std::vector<int> SolveAssignment(const std::vector<double>& cost, int rows, int cols);

}  // namespace splash::tracking
