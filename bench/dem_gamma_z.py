#!/usr/bin/python3
"""gamma(z) near the bed (model.md 7.1 item 11: the paper has gamma(z) > 0 near the bed in
saltation) from finished `splash dem run` folders: one Markdown row per run with the mean of the
gamma(z) profile (observables/energy_balance_plot_units, g~ U) over height bands above the bed
surface, with the bins' block standard errors combined as if independent (a rough error).

Usage: /usr/bin/python3 bench/dem_gamma_z.py DIR [DIR ...]   (needs python3-h5py, python3-numpy)
"""
import sys

import h5py
import numpy as np

BANDS = [(0, 1), (1, 2), (2, 4), (4, 8), (8, 18)]
print("| run | " + " | ".join(f"gamma(z) {a}-{b} d (g~ U)" for a, b in BANDS) + " |")
print("|---|" + "---|" * len(BANDS))
for d in sys.argv[1:]:
    with h5py.File(f"{d}/dem.h5", "r") as f:
        g = f["observables/energy_balance_plot_units"]
        z, gz, se = g["z_above_bed"][:], g["gamma_z"][:], g["gamma_z_se"][:]
    cells = []
    for a, b in BANDS:
        sel = (z >= a) & (z < b) & np.isfinite(gz) & np.isfinite(se)
        n = int(sel.sum())
        if n == 0:
            cells.append("n/a")
            continue
        cells.append(f"{gz[sel].mean():+.3f} +- {np.sqrt((se[sel] ** 2).sum()) / n:.3f}")
    print(f"| {d} | " + " | ".join(cells) + " |")
