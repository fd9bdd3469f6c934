"""splash.gamma / read_gamma against `splash gamma` on the same samples."""

import json

import numpy as np
import pytest

import splash
from conftest import SOURCE, assert_frames_equal, cli, error_line

SAMPLES = SOURCE / "data_samples" / "ptv_samples_synthetic.h5"


@pytest.fixture(scope="module")
def gamma_cli(tmp_path_factory):
    out = tmp_path_factory.mktemp("gamma") / "g"
    cli("gamma", SAMPLES, "-o", out, "--resamples", 1999)
    return out


def test_gamma_of_a_file_equals_the_command(gamma_cli):
    g = splash.gamma(SAMPLES, bootstrap={"resamples": 1999})
    ref = json.loads((gamma_cli / "gamma.json").read_text())["runs"][0]
    assert g.gamma == ref["gamma"]  # to the last digit
    assert g.gamma_dimensionless == ref["gamma_dimensionless"]
    for name, iv in ref["intervals"].items():
        assert g.intervals[name] == (None if iv is None else (iv["lo"], iv["hi"]))
    assert g.interval == g.intervals[ref["interval_default"]]
    assert g.se == ref["se"]
    assert g.counts == ref["counts"]
    assert g.runs[ref["label"]].to_dict() == ref
    assert g.to_dict()["runs"] == [ref]
    # The profiles as the command wrote them.
    prof = splash.read_gamma(gamma_cli).profiles
    assert_frames_equal(g.profiles, prof)
    assert {"gamma", "gamma_lo", "gamma_hi", "vz3_mean"} <= set(g.profiles.columns)


def test_gamma_of_a_dataframe_equals_the_file(gamma_cli):
    samples = splash.read_table(SAMPLES, "samples")
    cal = dict(splash._splash.read_samples_calibration(str(SAMPLES)))
    g = splash.gamma(samples, calibration=cal, bootstrap__resamples=1999)
    ref = json.loads((gamma_cli / "gamma.json").read_text())["runs"][0]
    assert g.gamma == ref["gamma"]
    assert g.intervals["time_block_bootstrap_t"] == (
        ref["intervals"]["time_block_bootstrap_t"]["lo"],
        ref["intervals"]["time_block_bootstrap_t"]["hi"])
    # attrs["calibration"] instead of the argument.
    samples.attrs["calibration"] = cal
    assert splash.gamma(samples, bootstrap__resamples=1999).gamma == ref["gamma"]


def test_gamma_of_a_track_result(fine_recording, fine_track_cli, tmp_path):
    cli("gamma", fine_track_cli / "track.h5", "-o", tmp_path / "g", "--window", "6:20",
        "--resamples", 1999)
    ref = json.loads((tmp_path / "g" / "gamma.json").read_text())["runs"][0]
    t = splash.read_track(fine_track_cli)
    for samples in (t, t.samples, fine_track_cli / "track.h5"):
        g = splash.gamma(samples, window=(6, 20), bootstrap__resamples=1999)
        assert g.gamma == ref["gamma"]
        assert g.data["window_d"] == ref["window_d"]


def test_pooled(gamma_cli, fine_track_cli, tmp_path):
    cli("gamma", SAMPLES, fine_track_cli / "track.h5", "-o", tmp_path / "g", "--resamples",
        1999)
    ref = json.loads((tmp_path / "g" / "gamma.json").read_text())["runs"]
    g = splash.gamma([SAMPLES, fine_track_cli / "track.h5"], bootstrap__resamples=1999)
    assert list(g.runs) == [r["label"] for r in ref]
    assert [r.gamma for r in g.runs.values()] == [r["gamma"] for r in ref]
    assert "pooled" in g.runs


def test_gamma_errors(tmp_path):
    p = cli("gamma", SAMPLES, "-o", tmp_path / "a", "--window", "18:8", check=False)
    with pytest.raises(splash.ConfigError) as e:
        splash.gamma(SAMPLES, window=(18, 8))
    assert str(e.value) == error_line(p.stderr)
    p = cli("gamma", SAMPLES, "-o", tmp_path / "b", "--weights", "volume", check=False)
    with pytest.raises(splash.ConfigError) as e:
        splash.gamma(SAMPLES, weights="volume")
    assert str(e.value) == error_line(p.stderr)
    with pytest.raises(ValueError, match="needs its calibration"):
        splash.gamma(splash.read_table(SAMPLES, "samples"))
    with pytest.raises(ValueError, match="window must be"):
        splash.gamma(SAMPLES, window=(8,))
    with pytest.raises(TypeError, match="ambiguous"):
        splash.gamma(SAMPLES, resamples=1999)
    with pytest.raises(TypeError, match="a path, a DataFrame or a TrackResult"):
        splash.gamma(42)
    few = splash.read_table(SAMPLES, "samples").iloc[:5]
    few.attrs["calibration"] = dict(splash._splash.read_samples_calibration(str(SAMPLES)))
    with pytest.raises(splash.SplashError):
        splash.gamma(few)
    missing = splash.read_table(SAMPLES, "samples").drop(columns="vz")
    with pytest.raises(ValueError, match="vz"):
        splash.gamma(missing, calibration=few.attrs["calibration"])
