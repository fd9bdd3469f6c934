#!/usr/bin/env python3
"""Links that touch weak detections (detect.weak_threshold_sigma) in a `splash track` output,
scored against a `splash synth` truth: each track point is given the truth grain within 1.5 px
in its frame (none: -1), and a link between consecutive points of a written track is right when
both points have the same grain. Prints the counts for links between two strong detections and
for links with a weak end, and where the wrong weak links lie.

Usage: /usr/bin/python3 bench/tracking_weak_links.py TRACK_DIR REC_DIR
(TRACK_DIR holds track.h5, REC_DIR the recording's truth.h5). Needs python3-h5py, python3-scipy.
"""
import sys

import h5py
import numpy as np
from scipy.spatial import cKDTree


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    with h5py.File(f"{sys.argv[1]}/track.h5", "r") as f:
        det = {k: f["detections"][k][:] for k in ("frame", "x", "y", "weak")}
        trk = {k: f["tracks"][k][:] for k in ("frame", "particle", "x", "y")}
    with h5py.File(f"{sys.argv[2]}/truth.h5", "r") as f:
        tru = {k: f["truth"][k][:] for k in ("frame", "particle", "x_px", "y_px")}

    # Weak flag of each track point: its detection, matched on (frame, x, y).
    def key(fr, x, y):
        return int(fr), round(float(x), 3), round(float(y), 3)

    weak_of = {key(*v[:3]): v[3] for v in zip(det["frame"], det["x"], det["y"], det["weak"])}
    w = np.array([weak_of.get(key(*v), -1) for v in zip(trk["frame"], trk["x"], trk["y"])])
    print(f"track points {len(w)}, weak {(w == 1).sum()}, not matched to a detection {(w == -1).sum()}")

    # Truth grain of each track point: the nearest within 1.5 px in its frame (-1: none).
    grain = np.full(len(w), -1)
    for fr in np.unique(trk["frame"]):
        m, mt = trk["frame"] == fr, tru["frame"] == fr
        if not mt.any():
            continue
        dist, idx = cKDTree(np.c_[tru["x_px"][mt], tru["y_px"][mt]]).query(
            np.c_[trk["x"][m], trk["y"][m]])
        ids = tru["particle"][mt][idx]
        ids[dist > 1.5] = -1
        grain[m] = ids

    # Links: consecutive points of one track.
    o = np.lexsort((trk["frame"], trk["particle"]))
    same = trk["particle"][o][1:] == trk["particle"][o][:-1]
    a, b = grain[o][:-1][same], grain[o][1:][same]
    wa, wb = w[o][:-1][same], w[o][1:][same]
    row = trk["y"][o][1:][same]
    right = (a == b) & (a >= 0)
    for name, m in (("strong-strong", (wa == 0) & (wb == 0)), ("with a weak end", (wa == 1) | (wb == 1))):
        share = right[m].mean() if m.any() else float("nan")
        print(f"{name} links {m.sum()}: right {100 * share:.2f} %, wrong {(~right[m]).sum()}")
    wrong = ~right & ((wa == 1) | (wb == 1))
    if wrong.any():
        print("wrong weak links: image row (px) 10 / 50 / 90 %:", np.percentile(row[wrong], [10, 50, 90]))
        print("wrong weak links with an end on no grain (> 1.5 px):", ((a[wrong] == -1) | (b[wrong] == -1)).sum())


if __name__ == "__main__":
    main()
