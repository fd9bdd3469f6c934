"""gamma(13d +- 5d) with its intervals: ``splash.gamma``, `splash gamma` run in-process."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import pandas as pd

from . import _core


@dataclass
class GammaRun:
    """One run's estimate (one input, or ``pooled``), as gamma.json holds it.

    ``gamma`` in ``unit`` (m^2/s^3 for SI samples, U^3/d for the DEM's), ``gamma_dimensionless``
    (gamma / (g~ sqrt((s-1) g d))), ``intervals``: name -> (lo, hi) for every interval the
    command computed (``interval_default`` names the one it reports first; None where not
    computed), ``se``: the standard errors by name, ``counts``: samples, tracks, blocks, ...,
    ``profiles``: the vertical profiles (bin centre z/d, gamma, T_zz, ... with _lo/_hi bounds) or
    None, ``data``: the whole gamma.json entry.
    """

    label: str
    gamma: float
    gamma_dimensionless: float
    unit: str
    intervals: dict
    interval_default: str
    se: dict
    counts: dict
    profiles: pd.DataFrame | None
    data: dict = field(repr=False)

    @property
    def interval(self) -> tuple[float, float]:
        """The default interval (``interval_default``), (lo, hi)."""
        return self.intervals[self.interval_default]

    def to_dict(self) -> dict:
        """The gamma.json entry of this run."""
        return dict(self.data)


@dataclass
class GammaResult:
    """What `splash gamma` wrote: one :class:`GammaRun` per input (and ``pooled`` for several).

    The attributes of the first run (``gamma``, ``interval``, ``intervals``, ``se``,
    ``profiles``, ...) are also this object's, for the common one-input call.
    """

    runs: dict
    report: str
    provenance: dict
    output_dir: str | None = None

    def __getattr__(self, name: str) -> Any:
        runs = self.__dict__.get("runs")
        if not runs:
            raise AttributeError(name)
        return getattr(next(iter(runs.values())), name)

    def to_dict(self) -> dict:
        """gamma.json as a dict."""
        return {"provenance": self.provenance,
                "runs": [r.to_dict() for r in self.runs.values()]}


def read_gamma(path: str | os.PathLike) -> GammaResult:
    """Reads the gamma.json and gamma.h5 of an earlier `splash gamma` run (its folder)."""
    folder = os.fspath(path)
    doc = _core.read_json(os.path.join(folder, "gamma.json"))
    h5 = os.path.join(folder, "gamma.h5")
    runs = {}
    for r in doc["runs"]:
        intervals = {k: (None if v is None else (v["lo"], v["hi"]))
                     for k, v in r.get("intervals", {}).items()}
        try:
            profiles = _core.read_table(h5, f"runs/{r['label']}/profiles")
        except ValueError:
            profiles = None
        runs[r["label"]] = GammaRun(label=r["label"], gamma=r["gamma"],
                                    gamma_dimensionless=r.get("gamma_dimensionless"),
                                    unit=r.get("unit", ""), intervals=intervals,
                                    interval_default=r.get("interval_default", ""),
                                    se=r.get("se", {}), counts=r.get("counts", {}),
                                    profiles=profiles, data=r)
    return GammaResult(runs=runs, report="", provenance=doc.get("provenance", {}),
                       output_dir=folder)


def _samples_path(s: Any, calibration: dict | None, scratch: str, i: int) -> str:
    """A samples input as a path: a path as it is, a DataFrame (or a TrackResult's samples)
    written to a samples .h5 in the scratch folder (a copy)."""
    if _core.is_path(s):
        return os.fspath(s)
    if hasattr(s, "samples") and isinstance(getattr(s, "samples"), pd.DataFrame):
        s = s.samples
    if isinstance(s, pd.DataFrame):
        cal = calibration if calibration is not None else s.attrs.get("calibration")
        if cal is None:
            raise ValueError("splash.gamma: a samples DataFrame needs its calibration (the "
                             "calibration= argument, or attrs['calibration'] as splash.track and "
                             "splash.read_track set it): d, rho_p, rho_f, g, frame_rate, "
                             "unit_system")
        if _core.is_path(cal):
            cal = dict(_core._splash.read_samples_calibration(os.fspath(cal)))
        label = s.attrs.get("label", f"samples{i + 1}" if i else "samples")
        path = os.path.join(scratch, f"{label}.h5")
        _core._splash.write_samples(path, _core.numeric_columns(s, "splash.gamma"), dict(cal),
                                    dict(s.attrs.get("units", {})))
        return path
    raise TypeError(f"splash.gamma: samples must be a path, a DataFrame or a TrackResult, "
                    f"got {type(s).__name__}")


def gamma(samples: Any, calibration: Any = None, *, window: tuple | None = None,
          weights: str | None = None, output_dir: str | os.PathLike | None = None,
          config: str | os.PathLike | None = None, progress: Any = None,
          **options: Any) -> GammaResult:
    """`splash gamma`: gamma(13d +- 5d) with cluster-bootstrap intervals and profiles.

    samples: a samples file (.h5 or .csv, docs/formats/samples.md), a DataFrame of samples (with
        ``attrs["calibration"]`` or ``calibration=``), a TrackResult, or a list of them (each is
        estimated, and pooled). A DataFrame is written to a temporary samples file (a copy).
    calibration: for DataFrames without one: a dict (unit_system, d, rho_p, rho_f, g,
        frame_rate) or a samples file whose calibration to use.
    window: (lo, hi) in grain diameters (gamma.window; None: the config's, else (8, 18));
    weights: "number" or "mass" (gamma.weights; None: the config's, else "number").
    options: `splash gamma`'s config keys (``splash.config_keys("gamma")``), e.g.
        ``resamples=9999, seed=1, block_length=0, bca=True, noise_correction=False``.
    """
    many = isinstance(samples, (list, tuple))
    inputs = list(samples) if many else [samples]
    kw = {}
    if window is not None:
        if len(window) != 2:
            raise ValueError(f"splash.gamma: window must be (lo, hi) in grain diameters, "
                             f"got {window!r}")
        kw["gamma.window"] = f"{float(window[0])!r}:{float(window[1])!r}"
    if weights is not None:
        kw["gamma.weights"] = weights
    kw.update(_core.resolve_keywords("gamma", "splash.gamma", options))
    with _core.OutputFolder(output_dir, "splash-gamma-") as out, \
            _core.tempfile.TemporaryDirectory(prefix="splash-samples-") as scratch:
        paths = [_samples_path(s, calibration, scratch, i) for i, s in enumerate(inputs)]
        args = ["gamma", *paths, "-o", out.path]
        if config is not None:
            args += ["--config", os.fspath(config)]
        report = _core.run(args, keywords=_core.to_toml(kw), progress=progress)
        result = read_gamma(out.path)
        result.report = report
        if not out.keep:
            result.output_dir = None
        return result
