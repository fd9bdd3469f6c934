#!/usr/bin/env python3
"""splash's Python module against trackpy, in one process, on the same frames; and the Python
layer's overhead against the `splash` command on the same work (issue 30).

Usage (one core, as the bench notes report it):
    OMP_NUM_THREADS=1 PYTHONPATH=build/python:/path/to/trackpy/parent \
        taskset -c 0 /usr/bin/python3 bench/python_vs_trackpy.py [--repeats 5] [--json out.json]

trackpy is not a Debian package and PyPI cannot be reached here: put a trackpy checkout's parent
folder on PYTHONPATH (the bench note says which version was used). Without trackpy the
comparison is skipped and only the overhead is measured.

Measured, each `repeats` times, alternating, the median reported:
  * trackpy: tp.locate on each of the 20 bulk_water frames (channel 1, diameter 11, minmass 20,
    invert; its walkthrough settings) and tp.link(search_range 5, memory 3);
  * splash: splash.batch (detection; it also links, in the same pass) + splash.link on its
    features (data_samples/track_bulk_water.toml: trackpy's settings in splash's terms), and
    splash.track (detection and linking, one call), on the frames as numpy arrays;
  * overhead: `splash track` as a command (subprocess, wall time) against splash.track on the
    same path and options, on bulk_water and on a 300-frame calibrated fine-preset recording.
"""

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

import splash

ROOT = Path(__file__).resolve().parents[1]
BW = ROOT.parent / "shared" / "data" / "real" / "trackpy_bulk_water"
CONFIG = ROOT / "data_samples" / "track_bulk_water.toml"
SPLASH = os.environ.get("SPLASH_BIN", str(ROOT / "build" / "bin" / "splash"))


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return time.perf_counter() - t, out


def median(xs):
    return statistics.median(xs)


def parse_args():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--json", default="")
    ap.add_argument("--config", default=str(CONFIG),
                    help="splash's settings for bulk_water (default data_samples/track_bulk_water.toml)")
    ap.add_argument("--no-overhead", action="store_true", help="skip the command-overhead part")
    return ap.parse_args()


def import_trackpy():
    """trackpy and its version, or (None, None) where it cannot be imported."""
    try:
        import trackpy as tp
        tp.quiet()
        tp_version = getattr(tp, "__version__", "?")
    except ImportError:
        tp = None
        tp_version = None
    return tp, tp_version


def time_comparison(tp, rgba, green, config, repeats):
    """trackpy's locate and link (where tp is not None) and splash's batch, link and track on
    the same frames, each `repeats` times, alternating: the times of each (lists) and the
    feature and trajectory counts."""
    t_tp_locate, t_tp_link, t_sp_batch, t_sp_link, t_sp_track = [], [], [], [], []
    counts = {}
    # One warm-up of each, untimed.
    if tp is not None:
        tp.link(tp.batch(green[:2], 11, minmass=20, invert=True), 5, memory=3)
    splash.track(rgba[:2], config=config, threads=1)
    for _ in range(repeats):
        if tp is not None:
            dt, feats = timed(lambda: [tp.locate(g, 11, minmass=20, invert=True) for g in green])
            t_tp_locate.append(dt)
            import pandas as pd
            f_all = pd.concat([f.assign(frame=i) for i, f in enumerate(feats)],
                              ignore_index=True)
            dt, traj = timed(lambda: tp.link(f_all, 5, memory=3))
            t_tp_link.append(dt)
            counts["trackpy_features"] = len(f_all)
            counts["trackpy_trajectories"] = int(traj["particle"].nunique())
        dt, det = timed(lambda: splash.batch(rgba, config=config, threads=1))
        t_sp_batch.append(dt)
        dt, linked = timed(lambda: splash.link(det, motion="nearest", search_radius_px=5.0,
                                               max_gap=3, threads=1))
        t_sp_link.append(dt)
        dt, tr = timed(lambda: splash.track(rgba, config=config, threads=1))
        t_sp_track.append(dt)
        counts["splash_detections"] = len(det)
        counts["splash_trajectories"] = int(linked["particle"].nunique())
    times = {"trackpy_locate": t_tp_locate, "trackpy_link": t_tp_link,
             "splash_batch": t_sp_batch, "splash_link": t_sp_link, "splash_track": t_sp_track}
    return times, counts


