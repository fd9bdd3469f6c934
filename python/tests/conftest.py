"""Fixtures of the Python module's tests: the splash executable to compare with, the shared real
frames, and small recordings made once per session."""

import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import splash

SOURCE = Path(os.environ.get("SPLASH_SOURCE_DIR", Path(__file__).resolve().parents[2]))
BULK_WATER = SOURCE.parent / "shared" / "data" / "real" / "trackpy_bulk_water"


def splash_bin() -> str:
    b = os.environ.get("SPLASH_BIN", str(SOURCE / "build" / "bin" / "splash"))
    if not os.path.exists(b):
        pytest.skip(f"no splash executable at {b} (set SPLASH_BIN)")
    return b


def cli(*args, check=True) -> subprocess.CompletedProcess:
    """Runs the splash executable; returns the completed process (stdout, stderr, returncode)."""
    p = subprocess.run([splash_bin(), "-q", *map(str, args)], capture_output=True, text=True,
                       cwd=SOURCE)
    if check and p.returncode != 0:
        raise AssertionError(f"splash {' '.join(map(str, args))} failed: {p.stderr}")
    return p


def error_line(stderr: str) -> str:
    """The message of the command's error line ("[hh:mm:ss] [error] MESSAGE")."""
    for line in stderr.splitlines():
        if "[error]" in line:
            return line.split("[error]", 1)[1].strip()
    raise AssertionError(f"no error line in: {stderr!r}")


def assert_frames_equal(a, b):
    """Two DataFrames with the same columns, in the same order, and bit-identical values."""
    assert list(a.columns) == list(b.columns)
    assert len(a) == len(b)
    for c in a.columns:
        np.testing.assert_array_equal(a[c].to_numpy(), b[c].to_numpy(), err_msg=c)


@pytest.fixture(scope="session")
def bulk_water():
    if not BULK_WATER.exists():
        pytest.skip(f"{BULK_WATER} is absent (the shared real frames)")
    return BULK_WATER


@pytest.fixture(scope="session")
def bulk_water_frames(bulk_water):
    files = sorted((bulk_water / "frames").glob("*.png"))
    return np.stack([splash._splash.read_image(str(f)) for f in files])


@pytest.fixture(scope="session")
def fine_recording(tmp_path_factory):
    """A 60-frame recording of the fine preset, made by the executable (seed 11)."""
    out = tmp_path_factory.mktemp("fine") / "rec"
    cli("synth", "--config", SOURCE / "data_samples" / "synth_fine.toml", "--frames", 60,
        "--seed", 11, "-o", out)
    return out


@pytest.fixture(scope="session")
def fine_track_cli(fine_recording, tmp_path_factory):
    out = tmp_path_factory.mktemp("fine_track") / "t"
    cli("track", fine_recording / "frames", "--calib", fine_recording / "calibration.toml",
        "-o", out)
    return out


def copy_tree(src, dst):
    shutil.copytree(src, dst)
    return dst
