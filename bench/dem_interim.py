#!/usr/bin/python3
"""Interim figures of a long `splash dem run` from the dem.h5 it writes at every checkpoint:
mean Q and M_moving over the averaging window so far (10-block standard errors, and the means of
its two halves as a trend check), and the gamma(z) profile averaged over height bands above the
bed surface (the median of the bed_height series over the window), in g~ U.

Usage: /usr/bin/python3 bench/dem_interim.py DEM_H5 SPINUP_END S   (needs python3-h5py, numpy)
  SPINUP_END: the time (d/U) the averaging started at (settling + spin-up); S: density ratio.
"""
import sys

import h5py
import numpy as np

path, t_on, s = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
with h5py.File(path, "r") as f:
    o = f["observables"]
    for k in ["Q", "M_moving"]:
        t, v = o[k]["time"][:], o[k]["value"][:]
        sel = t > t_on
        tt, vv = t[sel], v[sel]
        if len(vv) < 20:
            sys.exit(f"{path}: only {len(vv)} samples of {k} after t = {t_on}")
        half = tt > 0.5 * (tt[0] + tt[-1])
        blocks = [b.mean() for b in np.array_split(vv, 10)]
        print(f"{k}: {vv.mean():.5g} +- {np.std(blocks, ddof=1) / np.sqrt(10):.2g} over t = "
              f"{tt[0]:.0f}-{tt[-1]:.0f}; halves {vv[~half].mean():.5g} / {vv[half].mean():.5g}")
    bt, bh = o["bed_height"]["time"][:], o["bed_height"]["value"][:]
    z0 = float(np.median(bh[bt > t_on]))
    e = o["energy_balance"]
    z, gz, se = e["z"][:], e["gamma_z"][:], e["gamma_z_se"][:]
g_reduced = 1 / s  # g~ in code units: g~ = (s - 1) g / s with U^2 = (s - 1) g d = 1, d = 1
print(f"bed surface z0 = {z0:.3f} d; gamma(z) / (g~ U) by band (bin errors combined):")
for a, b in [(-2, -1), (-1, -0.5), (-0.5, 0), (0, 1), (1, 2), (2, 4), (4, 8), (8, 18)]:
    sel = (z - z0 >= a) & (z - z0 < b) & np.isfinite(gz) & np.isfinite(se)
    n = int(sel.sum())
    if n:
        m, err = gz[sel].mean() / g_reduced, np.sqrt((se[sel] ** 2).sum()) / n / g_reduced
        print(f"  {a:+5.1f} .. {b:+5.1f} d: {m:+.4f} +- {err:.4f}")
