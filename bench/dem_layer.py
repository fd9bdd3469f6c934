#!/usr/bin/python3
"""Transport-layer shape of `splash dem run` outputs (issue 6 science check: saltation shows a
dilute layer tens of d thick, bedload a thin dense one).

For each DIR/dem.h5: bed surface z0 (from /summary), the mass-weighted mean height above the bed
of the grains more than 1 d above it, the height below which 90 % of that mass lies, the
e-folding height of the density between z0 + 2 d and z0 + 40 d (least-squares fit of ln rho),
and the mean solid fraction between z0 and z0 + 1 d. Prints one Markdown row per run.
Usage: /usr/bin/python3 bench/dem_layer.py DIR [DIR ...]   (needs python3-h5py, python3-numpy)
"""
import sys

import h5py
import numpy as np

print("| run | z0 (d) | mean height above z0+1d (d) | 90 % height (d) | e-folding height (d) | phi in [z0, z0+1d] |")
print("|---|---|---|---|---|---|")
for d in sys.argv[1:]:
    with h5py.File(f"{d}/dem.h5", "r") as f:
        z0 = float(f["summary"].attrs["bed_surface_z0"])
        z = f["profiles/z"][:] - z0
        rho = f["profiles/density"][:]
        zc = f["profiles/fluid_cell_z"][:] - z0
        phi = f["profiles/solid_fraction"][:]
    sel = (z > 1) & np.isfinite(rho)
    m = rho[sel]
    mean_h = float((m * z[sel]).sum() / m.sum()) if m.sum() > 0 else float("nan")
    if m.sum() > 0:
        c = np.cumsum(m) / m.sum()
        h90 = float(z[sel][np.searchsorted(c, 0.9)])
    else:
        h90 = float("nan")
    fit = (z > 2) & (z < 40) & (rho > 0)
    if fit.sum() >= 5:
        slope = np.polyfit(z[fit], np.log(rho[fit]), 1)[0]
        efold = -1.0 / slope if slope < 0 else float("inf")
    else:
        efold = float("nan")
    surf = (zc >= 0) & (zc <= 1)
    print(f"| {d} | {z0:.2f} | {mean_h:.2f} | {h90:.1f} | {efold:.2f} | {phi[surf].mean():.3f} |")
