"""splash.locate / batch / link / track / read_track against `splash track` on the same input."""

import threading
import time

import h5py
import numpy as np
import pandas as pd
import pytest

import splash
from conftest import SOURCE, assert_frames_equal, cli, error_line

BW_CONFIG = SOURCE / "data_samples" / "track_bulk_water.toml"


def h5_table(path, name):
    """A table of track.h5 read with h5py (independently of splash's reader), in the file's
    column order."""
    with h5py.File(path, "r") as f:
        g = f[name]
        cols = g.attrs["columns"]
        names = (cols.decode() if isinstance(cols, bytes) else str(cols)).split(",")
        return pd.DataFrame({n: g[n][()] for n in names})


@pytest.fixture(scope="module")
def bw_cli(bulk_water, tmp_path_factory):
    out = tmp_path_factory.mktemp("bw") / "t"
    cli("track", bulk_water / "frames", "--config", BW_CONFIG, "-o", out)
    return out


def test_read_track_matches_h5py(bw_cli):
    r = splash.read_track(bw_cli)
    for name, df in (("detections", r.detections), ("tracks", r.tracks)):
        ref = h5_table(bw_cli / "track.h5", name)
        assert sorted(df.columns) == sorted(ref.columns)
        assert_frames_equal(df, ref[list(df.columns)])
    assert r.samples is None  # pixel mode
    assert r.summary["units"] == "pixel"
    assert r.detections.attrs["units"]["x"] == "px"
    assert r.detections["frame"].dtype == np.int64


def test_track_on_a_folder_equals_the_command(bw_cli, bulk_water):
    r = splash.track(bulk_water / "frames", config=BW_CONFIG)
    ref = splash.read_track(bw_cli)
    assert_frames_equal(r.detections, ref.detections)
    assert_frames_equal(r.tracks, ref.tracks)
    assert r.output_dir is None  # a temporary folder, removed


def test_batch_on_an_array_stack_equals_the_command(bw_cli, bulk_water_frames):
    # The PNGs are RGBA: channel 1 (green, RGB order) as the config says, from memory.
    dets = splash.batch(bulk_water_frames, config=BW_CONFIG)
    assert_frames_equal(dets, splash.read_track(bw_cli).detections)


def test_keywords_equal_the_config_file(bw_cli, bulk_water_frames):
    # track_bulk_water.toml's settings as keyword arguments, in the three spellings.
    r = splash.track(bulk_water_frames, channel=1, dark_particles=True, motion="nearest",
                     background={"mode": "bandpass"}, detect__separation_px=12.0,
                     edge_margin_px=5, search_radius_px=5.0, max_gap=3, spot_sigma_px=1.2,
                     threshold_sigma=2.5, streaks="off", grain_image="gaussian")
    ref = splash.read_track(bw_cli)
    assert_frames_equal(r.detections, ref.detections)
    assert_frames_equal(r.tracks, ref.tracks)


def test_locate_one_frame_equals_the_command_on_that_frame(bulk_water, bulk_water_frames,
                                                           tmp_path):
    one = tmp_path / "one"
    one.mkdir()
    (one / "f.png").write_bytes((bulk_water / "frames" / "bulk_water_000.png").read_bytes())
    cli("track", one, "--config", BW_CONFIG, "-o", tmp_path / "t")
    ref = splash.read_track(tmp_path / "t").detections
    assert_frames_equal(splash.locate(bulk_water_frames[0], config=BW_CONFIG), ref)
    # The same from a grey uint8 image and the channel taken in numpy (a strided view: copied).
    green = bulk_water_frames[0][:, :, 1]
    assert not green.flags["C_CONTIGUOUS"]
    got = splash.locate(green, config=BW_CONFIG, channel=-1)
    assert_frames_equal(got, ref)


def test_link_equals_the_commands_tracks(bw_cli):
    ref = splash.read_track(bw_cli)
    linked = splash.link(ref.detections, motion="nearest", search_radius_px=5.0, max_gap=3)
    assert len(linked) == len(ref.detections)
    assert (linked["particle"] >= 0).all()
    assert_frames_equal(linked.drop(columns="particle"), ref.detections)
    # Every feature is in the track the command put it in.
    want = ref.features
    np.testing.assert_array_equal(linked["particle"].to_numpy(), want["particle"].to_numpy())
    # --detections on the command's own track.h5 gives the same tracks table.
    cli("track", "--detections", bw_cli / "track.h5", "--config", BW_CONFIG, "-o",
        bw_cli.parent / "relinked")
    assert_frames_equal(splash.read_track(bw_cli.parent / "relinked").tracks, ref.tracks)


