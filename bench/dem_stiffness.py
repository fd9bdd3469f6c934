#!/usr/bin/python3
"""Stiffness sensitivity of `splash dem run` (model.md A1, issue 6): one Markdown row per run
directory with the k_n multiplier, dt, Q, M_moving (grains above the bed surface faster than
0.05 U, time-averaged over the averaging window from the observables series, 10-block standard
error), P^coll, gamma(13d +- 5d), the steady-state verdict and the closures.

Usage: /usr/bin/python3 bench/dem_stiffness.py DIR [DIR ...]   (needs python3-h5py, python3-numpy)
"""
import json
import sys
import tomllib

import h5py
import numpy as np


def block_mean(v, blocks=10):
    v = np.asarray(v, float)
    n = len(v) // blocks * blocks
    if n < blocks:
        return float("nan"), float("nan")
    b = v[len(v) - n:].reshape(blocks, -1).mean(axis=1)
    return float(b.mean()), float(b.std(ddof=1) / np.sqrt(blocks))


print("| k_n x | dt (d/U) | Q (rho_p d U) | M_moving (rho_p d) | P^coll z >= -4 d | "
      "gamma(13d) / (g~ U) | steady (Q, M trend) | E1 / E2 beyond 3 se |")
print("|---|---|---|---|---|---|---|---|")
for d in sys.argv[1:]:
    s = json.load(open(f"{d}/summary.json"))
    cfg = tomllib.loads(s["provenance"]["config_toml"])
    k = cfg["contact"]["stiffness_multiplier"]
    dt = cfg["time"]["dt"]
    avg = cfg["time"]["averaging_time"]
    with h5py.File(f"{d}/dem.h5", "r") as f:
        t = f["observables/M_moving/time"][:]
        m = f["observables/M_moving/value"][:]
    sel = t >= t[-1] - avg
    mm, mse = block_mean(m[sel])
    eb, st = s["energy_balance"], s["steady_state"]
    g_over = eb["gamma_13d_mass_weighted"] * s["s"]  # gamma / (g~ U), g~ = 1/s in code units
    g_se = eb["gamma_13d_mass_weighted_se"] * s["s"]
    print(f"| {k:g} | {dt:.4g} | {s['Q']['value']:.4g} +- {s['Q']['se']:.2g} "
          f"| {mm:.4g} +- {mse:.2g} | {eb['P_coll_above_minus_4d']:.3f} +- "
          f"{eb['P_coll_above_minus_4d_se']:.3f} | {g_over:.3f} +- {g_se:.3f} "
          f"| {st['steady']} ({st['Q_trend_relative_change']:+.0%}, {st['M_trend_relative_change']:+.0%}) "
          f"| {eb['E1_residual_beyond_3se']:.1%} / {eb['E2_residual_beyond_3se']:.1%} |")
