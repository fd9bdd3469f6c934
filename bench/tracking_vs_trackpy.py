#!/usr/bin/python3
"""splash track against trackpy on the same real frames (issue 24's parity figures).

Usage: tracking_vs_trackpy.py TRACK_DIR TRACKPY_CSV [--json OUT]

TRACK_DIR is a `splash track ... --csv` output folder (detections.csv, tracks.csv); TRACKPY_CSV is
trackpy's features with trajectory ids (columns y, x, mass, frame, particle; pixel units, origin
at the centre of the top-left pixel, as splash's). Prints, and with --json writes:
- recall: the fraction of trackpy's features with mass above trackpy's own 20th percentile that
  have a splash detection within 1 px in the same frame;
- precision: the fraction of splash detections with a trackpy feature within 1 px;
- per-frame counts: splash / trackpy, the worst frame;
- pixel locking: the fraction of splash's sub-pixel parts (x and y) in [0.25, 0.75) (0.5 unlocked);
- trajectories: the fraction of trackpy's trajectories of >= 5 points whose every point is matched
  to a detection of one and the same splash track;
- links: of splash's links (consecutive points of a track) whose two ends are both matched to
  trackpy features, the fraction that join two points of one trackpy trajectory.
Needs python3-numpy and python3-scipy (Debian).
"""
import argparse
import csv
import json
import sys

import numpy as np
from scipy.spatial import cKDTree


def read_csv(path):
    with open(path) as f:
        rows = [line for line in f if not line.startswith('#')]
    r = csv.DictReader(rows)
    cols = {k: [] for k in r.fieldnames}
    for row in r:
        for k in cols:
            cols[k].append(float(row[k]) if row[k] not in ('', 'nan') else np.nan)
    return {k: np.array(v) for k, v in cols.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('track_dir')
    ap.add_argument('trackpy_csv')
    ap.add_argument('--json')
    ap.add_argument('--radius', type=float, default=1.0)
    a = ap.parse_args()
    det = read_csv(a.track_dir + '/detections.csv')
    trk = read_csv(a.track_dir + '/tracks.csv')
    tp = read_csv(a.trackpy_csv)
    frames = sorted(set(tp['frame'].astype(int)))
    m20 = np.percentile(tp['mass'], 20)
    out = {}
    # Per frame: nearest-neighbour matches both ways.
    tp_match = np.full(len(tp['x']), -1)  # index of the matched splash detection
    det_matched = np.zeros(len(det['x']), bool)
    counts = []
    det_idx_of = {}  # (frame, x, y) -> detection index, for the track points
    for f in frames:
        it = np.nonzero(tp['frame'] == f)[0]
        idet = np.nonzero(det['frame'] == f)[0]
        counts.append((len(idet), len(it)))
        if len(idet) == 0 or len(it) == 0:
            continue
        dtree = cKDTree(np.c_[det['x'][idet], det['y'][idet]])
        dist, j = dtree.query(np.c_[tp['x'][it], tp['y'][it]])
        ok = dist <= a.radius
        tp_match[it[ok]] = idet[j[ok]]
        ttree = cKDTree(np.c_[tp['x'][it], tp['y'][it]])
        dist2, _ = ttree.query(np.c_[det['x'][idet], det['y'][idet]])
        det_matched[idet] = dist2 <= a.radius
        for k in idet:
            det_idx_of[(f, round(det['x'][k], 6), round(det['y'][k], 6))] = k
    strong = tp['mass'] > m20
    out['recall_above_p20'] = float(np.mean(tp_match[strong] >= 0))
    out['recall_all'] = float(np.mean(tp_match >= 0))
    out['precision'] = float(np.mean(det_matched))
    ratios = [s / t for s, t in counts if t > 0]
    out['count_ratio_mean'] = float(np.mean(ratios))
    out['count_ratio_worst'] = float(ratios[int(np.argmax(np.abs(np.array(ratios) - 1)))])
    frac = np.r_[det['x'] - np.floor(det['x']), det['y'] - np.floor(det['y'])]
    out['subpixel_middle_fraction'] = float(np.mean((frac >= 0.25) & (frac < 0.75)))
    # Track ids of detections.
    det_track = np.full(len(det['x']), -1)
    for k in range(len(trk['x'])):
        key = (int(trk['frame'][k]), round(trk['x'][k], 6), round(trk['y'][k], 6))
        if key in det_idx_of:
            det_track[det_idx_of[key]] = int(trk['particle'][k])
    # trackpy trajectories of >= 5 points reproduced whole.
    whole = n5 = 0
    for p in np.unique(tp['particle']):
        idx = np.nonzero(tp['particle'] == p)[0]
        if len(idx) < 5:
            continue
        n5 += 1
        m = tp_match[idx]
        if np.all(m >= 0):
            ids = det_track[m]
            whole += bool(ids[0] >= 0 and np.all(ids == ids[0]))
    out['trajectories_ge5'] = n5
    out['trajectories_whole'] = float(whole / max(n5, 1))
    # splash's links against trackpy's trajectories.
    det_to_tp = np.full(len(det['x']), -1)
    det_to_tp[tp_match[tp_match >= 0]] = np.nonzero(tp_match >= 0)[0]
    order = np.lexsort((trk['frame'], trk['particle']))
    links = judged = agree = 0
    prev = None
    for k in order:
        key = (int(trk['frame'][k]), round(trk['x'][k], 6), round(trk['y'][k], 6))
        d = det_idx_of.get(key, -1)
        if prev is not None and prev[0] == trk['particle'][k]:
            links += 1
            a_, b_ = prev[1], d
            if a_ >= 0 and b_ >= 0 and det_to_tp[a_] >= 0 and det_to_tp[b_] >= 0:
                judged += 1
                agree += tp['particle'][det_to_tp[a_]] == tp['particle'][det_to_tp[b_]]
        prev = (trk['particle'][k], d)
    out['links'] = links
    out['links_judged'] = judged
    out['links_in_trackpy'] = float(agree / max(judged, 1))
    out['splash_detections_per_frame'] = float(np.mean([s for s, _ in counts]))
    out['trackpy_features_per_frame'] = float(np.mean([t for _, t in counts]))
    for k, v in out.items():
        print(f'{k}: {v:.4f}' if isinstance(v, float) else f'{k}: {v}')
    if a.json:
        with open(a.json, 'w') as f:
            json.dump(out, f, indent=2)
    return 0


if __name__ == '__main__':
    sys.exit(main())