def test_link_takes_trackpy_features(bulk_water):
    tp = pd.read_csv(bulk_water / "trackpy_trajectories.csv")
    linked = splash.link(tp, motion="nearest", search_radius_px=5.0, max_gap=3)
    assert list(linked.columns) == list(tp.columns)  # trackpy's own particle column replaced
    assert len(linked) == len(tp)
    # Links agree with trackpy's: pairs of consecutive points of one splash track that trackpy
    # also put in one trajectory.
    s = linked.sort_values(["particle", "frame"])
    same = (s["particle"].to_numpy()[1:] == s["particle"].to_numpy()[:-1])
    tp_particle = tp.loc[s.index, "particle"].to_numpy()
    agree = (tp_particle[1:] == tp_particle[:-1])[same].mean()
    assert agree > 0.95


def test_calibrated_track_equals_the_command(fine_recording, fine_track_cli):
    r = splash.track(fine_recording / "frames", calibration=fine_recording / "calibration.toml")
    ref = splash.read_track(fine_track_cli)
    for name in ("detections", "tracks", "samples"):
        assert_frames_equal(getattr(r, name), getattr(ref, name))
    assert r.samples.attrs["calibration"]["frame_rate"] == 2000
    assert r.samples.attrs["units"]["vz"] == "m/s"
    # A calibration given as a dict is the same calibration.
    import tomllib
    cal = tomllib.loads((fine_recording / "calibration.toml").read_text())["calibration"]
    r2 = splash.track(fine_recording / "frames", calibration=cal)
    assert_frames_equal(r2.samples, ref.samples)


def test_output_dir_is_kept(fine_recording, tmp_path):
    out = tmp_path / "kept"
    r = splash.track(fine_recording / "frames", calibration=fine_recording / "calibration.toml",
                     output_dir=out)
    assert r.output_dir == str(out)
    assert (out / "track.h5").exists() and (out / "summary.json").exists()
    # A second run into it is refused as the command refuses it, unless overwrite.
    with pytest.raises(splash.ConfigError, match="earlier run"):
        splash.track(fine_recording / "frames", output_dir=out)
    splash.track(fine_recording / "frames", output_dir=out, overwrite=True)


def test_arrays_are_not_copied(bulk_water_frames):
    stack = np.ascontiguousarray(bulk_water_frames[:, :, :, 1])
    assert splash._splash._first_frame_pointer([stack[0]]) == stack[0].ctypes.data
    frames = splash._core.image_list(stack, "test")
    assert frames[3].ctypes.data == stack[3].ctypes.data  # views of the stack
    # A crop keeps its rows contiguous: still a view.
    crop = stack[0][10:200, 20:300]
    assert splash._splash._first_frame_pointer([crop]) == crop.ctypes.data
    # A channel slice is not row-contiguous: image_list copies it (documented).
    sl = bulk_water_frames[0][:, :, 1]
    assert splash._core.image_list([sl], "test")[0].ctypes.data != sl.ctypes.data


@pytest.mark.parametrize("dtype", [np.uint8, np.uint16, np.float32, np.float64])
def test_pixel_types_give_the_same_detections(bulk_water_frames, dtype):
    grey = np.ascontiguousarray(bulk_water_frames[0][:, :, 1])
    scale = {np.uint8: 1, np.uint16: 257, np.float32: 1 / 255, np.float64: 1 / 255}[dtype]
    img = (grey.astype(np.float64) * scale).astype(dtype)
    got = splash.locate(img, dark_particles=True, spot_sigma_px=1.2, threshold_sigma=2.5,
                        motion="nearest")
    ref = splash.locate(grey, dark_particles=True, spot_sigma_px=1.2, threshold_sigma=2.5,
                        motion="nearest")
    np.testing.assert_allclose(got["x"], ref["x"], atol=1e-4)
    np.testing.assert_allclose(got["y"], ref["y"], atol=1e-4)


