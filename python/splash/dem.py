"""The bundled DEM from Python: ``splash.dem.run`` (`splash dem run` in-process) and
``splash.dem.read_case`` (a case folder's summary, profiles, balance and samples)."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from . import _core


@dataclass
class DemCase:
    """A finished (or checkpointed) `splash dem run` folder (docs/formats/dem.md), code units.

    ``summary``: summary.json (None until the run finished); ``config``: the resolved
    config.toml as a dict; ``energy_balance``: /observables/energy_balance (one row per height
    bin, every balance term with its ``_se``); ``energy_balance_plot_units``: the same in the
    paper's plot units; ``profiles``: the time-averaged profiles of /profiles as DataFrames by
    grid (``bins``: z, density, velocity_x; ``fluid_cells``; ``fluid_nodes``; ``planes``: the
    method-of-planes stresses); ``series``: the observables Q, M, M_moving, ... against time;
    ``samples``: the grains around the gamma window (samples.h5, with ``attrs["calibration"]``,
    so that ``splash.gamma(case.samples)`` works), or None.
    """

    path: str
    summary: dict | None
    config: dict
    energy_balance: pd.DataFrame | None
    energy_balance_plot_units: pd.DataFrame | None
    profiles: dict
    series: pd.DataFrame | None
    samples: pd.DataFrame | None
    report: str = field(default="", repr=False)


_PROFILE_GRIDS = {
    "bins": ["z", "density", "velocity_x"],
    "fluid_cells": ["fluid_cell_z", "solid_fraction"],
    "fluid_nodes": ["fluid_node_z", "fluid_u"],
    "planes": ["plane_z", "P_zx", "P_zz", "P_zx_contact", "P_zx_kinetic",
               "external_force_above_x", "tau_f_planes"],
}


def _table_or_none(path: str, group: str) -> pd.DataFrame | None:
    try:
        return _core.read_table(path, group)
    except ValueError:
        return None


def read_case(path: str | os.PathLike) -> DemCase:
    """Reads a `splash dem run` case folder."""
    folder = os.fspath(path)
    h5 = os.path.join(folder, "dem.h5")
    if not os.path.exists(h5):
        raise _core.DataError(f"{folder}: no dem.h5 (not a `splash dem run` folder, or the run "
                              f"has not written one yet)", 1)
    summary_path = os.path.join(folder, "summary.json")
    summary = _core.read_json(summary_path) if os.path.exists(summary_path) else None
    config_path = os.path.join(folder, "config.toml")
    config = _core.read_toml(config_path) if os.path.exists(config_path) else {}
    profiles = {}
    try:
        columns, _ = _core._splash.read_group(h5, "profiles")
    except ValueError:
        columns = {}
    for grid, names in _PROFILE_GRIDS.items():
        have = [n for n in names if n in columns]
        if have:
            df = pd.DataFrame({n: columns[n][0] for n in have})
            df.attrs["units"] = {n: columns[n][1] for n in have}
            profiles[grid] = df
    series = None
    try:
        obs, names = _core._splash.read_group(h5, "observables")
    except ValueError:
        names = []
    parts = {}
    units = {}
    for name in names:
        try:
            cols, _ = _core._splash.read_group(h5, f"observables/{name}")
        except ValueError:
            continue
        if "time" in cols and "value" in cols:
            parts[name] = pd.Series(cols["value"][0], index=cols["time"][0])
            units[name] = cols["value"][1]
    if parts:
        series = pd.DataFrame(parts)
        series.index.name = "time"
        series.attrs["units"] = units
    samples = None
    samples_h5 = os.path.join(folder, "samples.h5")
    if os.path.exists(samples_h5):
        samples = _core.read_table(samples_h5, "samples")
        samples.attrs["calibration"] = dict(_core._splash.read_samples_calibration(samples_h5))
    return DemCase(path=folder, summary=summary, config=config,
                   energy_balance=_table_or_none(h5, "observables/energy_balance"),
                   energy_balance_plot_units=_table_or_none(
                       h5, "observables/energy_balance_plot_units"),
                   profiles=profiles, series=series, samples=samples)


def run(config: str | os.PathLike | None = None, output_dir: str | os.PathLike | None = None, *,
        max_steps: int | None = None, progress: Any = None, **overrides: Any) -> DemCase:
    """`splash dem run`: one DEM case to a steady-state average, then :func:`read_case`.

    config: a TOML case file (data_samples/dem/*.toml), or None for the defaults.
    output_dir: the case folder (required: a DEM run is worth keeping; it can be resumed).
    max_steps: stop with a checkpoint after this many steps (`--max-steps`).
    overrides: `dem run`'s config keys (``splash.config_keys("dem")``), e.g. ``theta_ratio=2,
        length_x=100, seed=3, averaging_time=500``, applied after the file.
    """
    if output_dir is None:
        raise TypeError("splash.dem.run: output_dir is required (the case folder)")
    args = ["dem", "run", "--output-dir", os.fspath(output_dir)]
    if config is not None:
        args += ["--config", os.fspath(config)]
    if max_steps is not None:
        args += ["--max-steps", str(int(max_steps))]
    kw = _core.resolve_keywords("dem", "splash.dem.run", overrides)
    report = _core.run(args, keywords=_core.to_toml(kw), progress=progress)
    case = read_case(output_dir)
    case.report = report
    return case


def resume(output_dir: str | os.PathLike, *, max_steps: int | None = None,
           threads: int | None = None, progress: Any = None) -> DemCase:
    """`splash dem run --resume`: continues a checkpointed case with its own options (only
    ``max_steps`` and ``threads`` may change; the results do not depend on the thread count)."""
    args = ["dem", "run", "--resume", os.fspath(output_dir)]
    if max_steps is not None:
        args += ["--max-steps", str(int(max_steps))]
    if threads is not None:
        args += ["--threads", str(int(threads))]
    report = _core.run(args, progress=progress)
    case = read_case(output_dir)
    case.report = report
    return case


@dataclass
class SweepResult:
    """A `splash dem sweep` folder: ``cases`` (sweep_summary.csv: one row per finished case, with
    its name and folder, Q, M, P^coll, gamma with 95 % intervals, steadiness and closure flags),
    ``path`` (the sweep folder) and ``report``. ``case(name)`` reads one case folder
    (:func:`read_case`)."""

    cases: pd.DataFrame
    path: str
    report: str = field(default="", repr=False)

    def case(self, name: str) -> DemCase:
        return read_case(os.path.join(self.path, name))


def read_sweep(path: str | os.PathLike) -> SweepResult:
    """Reads a `splash dem sweep` folder's sweep_summary.csv (values as written: the shortest
    representation that round-trips)."""
    folder = os.fspath(path)
    csv = os.path.join(folder, "sweep_summary.csv")
    if not os.path.exists(csv):
        raise _core.DataError(f"{folder}: no sweep_summary.csv (not a finished `splash dem "
                              f"sweep` folder)", 1)
    return SweepResult(cases=pd.read_csv(csv, comment="#"), path=folder)


def sweep(sweep_file: str | os.PathLike, output_dir: str | os.PathLike | None = None, *,
          jobs: int | None = None, max_steps: int | None = None, resamples: int | None = None,
          progress: Any = None) -> SweepResult:
    """`splash dem sweep`: every case of a sweep file (format: sim/sweep.h; examples in
    data_samples/dem/sweep_*.toml), ``jobs`` at once (one thread each), finished cases skipped and
    started ones resumed, then :func:`read_sweep`. output_dir: None for the file's output_dir
    (relative to the working directory), else sweep_<file stem>."""
    args = ["dem", "sweep", os.fspath(sweep_file)]
    if output_dir is not None:
        args += ["--output-dir", os.fspath(output_dir)]
    if jobs is not None:
        args += ["--jobs", str(int(jobs))]
    if max_steps is not None:
        args += ["--max-steps", str(int(max_steps))]
    if resamples is not None:
        args += ["--resamples", str(int(resamples))]
    report = _core.run(args, progress=progress)
    folder = os.fspath(output_dir) if output_dir is not None else None
    if folder is None:
        import re
        m = re.search(r"wrote (.*)/sweep_summary\.csv", report)
        folder = m.group(1) if m else ""
    result = read_sweep(folder)
    result.report = report
    return result


__all__ = ["DemCase", "SweepResult", "read_case", "read_sweep", "resume", "run", "sweep"]
