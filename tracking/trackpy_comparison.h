// splash's detections and tracks against trackpy's features and trajectories on the same frames
// (`splash track --reference trackpy.csv`): what a trackpy user asks before switching. Both in
// pixels with the origin at the centre of the top-left pixel (trackpy's convention and
// splash's). Matching is per frame and one to one: each feature to its nearest detection
// within `radius_px`, a detection nearest to several features to the nearest of them. Features
// with a non-finite mass are left out of the mass percentile. Figures:
// - recall: trackpy's features with mass above trackpy's own 20th percentile that have a
//   detection within radius_px (recall_all: of every feature);
// - precision: splash detections with a trackpy feature within radius_px;
// - count_ratio: splash detections / trackpy features per frame, mean and the frame farthest
//   from 1;
// - subpixel_middle: the fraction of splash's sub-pixel parts (x and y) in [0.25, 0.75), 0.5
//   when positions are not locked to pixels;
// - trajectories of >= 5 points: `whole` when every point is matched to a detection of one
//   splash track; `one_track` when the points splash detected, including the first and last,
//   all belong to one splash track (points it missed bridged by the track's gaps);
// - links: of splash's links (consecutive points of a track) whose ends both match trackpy
//   features, the fraction joining two points of one trackpy trajectory.
// Tables: splash's /detections (frame, x, y) and /tracks (particle, frame, x, y); trackpy's
// (frame, x, y, mass, particle). kData naming the missing column otherwise.
#pragma once

#include <string>

#include "core/error.h"
#include "core/table.h"

namespace splash::tracking {

struct TrackpyComparison {
  long features = 0, detections = 0, frames = 0;
  double recall = 0, recall_all = 0, precision = 0;
  double count_ratio_mean = 0, count_ratio_worst = 0;
  double subpixel_middle = 0;
  long trajectories = 0;  // of >= 5 points
  double trajectories_whole = 0, trajectories_one_track = 0;
  long links = 0, links_judged = 0;
  double links_in_trackpy = 0;
  std::string ToJson() const;
};

// trackpy's table has the columns the comparison needs (frame, x, y, mass, particle); kData
// "SOURCE: missing column 'c' (...)" otherwise.
core::Status CheckTrackpyTable(const core::Table& trackpy, const std::string& source);

core::Result<TrackpyComparison> CompareWithTrackpy(const core::Table& detections,
                                                   const core::Table& tracks,
                                                   const core::Table& trackpy,
                                                   double radius_px = 1.0);

}  // namespace splash::tracking
