#!/usr/bin/python3
"""Tracked gamma(13d +- 5d) and where the window's grain-frames are lost, on synthetic presets.

For each preset and seed, renders a recording (`splash synth`, cached in --work), tracks it with
each given configuration (`splash track --truth`, one thread per run, --jobs runs at a time),
estimates gamma of the tracks and of the truth (`splash gamma`), and writes one CSV row per
(preset, seed, config): the tracked and true gamma with their 95 % time-block intervals, the
bias, whether the truth lies inside the tracked interval, link purity, the vz error, and the
detected / sampled shares and gamma ratios of `ScoreSelection` (truth_score.json).

    bench/tracking_stages.py --work /tmp/stages --presets fast,fine,disc --seeds 1001,1002 \
        --frames 4000 --config default= --config short=short.toml --csv out.csv

A config is NAME=TOML (empty: the defaults). Prints a markdown table of the rows.
"""
import argparse
import concurrent.futures as cf
import csv
import json
import os
import pathlib
import subprocess
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parent.parent


def run(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        sys.exit(f"failed ({r.returncode}): {' '.join(map(str, cmd))}\n{r.stderr[-2000:]}")
    return r


def synth(splash, work, preset, seed, frames):
    out = work / f"{preset}_{seed}_{frames}"
    if not (out / "truth.h5").exists():
        run([splash, "--quiet", "synth", "--config", ROOT / "data_samples" / f"synth_{preset}.toml",
             "--frames", str(frames), "--seed", str(seed), "-o", out])
    return out


def track(splash, scene, name, toml, reuse):
    out = scene.parent / f"{scene.name}__{name}"
    done = out / "gamma" / "gamma.json"
    cmd = [splash, "--quiet", "track", scene / "frames", "--calib", scene / "calibration.toml", "--truth",
           scene / "truth.h5", "--threads", "1", "-o", out, "--overwrite"]
    if toml:
        cmd += ["--config", toml]
    t0 = time.time()
    g = out / "gamma"
    if reuse and done.exists():
        wall = json.load(open(out / "summary.json"))["seconds"]["total"]
    else:
        run(cmd)
        wall = time.time() - t0
        run([splash, "--quiet", "gamma", out / "track.h5", scene / "samples_truth.h5", "-o", g,
             "--overwrite", "--threads", "1"])
    gj = json.load(open(g / "gamma.json"))
    ts = json.load(open(out / "truth_score.json"))
    tr, tt = gj["runs"][0], gj["runs"][1]
    ci = lambda r: r["intervals"]["time_block_bootstrap_t"]
    w = ts["window_selection"]
    by_dir = {c["class"]: c for c in w["by_direction"]}
    return {
        "gamma_tracked": tr["gamma"], "tracked_lo": ci(tr)["lo"], "tracked_hi": ci(tr)["hi"],
        "gamma_truth": tt["gamma"], "truth_lo": ci(tt)["lo"], "truth_hi": ci(tt)["hi"],
        "blocks": tr["counts"]["blocks"],
        "bias": tr["gamma"] / tt["gamma"] - 1,
        "truth_inside": ci(tr)["lo"] <= tt["gamma"] <= ci(tr)["hi"],
        "purity": ts["link_purity"], "vz_error": ts["vz_rms_error_over_sd"],
        "vz_error_window": ts["vz_rms_error_over_sd_window"],
        "detected": w["all"]["detected_share"], "sampled": w["all"]["sampled_share"],
        "detected_rising": by_dir["rising"]["detected_share"],
        "detected_falling": by_dir["falling"]["detected_share"],
        "ratio_detected": w["gamma_ratio_detected"], "ratio_sampled": w["gamma_ratio_sampled"],
        "track_wall_s": wall,
    }


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawTextHelpFormatter)
    ap.add_argument("--splash", default=str(ROOT / "build" / "bin" / "splash"))
    ap.add_argument("--work", required=True, type=pathlib.Path)
    ap.add_argument("--presets", default="fast,fine,disc")
    ap.add_argument("--seeds", default="1001,1002")
    ap.add_argument("--frames", type=int, default=4000)
    ap.add_argument("--config", action="append", default=[], help="NAME=TOML (empty: defaults)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--csv", type=pathlib.Path)
    ap.add_argument("--reuse", action="store_true",
                    help="keep finished runs found in --work (same name) instead of rerunning")
    a = ap.parse_args()
    a.work.mkdir(parents=True, exist_ok=True)
    configs = [c.split("=", 1) for c in (a.config or ["default="])]
    for name, toml in configs:
        if toml and not os.path.exists(toml):
            sys.exit(f"--config {name}: no such file {toml}")
    jobs = []
    with cf.ThreadPoolExecutor(a.jobs) as ex:
        scenes = {(p, s): ex.submit(synth, a.splash, a.work, p, int(s), a.frames)
                  for p in a.presets.split(",") for s in a.seeds.split(",")}
        for (p, s), f in scenes.items():
            for name, toml in configs:
                jobs.append(((p, s, name), ex.submit(track, a.splash, f.result(), name, toml, a.reuse)))
        rows = [dict(preset=p, seed=s, config=n, frames=a.frames, **f.result())
                for (p, s, n), f in jobs]
    if a.csv:
        tmp = a.csv.with_suffix(".tmp")
        with open(tmp, "w", newline="") as fh:
            wr = csv.DictWriter(fh, fieldnames=list(rows[0]))
            wr.writeheader()
            wr.writerows(rows)
        os.replace(tmp, a.csv)
    print("| preset | seed | config | blocks | truth [95 %] | tracked [95 %] | bias | truth inside | "
          "purity | vz error (window) | detected (rise / fall) | sampled | ratio detected / "
          "sampled | track s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['preset']} | {r['seed']} | {r['config']} | {r['blocks']} | "
              f"{r['gamma_truth']:.3f} [{r['truth_lo']:.3f}, {r['truth_hi']:.3f}] | "
              f"{r['gamma_tracked']:.3f} [{r['tracked_lo']:.3f}, {r['tracked_hi']:.3f}] | "
              f"{100 * r['bias']:+.1f} % | {'yes' if r['truth_inside'] else 'no'} | "
              f"{100 * r['purity']:.2f} % | {100 * r['vz_error']:.2f} % "
              f"({100 * r['vz_error_window']:.2f} %) | {100 * r['detected']:.1f} % "
              f"({100 * r['detected_rising']:.1f} / {100 * r['detected_falling']:.1f}) | "
              f"{100 * r['sampled']:.1f} % | {r['ratio_detected']:.3f} / "
              f"{r['ratio_sampled']:.3f} | {r['track_wall_s']:.0f} |")


if __name__ == "__main__":
    main()
