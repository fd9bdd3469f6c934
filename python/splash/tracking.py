"""Detection, linking and tracking, trackpy-style: ``locate``, ``batch``, ``link``, ``track``.

Each is `splash track` run in-process on the same input, with the same options (keyword
arguments named like its TOML keys: ``splash.config_keys("track")``), and its track.h5 read back.
Pixel mode (px, px/frame, no samples) unless a calibration is given.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from . import _core


@dataclass
class TrackResult:
    """What `splash track` wrote: its tables as DataFrames, its summary, the calibration.

    ``detections``: one row per detection (trackpy's columns frame, x, y, mass, size, ecc, signal,
    raw_mass, ep, then splash's amplitude, sigma_fit, streak_length, streak_angle, fit_rms, weak);
    ``tracks``: one row per track point (particle, frame, x, y, fitted x, y, velocities and
    accelerations in px/frame); ``samples``: the calibrated samples (None in pixel mode), with
    ``attrs["calibration"]`` so that ``splash.gamma(result.samples)`` needs nothing else;
    ``summary``: summary.json as a dict; ``report``: what the command printed;
    ``output_dir``: the folder (None when it was a temporary one, now removed).
    """

    detections: pd.DataFrame
    tracks: pd.DataFrame
    samples: pd.DataFrame | None
    summary: dict
    calibration: dict | None = None
    report: str = ""
    output_dir: str | None = None
    path: str | None = field(default=None, repr=False)

    @property
    def features(self) -> pd.DataFrame:
        """The detections with trackpy's ``particle`` column (the id of the track holding each),
        as ``trackpy.link`` returns them."""
        return _with_particles(self.detections, self.tracks)


def imread(path: str | os.PathLike) -> np.ndarray:
    """One image file as `splash track` reads it: (H, W) grey or (H, W, C) RGB(A), uint8 or
    uint16 as stored (OpenCV's decoder; PNG, TIFF, BMP, JPEG, PGM)."""
    return _core._splash.read_image(os.fspath(path))


def read_track(path: str | os.PathLike) -> TrackResult:
    """Reads the track.h5 of an earlier `splash track` run (the file, or its folder)."""
    p = os.fspath(path)
    h5 = os.path.join(p, "track.h5") if os.path.isdir(p) else p
    folder = os.path.dirname(h5)
    # summary.json, written last, is complete (with the run's total time); track.h5 holds a copy
    # made before the file was closed.
    summary_file = os.path.join(folder, "summary.json")
    if os.path.exists(summary_file):
        summary = _core.read_json(summary_file)
    else:
        summary_json = _core._splash.read_string_attribute(h5, "", "summary_json")
        summary = _core.json.loads(summary_json) if summary_json else {}
    units = _core._splash.read_string_attribute(h5, "", "units")
    samples = None
    calibration = None
    if units == "calibrated":
        samples = _core.read_table(h5, "samples")
        calibration = dict(_core._splash.read_samples_calibration(h5))
        samples.attrs["calibration"] = calibration
    return TrackResult(
        detections=_core.read_table(h5, "detections"),
        tracks=_core.read_table(h5, "tracks"),
        samples=samples,
        summary=summary,
        calibration=calibration,
        output_dir=folder,
        path=h5,
    )


def _calibration_args(calibration: Any, folder: str) -> list[str]:
    if calibration is None:
        return []
    if _core.is_path(calibration):
        return ["--calib", os.fspath(calibration)]
    if isinstance(calibration, dict):
        # A calibration.toml of the given keys (docs/formats/calibration.md), in a scratch folder.
        path = os.path.join(folder, "calibration.toml")
        body = calibration.get("calibration", calibration)
        with open(path, "w", encoding="utf-8") as f:
            f.write("[calibration]\n" + _core.to_toml(body))
        return ["--calib", path]
    raise TypeError(f"calibration must be a path or a dict, got {type(calibration).__name__}")


def track(frames: Any, calibration: Any = None, *, output_dir: str | os.PathLike | None = None,
          config: str | os.PathLike | None = None, progress: Any = None,
          **options: Any) -> TrackResult:
    """`splash track` on ``frames``: images -> detections -> tracks (-> calibrated samples).

    frames: a folder of images, a pattern ``"dir/prefix*"``, a multipage TIFF or a video (a
        path); or images in memory: one 2-D array, a 3-D stack (N, H, W) of grey frames, a 4-D
        stack (N, H, W, C) or a list of 2-D/3-D arrays (colour in RGB order). Arrays whose rows
        are contiguous are read in place, not copied; each frame is converted to float32 when it
        is read, as a decoded file is. Or a DataFrame of detections (frame, x, y, ...: trackpy's
        features or ``TrackResult.detections``): they are linked, not detected
        (`splash track --detections`).
    calibration: None (pixel mode), a calibration.toml path, or a dict of its keys.
    output_dir: where track.h5 and summary.json go (kept); None: a temporary folder, removed.
    config: a TOML file of options, applied before the keyword arguments.
    progress: None, True (a tqdm bar) or a callable (label, done, total, final).
    options: `splash track`'s config keys (``splash.config_keys("track")``), e.g. ``channel=1,
        dark_particles=True, motion="nearest", threshold_sigma=2.5, max_gap=3``.
    """
    frame_list = None
    detections = None
    with _core.OutputFolder(output_dir, "splash-track-") as out, \
            _core.tempfile.TemporaryDirectory(prefix="splash-calib-") as scratch:
        args = ["track"]
        if isinstance(frames, pd.DataFrame):
            detections = _core.numeric_columns(frames, "splash.track")
            args += ["--detections", "<DataFrame>"]
        elif _core.is_path(frames):
            args.append(os.fspath(frames))
        else:
            frame_list = _core.image_list(frames, "splash.track")
            args.append("<array>")
        args += ["-o", out.path]
        args += _calibration_args(calibration, scratch)
        if config is not None:
            args += ["--config", os.fspath(config)]
        kw = _core.resolve_keywords("track", "splash.track", options)
        report = _core.run(args, keywords=_core.to_toml(kw), frames=frame_list,
                           detections=detections, progress=progress)
        result = read_track(out.path)
        result.report = report
        if not out.keep:
            result.output_dir = None
            result.path = None
        return result


def batch(frames: Any, *, progress: Any = None, **options: Any) -> pd.DataFrame:
    """Detections in every frame (trackpy's ``batch``): the ``detections`` of :func:`track`.

    The frames are linked too (splash detects and links in one pass), but only the detections
    are returned; :func:`track` gives both.
    """
    return track(frames, progress=progress, **options).detections


def locate(image: np.ndarray, **options: Any) -> pd.DataFrame:
    """Detections in one image (trackpy's ``locate``): 2-D grey or 3-D (H, W, C) RGB(A), uint8,
    uint16, float32 or float64. One frame: the background is the spatial band-pass unless
    ``mode`` (background.mode) says otherwise."""
    a = np.asarray(image)
    if a.ndim not in (2, 3):
        raise ValueError(f"splash.locate: an image is 2-D (H, W) or 3-D (H, W, C), got {a.ndim}-D "
                         f"(splash.batch takes a stack)")
    return track([a], **options).detections


def link(features: pd.DataFrame, *, progress: Any = None, **options: Any) -> pd.DataFrame:
    """Links detections into trajectories (trackpy's ``link``): returns ``features`` with a
    ``particle`` column. features: a DataFrame with frame, x, y (px) and optionally mass,
    streak_length, streak_angle, weak; other columns are kept and passed through. Pixel mode;
    options as for :func:`track` (``search_radius_px``, ``max_gap``, ``motion``, ...)."""
    if not isinstance(features, pd.DataFrame):
        raise TypeError(f"splash.link: features must be a DataFrame, got {type(features).__name__}")
    given = features.drop(columns=["particle"], errors="ignore")
    result = track(given, progress=progress, **options)
    out = features.copy()
    out["particle"] = _particle_of(given, result.tracks)
    return out


def _particle_of(features: pd.DataFrame, tracks: pd.DataFrame) -> np.ndarray:
    """The track holding each feature (tracks carry their detections' exact x, y)."""
    key = pd.MultiIndex.from_arrays([tracks["frame"].to_numpy(), tracks["x"].to_numpy(),
                                     tracks["y"].to_numpy()])
    particle = pd.Series(tracks["particle"].to_numpy(), index=key)
    particle = particle[~particle.index.duplicated()]
    want = pd.MultiIndex.from_arrays([features["frame"].to_numpy().astype(np.int64),
                                      features["x"].to_numpy(dtype=float),
                                      features["y"].to_numpy(dtype=float)])
    found = particle.reindex(want)
    return found.fillna(-1).to_numpy().astype(np.int64)


def _with_particles(detections: pd.DataFrame, tracks: pd.DataFrame) -> pd.DataFrame:
    out = detections.copy()
    out["particle"] = _particle_of(detections, tracks)
    return out
