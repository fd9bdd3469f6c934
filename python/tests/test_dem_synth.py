"""splash.dem.run / read_case and splash.synth against the commands."""

import json

import h5py
import numpy as np
import pytest

import splash
from conftest import SOURCE, assert_frames_equal, cli, error_line

QUICK = SOURCE / "data_samples" / "dem" / "quick_bedload.toml"


def _without_timings(summary):
    return {k: v for k, v in summary.items() if "second" not in k and "wall" not in k
            and k != "provenance"}


def test_dem_run_equals_the_command(tmp_path):
    # One thread: the tests run with OMP_WAIT_POLICY=PASSIVE, under which two threads on this
    # small box are slower; the results do not depend on the thread count.
    cli("dem", "run", "--config", QUICK, "--output-dir", tmp_path / "cli", "--averaging", 40,
        "--threads", 1)
    case = splash.dem.run(QUICK, tmp_path / "py", averaging_time=40.0, threads=1)
    ref = json.loads((tmp_path / "cli" / "summary.json").read_text())
    assert _without_timings(case.summary) == _without_timings(ref)
    assert case.config["time"]["averaging_time"] == 40.0
    # Tables as the command wrote them; the energy balance has every term with its _se.
    ref_case = splash.dem.read_case(tmp_path / "cli")
    assert_frames_equal(case.energy_balance, ref_case.energy_balance)
    assert {"z", "T_xx", "T_zz", "gamma_coll_xx", "gamma_drag_xx", "q_zii"} <= set(
        case.energy_balance.columns)
    assert "T_zz_se" in case.energy_balance.columns
    with h5py.File(tmp_path / "cli" / "dem.h5", "r") as f:
        np.testing.assert_array_equal(case.profiles["bins"]["density"],
                                      f["profiles/density"][()])
        np.testing.assert_array_equal(case.series["Q"].to_numpy(),
                                      f["observables/Q/value"][()])
    assert set(case.profiles) == {"bins", "fluid_cells", "fluid_nodes", "planes"}
    assert case.samples is not None and case.samples.attrs["calibration"]["unit_system"] == \
        "dimensionless"


def test_dem_resume_and_errors(tmp_path):
    case = splash.dem.run(QUICK, tmp_path / "a", max_steps=2000, threads=1)
    assert case.summary is None  # stopped at a checkpoint
    done = splash.dem.resume(tmp_path / "a", threads=1)
    assert done.summary is not None
    p = cli("dem", "run", "--config", QUICK, "--output-dir", tmp_path / "b", "--theta-ratio", -1,
            check=False)
    with pytest.raises(splash.ConfigError) as e:
        splash.dem.run(QUICK, tmp_path / "c", theta_ratio=-1.0)
    assert str(e.value) == error_line(p.stderr)
    with pytest.raises(TypeError, match="output_dir is required"):
        splash.dem.run(QUICK)
    with pytest.raises(splash.DataError, match="no dem.h5"):
        splash.dem.read_case(tmp_path)


def test_synth_equals_the_command(tmp_path):
    cli("synth", "--config", SOURCE / "data_samples" / "synth_fine.toml", "--frames", 8,
        "--seed", 3, "-o", tmp_path / "cli")
    s = splash.synth(SOURCE / "data_samples" / "synth_fine.toml", frames=8, seed=3)
    assert s.frames.shape == (8, 256, 512) and s.frames.dtype == np.uint8
    assert s.output_dir is None
    ref = splash.read_synth(tmp_path / "cli")
    np.testing.assert_array_equal(s.frames, ref.frames)
    with h5py.File(tmp_path / "cli" / "truth.h5", "r") as f:
        for c in ("particle", "frame", "x", "z", "vx", "vz", "x_px", "y_px"):
            np.testing.assert_array_equal(s.truth[c].to_numpy(), f["truth"][c][()])
        assert s.truth_gamma == f["truth_gamma"][()][0]
    assert s.calibration["frame_rate_hz"] == 2000
    # Tracking the frames in memory with the truth's calibration gives the command's samples.
    cli("track", tmp_path / "cli" / "frames", "--calib", tmp_path / "cli" / "calibration.toml",
        "-o", tmp_path / "t")
    t = splash.track(s.frames, calibration=s.calibration)
    assert_frames_equal(t.samples, splash.read_track(tmp_path / "t").samples)


def test_synth_errors(tmp_path):
    p = cli("synth", "--grains", 0, "-o", tmp_path / "a", check=False)
    with pytest.raises(splash.ConfigError) as e:
        splash.synth(grains_in_flight=0)
    assert str(e.value) == error_line(p.stderr)


SWEEP = """
[set]
"flow.s" = 2.0
"domain.length_x" = 24.0
"domain.bed_depth" = 5.0
"domain.fluid_height" = 60.0
"output.profile_height" = 30.0
"time.spinup_time" = 20.0
"time.averaging_time" = 20.0
"threads" = 1
[[case]]
name = "b2"
"flow.theta_ratio" = 2
[[case]]
name = "b3"
"flow.theta_ratio" = 3
"""


def test_dem_sweep_equals_the_command(tmp_path):
    sw = tmp_path / "sw.toml"
    sw.write_text(SWEEP)
    cli("dem", "sweep", sw, "--output-dir", tmp_path / "cli", "--resamples", 1999, "--jobs", 1)
    r = splash.dem.sweep(sw, tmp_path / "py", resamples=1999, jobs=1)
    ref = splash.dem.read_sweep(tmp_path / "cli")
    assert list(r.cases["name"]) == ["b2", "b3"]
    cols = [c for c in ref.cases.columns if "second" not in c]
    assert_frames_equal(r.cases[cols], ref.cases[cols])
    assert r.case("b3").summary["theta_over_theta_t"] == 3.0
    with pytest.raises(splash.DataError, match="no sweep_summary.csv"):
        splash.dem.read_sweep(tmp_path)
