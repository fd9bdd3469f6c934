"""The one way the Python functions reach splash: a subcommand run in-process.

Every public function builds the words of the equivalent command line, turns its keyword
arguments into TOML (the subcommand's config keys, validated as a --config file is) and calls
``_splash.run_cli``. Errors come back as the command's own message in a :class:`SplashError`;
its warnings as :class:`SplashWarning`; its info lines go to the ``splash`` logger.
"""

from __future__ import annotations

import json
import logging
import math
import os
import sys
import tempfile
import warnings
from typing import Any, Callable, Iterable, Mapping

import numpy as np
import pandas as pd

from . import _splash

logger = logging.getLogger("splash")


class SplashError(Exception):
    """A splash command failed; the message is the command's own error line(s).

    ``exit_code`` is what the ``splash`` executable would have returned (1: bad data file, I/O or
    runtime failure; 2: bad argument or configuration).
    """

    def __init__(self, message: str, exit_code: int):
        super().__init__(message)
        self.exit_code = exit_code


class ConfigError(SplashError, ValueError):
    """A bad argument, option or configuration (the command's exit code 2)."""


class DataError(SplashError, RuntimeError):
    """A bad or unreadable input file, an I/O or runtime failure (the command's exit code 1)."""


class SplashWarning(UserWarning):
    """A warning the command printed (it did not stop the run)."""


# --- keyword arguments -> TOML ---------------------------------------------------------------

_KEYS: dict[str, list[str]] = {}


def config_keys(subcommand: str) -> list[str]:
    """The TOML keys of a subcommand ("track", "gamma", "synth", "dem"), which are also the
    keyword arguments of its Python function."""
    if subcommand not in _KEYS:
        _KEYS[subcommand] = list(_splash.config_keys(subcommand))
    return _KEYS[subcommand]


def resolve_keywords(subcommand: str, function: str, options: Mapping[str, Any]) -> dict:
    """Maps keyword arguments to the subcommand's dotted TOML keys.

    A keyword is a whole key without sections (``min_track_length``), a key's last part where it
    is unique (``spot_sigma_px`` for ``detect.spot_sigma_px``), a key with ``__`` for its dots
    (``detect__spot_sigma_px``), or a section given a dict (``detect={"spot_sigma_px": 1.2}``).
    A name that matches nothing is passed on as it is, so that the command reports it as an
    unknown key, as it would in a --config file.
    """
    keys = config_keys(subcommand)
    key_set = set(keys)
    by_leaf: dict[str, list[str]] = {}
    for k in keys:
        by_leaf.setdefault(k.rsplit(".", 1)[-1], []).append(k)
    sections = {k.rsplit(".", 1)[0] for k in keys if "." in k}
    out: dict[str, Any] = {}
    for name, value in options.items():
        if name in sections and isinstance(value, Mapping):
            for leaf, v in value.items():
                out[f"{name}.{leaf}"] = v
        elif "__" in name:
            out[name.replace("__", ".")] = value
        elif name in key_set:
            out[name] = value
        elif len(by_leaf.get(name, [])) == 1:
            out[by_leaf[name][0]] = value
        elif len(by_leaf.get(name, [])) > 1:
            choices = ", ".join(c.replace(".", "__") for c in by_leaf[name])
            raise TypeError(f"{function}(): keyword argument '{name}' is ambiguous: "
                            f"give one of {choices}")
        else:
            out[name] = value
    return out


def _toml_value(key: str, v: Any) -> str:
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        f = float(v)
        if math.isnan(f):
            return "nan"
        if math.isinf(f):
            return "inf" if f > 0 else "-inf"
        return repr(f)
    if isinstance(v, (str, os.PathLike)):
        return json.dumps(os.fspath(v))  # a TOML basic string
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(key, x) for x in v) + "]"
    raise TypeError(f"{key}: a keyword value must be a bool, number, string or list, "
                    f"got {type(v).__name__}")


def to_toml(values: Mapping[str, Any]) -> str:
    """Dotted keys and values as TOML lines (``detect.spot_sigma_px = 1.2``)."""
    return "".join(f"{k} = {_toml_value(k, v)}\n" for k, v in values.items())


# --- progress ----------------------------------------------------------------------------------

def in_notebook() -> bool:
    """True inside a Jupyter (IPython kernel) session."""
    return "ipykernel" in sys.modules


def _progress_callback(progress: Any) -> Callable | None:
    """None: a bar in a notebook, nothing elsewhere. False: nothing. True: a tqdm bar
    (python3-tqdm; tqdm.auto draws a notebook widget where it can) or, without tqdm, a line on
    stderr at the end. A callable: called as progress(label, done, total, final)."""
    if progress is None:
        progress = in_notebook()
    if progress is False:
        return None
    if callable(progress):
        return progress
    try:
        from tqdm.auto import tqdm
    except ImportError:  # pragma: no cover - tqdm is a Debian package the tests install
        tqdm = None
    bars: dict[str, Any] = {}

    def bar_callback(label: str, done: int, total: int, final: bool) -> None:
        if tqdm is not None:
            bar = bars.get(label)
            if bar is None:
                bar = bars[label] = tqdm(total=total, desc=label, leave=True)
            bar.n = done
            bar.refresh()
            if final:
                bar.close()
        elif final or done == total:
            print(f"{label}: {done}/{total}", file=sys.stderr)

    return bar_callback


