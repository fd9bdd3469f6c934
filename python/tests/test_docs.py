"""Every ```python snippet of docs/python.md, run in order in one namespace, from a scratch copy
of the repository root (data_samples and ../shared linked, outputs in the scratch folder)."""

import os
import re

import pytest

from conftest import BULK_WATER, SOURCE


def snippets():
    text = (SOURCE / "docs" / "python.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_there_are_snippets():
    assert len(snippets()) >= 6


def test_the_walkthrough_runs(tmp_path, monkeypatch):
    if not BULK_WATER.exists():
        pytest.skip(f"{BULK_WATER} is absent (the shared real frames)")
    root = tmp_path / "repo"
    root.mkdir()
    (root / "data_samples").symlink_to(SOURCE / "data_samples")
    (tmp_path / "shared").symlink_to(SOURCE.parent / "shared")
    monkeypatch.chdir(root)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    namespace = {}
    for i, code in enumerate(snippets()):
        try:
            exec(compile(code, f"docs/python.md snippet {i + 1}", "exec"), namespace)
        except Exception as e:  # name the snippet
            raise AssertionError(f"docs/python.md snippet {i + 1} failed: {e!r}") from e
    assert (root / "gamma_vs_theta_demo.png").stat().st_size > 1000
    assert os.path.isdir(root / "dem_demo" / "saltation_3")
    # What the walkthrough prints is what it says: splash's links agree with trackpy's.
    assert namespace["traj"]["particle"].nunique() > 500
    assert namespace["frac"] == pytest.approx(0.5, abs=0.03)
