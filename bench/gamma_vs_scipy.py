#!/usr/bin/env python3
"""Peer timing: scipy.stats.bootstrap (BCa, B = 9999) on the ratio statistic of a samples CSV.

Usage: gamma_vs_scipy.py SAMPLES.csv   (needs Debian's python3-scipy; run with /usr/bin/python3)
Prints the wall time in seconds and the BCa interval of gamma, as the same window and statistic
as `splash gamma` (number-weighted, 8 < z/d < 18). scipy resamples single samples (iid) and its
BCa jackknife leaves out one sample at a time: O(n^2).
"""
import sys
import time

import numpy as np
from scipy import stats


def main(path):
    cal = {}
    with open(path) as f:
        for line in f:
            if line.startswith("# calibration:"):
                for kv in line.split(":", 1)[1].strip().split(","):
                    k, v = kv.split("=")
                    cal[k] = v
    with open(path) as f:
        rows = [line.strip().split(",") for line in f if line.strip() and not line.startswith("#")]
    header, body = rows[0], np.array(rows[1:], dtype=float)
    data = {name: body[:, k] for k, name in enumerate(header)}
    d = float(cal["d"])
    s = float(cal["rho_p"]) / float(cal["rho_f"])
    g_red = (s - 1) * float(cal["g"]) / s
    zd = data["z"] / d
    vz = data["vz"][(zd > 8) & (zd < 18)]

    def gamma(v, axis=-1):
        return -g_red / 2 * np.sum(v**3, axis=axis) / np.sum(v**2, axis=axis)

    t0 = time.perf_counter()
    res = stats.bootstrap((vz,), gamma, n_resamples=9999, method="BCa", vectorized=True,
                          random_state=1)
    t1 = time.perf_counter()
    print(f"scipy_bca_seconds={t1 - t0:.3f} n={vz.size} gamma={gamma(vz):.6g} "
          f"ci=[{res.confidence_interval.low:.6g}, {res.confidence_interval.high:.6g}]")


if __name__ == "__main__":
    main(sys.argv[1])