def add_speed_results(res, times, counts, n, with_trackpy):
    """The medians into res, and with trackpy the per-frame times and trackpy / splash ratios."""
    res["counts"] = counts
    res["seconds"] = {
        "trackpy_locate": median(times["trackpy_locate"]) if times["trackpy_locate"] else None,
        "trackpy_link": median(times["trackpy_link"]) if times["trackpy_link"] else None,
        "splash_batch": median(times["splash_batch"]),
        "splash_link": median(times["splash_link"]),
        "splash_track": median(times["splash_track"]),
    }
    s = res["seconds"]
    if with_trackpy:
        tp_total = s["trackpy_locate"] + s["trackpy_link"]
        res["per_frame_ms"] = {"trackpy_locate_link": 1e3 * tp_total / n,
                               "splash_batch_link": 1e3 * (s["splash_batch"] + s["splash_link"]) / n,
                               "splash_track": 1e3 * s["splash_track"] / n}
        res["ratio_trackpy_over_splash"] = {
            "locate_link_vs_batch_link": tp_total / (s["splash_batch"] + s["splash_link"]),
            "locate_link_vs_track": tp_total / s["splash_track"],
            "locate_vs_batch": s["trackpy_locate"] / s["splash_batch"],
            "link_vs_link": s["trackpy_link"] / s["splash_link"],
        }


def time_overhead_case(scratch, cli_args, kw, path, cal, repeats):
    """`splash track` as a command against splash.track on the same path and on the frames as
    arrays, one case, each `repeats` times: the medians and the Python layer's overhead."""
    t_cli, t_cli_work, t_py, t_py_work, t_py_arr = [], [], [], [], []
    arrays = np.stack([splash.imread(f) for f in sorted(Path(path).glob("*.png"))])
    for i in range(repeats):
        out = scratch / f"cli{i}"
        dt, _ = timed(lambda: subprocess.run(
            [SPLASH, "-q", "track", *map(str, cli_args), "--threads", "1", "-o", out],
            check=True, capture_output=True))
        t_cli.append(dt)
        # The command's own time for the work (RunTracking, from its summary.json):
        # the wall time less the process start and library loading.
        t_cli_work.append(json.loads((out / "summary.json").read_text())
                          ["seconds"]["total"])
        shutil.rmtree(out)
        dt, r = timed(lambda: splash.track(path, calibration=cal, threads=1, **kw))
        t_py.append(dt)
        t_py_work.append(r.summary["seconds"]["total"])
        dt, _ = timed(lambda: splash.track(arrays, calibration=cal, threads=1, **kw))
        t_py_arr.append(dt)
    c, cw, p, pw, a = (median(t_cli), median(t_cli_work), median(t_py), median(t_py_work),
                       median(t_py_arr))
    # The Python layer's overhead: what splash.track costs beyond the same work done by
    # the command (keyword arguments, the temporary folder, reading the tables back into
    # DataFrames), against the command's work and against its whole wall time.
    return {
        "command_wall_s": c, "command_work_s": cw, "python_path_s": p,
        "python_path_work_s": pw, "python_arrays_s": a,
        "python_layer_s": p - pw,
        "overhead_vs_command_work": p / cw - 1,
        "overhead_vs_command_wall": p / c - 1,
        "arrays_vs_command_work": a / cw - 1}


def add_overhead_results(res, repeats):
    """The Python layer against the command, same path, same options, one thread: on bulk_water
    and on a 300-frame calibrated fine-preset recording made here, in a scratch folder."""
    scratch = Path(tempfile.mkdtemp(prefix="splash-bench-"))
    try:
        rec = scratch / "fine"
        subprocess.run([SPLASH, "-q", "synth", "--config", ROOT / "data_samples" / "synth_fine.toml",
                        "--frames", "300", "--seed", "5", "-o", rec], check=True,
                       capture_output=True)
        cases = {
            "bulk_water (20 frames, pixel mode)": ([BW / "frames", "--config", CONFIG], {
                "config": CONFIG}, BW / "frames", None),
            "fine preset (300 frames, calibrated)": (
                [rec / "frames", "--calib", rec / "calibration.toml"], {},
                rec / "frames", rec / "calibration.toml"),
        }
        res["overhead"] = {}
        for name, (cli_args, kw, path, cal) in cases.items():
            res["overhead"][name] = time_overhead_case(scratch, cli_args, kw, path, cal, repeats)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)


def main():
    args = parse_args()
    config = Path(args.config)

    files = sorted((BW / "frames").glob("*.png"))
    rgba = np.stack([splash.imread(f) for f in files])
    green = [np.ascontiguousarray(f[:, :, 1]) for f in rgba]
    n = len(files)
    tp, tp_version = import_trackpy()

    res = {"frames": n, "repeats": args.repeats, "trackpy": tp_version, "config": str(config),
           "splash": splash.__version__, "git": splash.git_revision,
           "threads": os.environ.get("OMP_NUM_THREADS", "all")}
    times, counts = time_comparison(tp, rgba, green, config, args.repeats)
    add_speed_results(res, times, counts, n, tp is not None)

    if args.no_overhead:
        print(json.dumps(res, indent=2))
        if args.json:
            Path(args.json).write_text(json.dumps(res, indent=2) + "\n")
        return 0
    add_overhead_results(res, args.repeats)

    text = json.dumps(res, indent=2)
    print(text)
    if args.json:
        Path(args.json).write_text(text + "\n")


if __name__ == "__main__":
    sys.exit(main())
