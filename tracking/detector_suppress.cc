// RefineCandidates and SuppressDuplicates (tracking/detector_stages.h): every candidate refined
// (with the retry of images that look like two streaks), then one detection per image.
#include <omp.h>

#include <algorithm>
#include <cmath>

#include "tracking/detector_stages.h"
#include "tracking/segment_geometry.h"

namespace splash::tracking::detector_internal {
namespace {

// Whether a separate neighbour of candidate k lies beside the streak d (within its length along
// it, more than 1.5 widths across), not beyond its ends.
bool NeighbourBeside(const Candidates& c, size_t k, const Detection& d) {
  const double th = d.streak_angle * M_PI / 180, ct = std::cos(th), st = std::sin(th);
  bool beside = false;
  for (int q : c.separate[k]) {
    const double dx = c.pos[q].second - d.x, dy = c.pos[q].first - d.y;
    beside = beside || (std::fabs(dx * ct + dy * st) < 0.5 * d.streak_length &&
                        std::fabs(-dx * st + dy * ct) > 1.5 * d.sigma_fit);
  }
  return beside;
}

// The detections in suppression order (split streaks first, brightest first, then single ones;
// weak candidates' after all strong ones, in the same order), with the split each belongs to
// (its candidate; -1 for a single detection) in *group. Flags weak candidates' detections.
std::vector<Detection> SuppressionOrder(std::vector<std::array<Detection, 2>>& refined,
                                        const std::vector<char>& count,
                                        const std::vector<char>& is_weak, std::vector<int>* group) {
  std::vector<int> order_split, order_single, weak_split, weak_single;
  for (size_t k = 0; k < refined.size(); ++k) {
    for (int e = 0; e < count[k]; ++e) refined[k][e].weak = is_weak[k];
    if (count[k] == 2) (is_weak[k] ? weak_split : order_split).push_back(static_cast<int>(k));
    if (count[k] == 1) (is_weak[k] ? weak_single : order_single).push_back(static_cast<int>(k));
  }
  auto brightest = [&](int k) {
    return count[k] == 2 ? std::max(refined[k][0].signal, refined[k][1].signal)
                         : refined[k][0].signal;
  };
  for (std::vector<int>* v : {&order_split, &order_single, &weak_split, &weak_single}) {
    std::stable_sort(v->begin(), v->end(),
                     [&](int a, int b) { return brightest(a) > brightest(b); });
  }
  std::vector<Detection> out;
  for (const std::vector<int>* v : {&order_split, &order_single, &weak_split, &weak_single}) {
    for (int k : *v) {
      for (int e = 0; e < count[k]; ++e) {
        out.push_back(refined[k][e]);
        group->push_back(count[k] == 2 ? k : -1);
      }
    }
  }
  return out;
}

}  // namespace

void RefineCandidates(const CandidateRefiner& refiner, const Candidates& c,
                      const DetectorOptions& o, std::vector<std::array<Detection, 2>>* refined_out,
                      std::vector<char>* count_out) {
  std::vector<std::array<Detection, 2>>& refined = *refined_out;
  std::vector<char>& count = *count_out;
  refined.assign(c.size(), {});
  count.assign(c.size(), 0);
#pragma omp parallel for schedule(dynamic, 16)
  for (size_t k = 0; k < c.size(); ++k) {
    bool poor = false;
    count[k] = static_cast<char>(
        refiner.Refine(static_cast<int>(k), refined[k].data(), true, false, &poor));
    // Two streaks side by side look round in the window (its radius cuts them short while they
    // are wide across: a round fit that is poor), or hold several maxima alternating between the
    // two ridges, found separate (their Voronoi cells then cut across both streaks: a streak
    // with separate neighbours). There the split of two streaks measured over the whole image
    // replaces the detection. (A streak without separate neighbours has had its split tried on
    // the same pixels; round grains touching are split well by their Voronoi cells. Retrying
    // them, or streaks whose separate neighbours lie beyond their ends, found no more streaks in
    // the tests and cost much detector time.)
    const bool round = count[k] == 0 || refined[k][0].streak_length == 0;
    const bool beside = !round && NeighbourBeside(c, k, refined[k][0]);
    if (((poor && round) || beside) && count[k] <= 1 && o.split_evidence > 0 && o.streaks) {
      std::array<Detection, 2> pair;
      if (refiner.Refine(static_cast<int>(k), pair.data(), false, true, nullptr) == 2) {
        refined[k] = pair;
        count[k] = 2;
      }
    }
  }
}

std::vector<Detection> SuppressDuplicates(std::vector<std::array<Detection, 2>>& refined,
                                          const std::vector<char>& count,
                                          const std::vector<char>& is_weak,
                                          const DetectorOptions& o, int radius) {
  // Split streaks first: where one candidate's image was found to be two grains, another
  // candidate's single streak over the same image must not hide them.
  std::vector<int> group;
  const std::vector<Detection> out = SuppressionOrder(refined, count, is_weak, &group);
  // Non-maximum suppression: one detection per image, also along a streak (whose smoothed image
  // can hold several maxima). A detection is dropped when its centre lies on the image of a kept
  // one (within `near` of the kept one's segment) or the kept one's centre lies on its image.
  // (A radius of the window plus both half-lengths around the centre also dropped grains flying
  // beside a streak: 0.7 points of the fast preset's in-sheet grain-frames.)
  std::vector<Detection> kept;
  std::vector<int> kept_group;
  kept.reserve(out.size());
  const double near = std::max(0.5 * radius, 1.5 * o.spot_sigma_px);
  auto on_image = [&](const Detection& seg, const Detection& p) {
    const double th = seg.streak_angle * M_PI / 180;
    return SegmentDistance2(p.x - seg.x, p.y - seg.y, std::cos(th), std::sin(th),
                            0.5 * seg.streak_length) < near * near;
  };
  for (size_t i = 0; i < out.size(); ++i) {
    const Detection& d = out[i];
    bool suppressed = false;
    for (size_t j = 0; j < kept.size(); ++j) {
      const Detection& k = kept[j];
      if (group[i] >= 0 && kept_group[j] == group[i]) continue;
      // Neither centre can lie on the other's image when they are farther apart than the longer
      // half-length plus `near` (the cheap test first: most pairs are far apart).
      const double reach = 0.5 * std::max(k.streak_length, d.streak_length) + near;
      if ((d.x - k.x) * (d.x - k.x) + (d.y - k.y) * (d.y - k.y) >= reach * reach) continue;
      if (on_image(k, d) || on_image(d, k)) {
        suppressed = true;
        break;
      }
    }
    if (!suppressed) {
      kept.push_back(d);
      kept_group.push_back(group[i]);
    }
  }
  std::sort(kept.begin(), kept.end(), [](const Detection& a, const Detection& b) {
    return a.y != b.y ? a.y < b.y : a.x < b.x;
  });
  return kept;
}

}  // namespace splash::tracking::detector_internal