def test_bad_images():
    with pytest.raises(TypeError, match="dtype int32"):
        splash.locate(np.zeros((20, 20), np.int32))
    with pytest.raises(ValueError, match="2-D"):
        splash.locate(np.zeros(20, np.uint8))
    with pytest.raises(ValueError, match="3-D"):
        splash.batch(np.zeros((2, 2, 20, 20, 1), np.uint8))
    with pytest.raises(ValueError, match="channels"):
        splash.locate(np.zeros((20, 20, 2), np.uint8))
    with pytest.raises(splash.ConfigError, match="frame size"):
        pass_frames = [np.zeros((20, 20), np.uint8), np.zeros((20, 21), np.uint8)]
        try:
            splash.batch(pass_frames)
        except splash.DataError as e:  # a data error: exit code 1, as the command's
            assert e.exit_code == 1
            raise splash.ConfigError(str(e), 2)


def test_option_errors_are_the_commands(fine_recording, tmp_path):
    frames = fine_recording / "frames"
    # An impossible value: the message the command gives for the same setting.
    p = cli("track", frames, "--threshold", -1, "-o", tmp_path / "a", check=False)
    assert p.returncode == 2
    with pytest.raises(splash.ConfigError) as e:
        splash.track(frames, threshold_sigma=-1)
    assert str(e.value) == error_line(p.stderr)
    assert e.value.exit_code == 2
    # An unknown key: named as in a config file, where "keyword arguments" is the file.
    cfg = tmp_path / "bad.toml"
    cfg.write_text("no_such_option = 3\n")
    p = cli("track", frames, "--config", cfg, "-o", tmp_path / "b", check=False)
    with pytest.raises(splash.ConfigError) as e:
        splash.track(frames, no_such_option=3)
    assert str(e.value).replace("keyword arguments", str(cfg)) == error_line(p.stderr)
    # A wrong type.
    with pytest.raises(splash.ConfigError, match="threshold_sigma"):
        splash.track(frames, threshold_sigma="high")
    with pytest.raises(TypeError, match="ambiguous"):
        splash.track(frames, window=5)  # background.window or velocity.window
    with pytest.raises(TypeError, match="must be a bool, number, string or list"):
        splash.track(frames, threshold_sigma=object())
    with pytest.raises(splash.ConfigError, match="no such|not found|does not exist|missing"):
        splash.track(tmp_path / "no_such_folder")


def test_progress_callback_and_gil(fine_recording):
    calls = []
    ticks = [0]
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            ticks[0] += 1
            time.sleep(0.001)

    th = threading.Thread(target=spin)
    th.start()
    try:
        splash.track(fine_recording / "frames", calibration=fine_recording / "calibration.toml",
                     progress=lambda label, done, total, final: calls.append((label, done, total,
                                                                              final)))
    finally:
        stop.set()
        th.join()
    assert calls and calls[-1][3] is True and calls[-1][1] == calls[-1][2] == 60
    assert ticks[0] > 20  # the other thread ran while splash tracked: the GIL was released


def test_warnings_are_python_warnings(bulk_water_frames):
    # Bright particles tracked as dark: the command's polarity warning.
    with pytest.warns(splash.SplashWarning, match="drop --dark|use --dark"):
        splash.locate(255 - bulk_water_frames[0], channel=1, dark_particles=True)


def test_progress_bar(fine_recording, capsys):
    # progress=True: a tqdm bar (python3-tqdm) on stderr, ending at the frame count.
    splash.track(fine_recording / "frames", progress=True)
    err = capsys.readouterr().err
    assert "track frames" in err and "60/60" in err


def test_threads_do_not_stick(fine_recording):
    # threads=1 for one call leaves the process's OpenMP thread count as it was.
    before = splash._splash._omp_max_threads()
    splash.track(fine_recording / "frames", threads=1)
    assert splash._splash._omp_max_threads() == before


def test_calls_from_two_threads_with_progress(fine_recording):
    # A second call waits for the first without holding the GIL, which the first one's progress
    # callback needs: both finish, with the tables of a call made alone.
    results = {}

    def work(name):
        results[name] = splash.track(fine_recording / "frames",
                                     progress=lambda *a: None).detections

    threads = [threading.Thread(target=work, args=(n,), daemon=True) for n in ("a", "b")]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=60)
    assert not any(t.is_alive() for t in threads)
    alone = splash.track(fine_recording / "frames").detections
    assert_frames_equal(results["a"], alone)
    assert_frames_equal(results["b"], alone)