# --- running a subcommand ----------------------------------------------------------------------

def run(args: list[str], *, keywords: str = "", frames: list | None = None,
        detections: dict | None = None, progress: Any = None) -> str:
    """Runs ``splash ARGS...`` in-process and returns its report (what the command prints on
    stdout). Raises ConfigError / DataError with the command's message on failure."""
    callback = _progress_callback(progress)
    words = list(args) if callback is not None else ["-q", *args]
    r = _splash.run_cli(words, keywords, frames, detections, callback)
    errors = []
    for level, text in r["log"]:
        if level in ("error", "critical"):
            errors.append(text)
        elif level == "warning":
            warnings.warn(text, SplashWarning, stacklevel=3)
        else:
            logger.info(text)
    if r["progress_error"]:
        warnings.warn(f"the progress callback failed: {r['progress_error']}", SplashWarning,
                      stacklevel=3)
    if r["rc"] != 0:
        message = "\n".join(errors) if errors else f"splash {' '.join(args)} failed"
        cls = ConfigError if r["rc"] == 2 else DataError
        raise cls(message, r["rc"])
    return r["report"]


class OutputFolder:
    """The output folder of one call: the caller's (kept), or ``out`` inside a temporary folder
    (a folder the command creates itself, as it would a new one), removed on exit."""

    def __init__(self, path: str | os.PathLike | None, prefix: str):
        self.keep = path is not None
        self._tmp = None if self.keep else tempfile.TemporaryDirectory(prefix=prefix)
        self.path = os.fspath(path) if self.keep else os.path.join(self._tmp.name, "out")

    def __enter__(self) -> "OutputFolder":
        return self

    def __exit__(self, *exc) -> None:
        if self._tmp is not None:
            self._tmp.cleanup()


# --- files -> pandas ---------------------------------------------------------------------------

def read_table(path: str | os.PathLike, group: str) -> pd.DataFrame:
    """A table of a file splash wrote, as a DataFrame (columns in the file's order; integer
    columns int64); ``attrs["units"]`` maps each column to its unit."""
    names, arrays, units = _splash.read_table(os.fspath(path), group)
    df = pd.DataFrame({n: arrays[n] for n in names}, columns=list(names))
    df.attrs["units"] = dict(units)
    return df


def read_json(path: str | os.PathLike) -> dict:
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def read_toml(path: str | os.PathLike) -> dict:
    import tomllib

    with open(path, "rb") as f:
        return tomllib.load(f)


def numeric_columns(df: pd.DataFrame, where: str) -> dict:
    """The numeric columns of a DataFrame as 1-D arrays (others are left out)."""
    if not isinstance(df, pd.DataFrame):
        raise TypeError(f"{where}: expected a pandas DataFrame, got {type(df).__name__}")
    cols = {}
    for c in df.columns:
        s = df[c]
        if pd.api.types.is_bool_dtype(s) or pd.api.types.is_numeric_dtype(s):
            cols[str(c)] = s.to_numpy()
    return cols


def image_list(frames: Any, where: str) -> list[np.ndarray]:
    """Frames as a list of 2-D (grey) or 3-D (colour, RGB) arrays whose rows are contiguous.

    A 3-D array is a stack of grey frames (N, H, W), a 4-D one of colour frames; a list or tuple
    holds one image per frame. Views are kept (no copy) where each row is contiguous; other
    arrays are copied by numpy.ascontiguousarray (a channel slice ``img[:, :, 1]`` is one).
    """
    if isinstance(frames, np.ndarray):
        if frames.ndim in (3, 4):
            images = [frames[i] for i in range(frames.shape[0])]
        else:
            raise ValueError(f"{where}: a stack of frames is a 3-D (N, H, W) or 4-D (N, H, W, C) "
                             f"array, got {frames.ndim}-D; splash.locate takes one image")
    elif isinstance(frames, (list, tuple)):
        images = list(frames)
    else:
        try:
            images = list(frames)
        except TypeError:
            raise TypeError(f"{where}: frames must be arrays or a path, "
                            f"got {type(frames).__name__}") from None
    out = []
    for i, im in enumerate(images):
        a = np.asarray(im)
        if a.ndim not in (2, 3):
            raise ValueError(f"{where}: frame {i} must be 2-D (H, W) or 3-D (H, W, C), "
                             f"got {a.ndim}-D")
        if a.dtype not in (np.uint8, np.uint16, np.float32, np.float64):
            raise TypeError(f"{where}: frame {i} has dtype {a.dtype}; splash reads uint8, "
                            f"uint16, float32 and float64 images")
        item = a.itemsize * (a.shape[2] if a.ndim == 3 else 1)
        rows_ok = a.strides[1] == item and (a.ndim == 2 or a.strides[2] == a.itemsize)
        if not rows_ok:
            a = np.ascontiguousarray(a)
        out.append(a)
    if not out:
        raise ValueError(f"{where}: no frames")
    return out


def is_path(x: Any) -> bool:
    return isinstance(x, (str, os.PathLike))


def paths(x: Iterable) -> list[str]:
    return [os.fspath(p) for p in x]
