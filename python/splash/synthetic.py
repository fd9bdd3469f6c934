"""Synthetic recordings with exact truth: ``splash.synth`` (`splash synth` in-process)."""

from __future__ import annotations

import glob
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from . import _core


@dataclass
class SynthResult:
    """A `splash synth` recording: ``frames`` (N, H, W) as written (uint8 or uint16, the files'
    values), ``truth`` (one row per grain and frame: particle, frame, x, z, vx, vz in SI, x_px,
    y_px, in_sheet, snr, ...), ``calibration`` (calibration.toml's [calibration] as a dict: pass
    it to ``splash.track``), ``truth_samples`` (samples_truth.h5: the true velocities of the
    visible grains, a ``splash.gamma`` input), ``truth_gamma`` (gamma(13d +- 5d) of the truth,
    m^2/s^3), ``report``, ``output_dir`` (None when temporary)."""

    frames: np.ndarray
    truth: pd.DataFrame
    calibration: dict
    truth_samples: pd.DataFrame | None
    truth_gamma: float | None
    report: str = field(default="", repr=False)
    output_dir: str | None = None


def read_synth(path: str | os.PathLike) -> SynthResult:
    """Reads a `splash synth` folder (frames/, truth.h5, calibration.toml, samples_truth.h5)."""
    folder = os.fspath(path)
    files = sorted(glob.glob(os.path.join(folder, "frames", "frame_*")))
    if not files:
        raise _core.DataError(f"{folder}: no frames/frame_* (not a `splash synth` folder)", 1)
    frames = np.stack([_core._splash.read_image(f) for f in files])
    truth_h5 = os.path.join(folder, "truth.h5")
    truth = _core.read_table(truth_h5, "truth")
    cal = _core.read_toml(os.path.join(folder, "calibration.toml")).get("calibration", {})
    samples = None
    samples_h5 = os.path.join(folder, "samples_truth.h5")
    if os.path.exists(samples_h5):
        samples = _core.read_table(samples_h5, "samples")
        samples.attrs["calibration"] = dict(_core._splash.read_samples_calibration(samples_h5))
    truth_gamma = None
    cols, _ = _core._splash.read_group(truth_h5, "")
    if "truth_gamma" in cols and len(cols["truth_gamma"][0]) == 1:
        truth_gamma = float(cols["truth_gamma"][0][0])
    return SynthResult(frames=frames, truth=truth, calibration=cal, truth_samples=samples,
                       truth_gamma=truth_gamma, output_dir=folder)


def synth(config: str | os.PathLike | None = None, *,
          output_dir: str | os.PathLike | None = None, progress: Any = None,
          **options: Any) -> SynthResult:
    """`splash synth`: a synthetic wind-tunnel PTV recording with exact truth.

    config: a scene TOML (data_samples/synth_*.toml), or None for the defaults.
    output_dir: where frames/, truth.h5 and calibration.toml go (kept); None: temporary, read
        into memory and removed.
    options: `splash synth`'s config keys (``splash.config_keys("synth")``), e.g. ``frames=200,
        seed=3, u_star=0.4, grains_in_flight=40, grain_image="disc"``.
    """
    with _core.OutputFolder(output_dir, "splash-synth-") as out:
        args = ["synth", "-o", out.path]
        if config is not None:
            args += ["--config", os.fspath(config)]
        kw = _core.resolve_keywords("synth", "splash.synth", options)
        report = _core.run(args, keywords=_core.to_toml(kw), progress=progress)
        result = read_synth(out.path)
        result.report = report
        if not out.keep:
            result.output_dir = None
        return result
