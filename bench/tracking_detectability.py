#!/usr/bin/python3
"""How many of a synthetic recording's in-sheet grain-frames any detector could find (issue 4:
completeness >= 95 % of in-sheet grain-frames), and how many `splash track` found, per ideal SNR.

The ideal SNR of a grain-frame is the truth's `snr` column (Renderer::IdealSnr in
synth/renderer.h: a matched filter that knows the grain's position, shape and streak,
SNR^2 = sum over pixels of the noise-free image^2 / noise variance). A detector that does not
know where grains are must set its threshold well above the noise of the ~1e4 independent spot-sized cells of a frame: at SNR 4 a
Gaussian noise peak crosses it in 3e-5 of the cells (~0.3 false candidates per frame), at SNR 3
in 1.3e-3 (~13 per frame). The share of in-sheet grain-frames below such a threshold is lost to
every detector.

"Found" is the rule of tracking/track_evaluation.cc (ScoreTracking): a grain-frame is found
when a track of >= 5 points, whose majority grain it is, has a point within 1.5 px of it.

Usage: /usr/bin/python3 bench/tracking_detectability.py REC_DIR [TRACK_DIR]
  REC_DIR: a `splash synth` output (truth.csv with the resolved config in its header, truth.h5);
  TRACK_DIR: a `splash track` output for it (track.h5). Needs python3-h5py, -numpy, -scipy.
"""
import math
import sys
import tomllib

import h5py
import numpy as np
from scipy.spatial import cKDTree


def read_config(rec):
    lines, inside = [], False
    with open(f"{rec}/truth.csv") as f:
        for line in f:
            if not line.startswith("#"):
                break
            if line.startswith("# config:"):
                inside = True
                continue
            if inside:
                if not line.startswith("#   "):
                    break
                lines.append(line[4:])
    if not lines:
        sys.exit(f"{rec}/truth.csv: no '# config:' block in the header")
    return tomllib.loads("".join(lines))


def streak_length_px(cfg, T):
    cam = cfg["camera"]
    return np.hypot(T["vx"], T["vz"]) * cam["exposure_s"] / cam["pixel_size_m"]


def found_rows(T, K, match_px=1.5, min_length=5):
    """Boolean per truth row: found by the rule of ScoreTracking."""
    rows_of = {}
    for i, f in enumerate(T["frame"]):
        rows_of.setdefault(int(f), []).append(i)
    trees = {f: cKDTree(np.c_[T["x_px"][r], T["y_px"][r]]) for f, r in rows_of.items()}
    found = np.zeros(len(T["frame"]), bool)
    pid = K["particle"]
    starts = np.r_[0, np.where(np.diff(pid) != 0)[0] + 1]
    ends = np.r_[starts[1:], len(pid)]
    for a, b in zip(starts, ends):
        matches = []
        for k in range(a, b):
            f = int(K["frame"][k])
            if f not in trees:
                matches.append([])
                continue
            js = trees[f].query_ball_point([K["x"][k], K["y"][k]], match_px)
            matches.append([rows_of[f][j] for j in js])
        votes = {}
        for m in matches:
            for g in {T["particle"][i] for i in m}:
                votes[g] = votes.get(g, 0) + 1
        if not votes or b - a < min_length:
            continue
        major = max(votes, key=votes.get)  # ties: the first seen, as ScoreTracking's map order may differ
        for m in matches:
            for i in m:
                if T["particle"][i] == major:
                    found[i] = True
    return found


def detected_rows(T, D, match_px=1.5):
    """Boolean per truth row: a detection within match_px in its frame."""
    out = np.zeros(len(T["frame"]), bool)
    for f in np.unique(T["frame"]):
        ti = np.where(T["frame"] == f)[0]
        di = np.where(D["frame"] == f)[0]
        if len(di) == 0:
            continue
        d, _ = cKDTree(np.c_[D["x"][di], D["y"][di]]).query(np.c_[T["x_px"][ti], T["y_px"][ti]])
        out[ti] = d <= match_px
    return out


def main():
    if len(sys.argv) not in (2, 3):
        sys.exit(__doc__)
    rec = sys.argv[1]
    cfg = read_config(rec)
    with h5py.File(f"{rec}/truth.h5", "r") as f:
        T = {k: f["truth"][k][()] for k in f["truth"].keys()}
    sheet = T["in_sheet"] == 1
    if "snr" not in T:
        sys.exit(f"{rec}/truth.h5: no snr column (written by splash synth since 2026-12-17; "
                 "render the recording again)")
    snr, L = T["snr"], streak_length_px(cfg, T)
    n = int(sheet.sum())
    print(f"{rec}: {n} in-sheet grain-frames; streak length median {np.median(L[sheet]):.1f} px, "
          f"90 % {np.percentile(L[sheet], 90):.1f} px; ideal SNR median {np.median(snr[sheet]):.1f}")
    for tau in (2, 3, 4, 5):
        print(f"  share with ideal SNR >= {tau}: {(snr[sheet] >= tau).mean():.3f}")
    found = detected = None
    if len(sys.argv) == 3:
        with h5py.File(f"{sys.argv[2]}/track.h5", "r") as f:
            K = {k: f["tracks"][k][()] for k in ("particle", "frame", "x", "y")}
            D = {k: f["detections"][k][()] for k in ("frame", "x", "y")}
        found = found_rows(T, K)
        detected = detected_rows(T, D)
        print(f"  completeness (in-sheet) {found[sheet].mean():.3f}; "
              f"of ideal SNR >= 5: {found[sheet & (snr >= 5)].mean():.3f}")
    edges = [0, 2, 3, 4, 5, 7, 10, 20, 40, math.inf]
    print("\n| ideal SNR | share of in-sheet grain-frames | detected (within 1.5 px) | found (in a right track of >= 5) |")
    print("|---|---|---|---|")
    for lo, hi in zip(edges[:-1], edges[1:]):
        sel = sheet & (snr >= lo) & (snr < hi)
        share = sel.sum() / n
        det = f"{detected[sel].mean():.3f}" if found is not None and sel.any() else "-"
        got = f"{found[sel].mean():.3f}" if found is not None and sel.any() else "-"
        print(f"| {lo:g}-{hi:g} | {share:.3f} | {det} | {got} |")


if __name__ == "__main__":
    main()
