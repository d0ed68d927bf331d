"""exo.sweep: one row per grid point in grid order, whose scores are those of the same run by
simulate_batch; failed points are marked; the heatmap helper draws a grid and rejects bad columns."""

from __future__ import annotations

import exo
import numpy as np
import pytest
from exo import metrics
from exo.sweeps import heatmap

pytest.importorskip("pandas", reason="needs the tune extra")

BASE = {"duration": 0.5, "controller": "rbfnn_dob"}


def test_rows_follow_the_grid_and_match_direct_runs():
    grid = {"gains.lam": [50.0, 200.0], "gains.k_l": [1.0, 3.2, 10.0]}
    df = exo.sweep(BASE, grid)
    assert len(df) == 6
    assert list(df["gains.lam"]) == [50.0] * 3 + [200.0] * 3
    assert list(df["gains.k_l"]) == [1.0, 3.2, 10.0] * 2
    for col in ("rms_SR", "rms_SP", "rms_EP", "rms_WY", "rms", "effort", "chatter", "status"):
        assert col in df.columns
    # Row 4 is lam=200, k_l=3.2: the paper's gains (and its 1 kHz wrist chatter).
    direct = exo.simulate_batch([{**BASE, "gains": {"lam": 200.0, "k_l": 3.2}}])[0]
    arm = exo.ArmModel()
    assert df.loc[4, "rms_WY"] == direct.rms_error()[3]
    assert df.loc[4, "chatter"] == np.max(metrics.chatter_fraction(direct, arm.effort_limits))
    assert df.loc[4, "status"] == "ok"
    # Different gains give different errors: the grid values reached the controller.
    assert df["rms"].nunique() == 6


def test_failed_point_is_marked():
    # The paper's Λ = 200 1/s tracks at 1 kHz; at a 20 ms control period the discrete loop is
    # unstable. (Λ = 5000 at 1 kHz sits on the stability edge, where 1e-14 rounding differences
    # decide between ok and diverged: not a point to assert on.)
    df = exo.sweep({"duration": 2.0}, {"dt": [1e-3, 2e-2], "gains.lam": [200.0]})
    assert df.loc[0, "status"] == "ok"
    assert df.loc[1, "status"] in ("diverged", "out_of_range")


def test_bad_grid_is_rejected():
    with pytest.raises(exo.ValidationError, match="grid: 'lam'"):
        exo.sweep(BASE, {"lam": [1.0]})
    with pytest.raises(exo.ValidationError, match="grid: dt: expected a non-empty list"):
        exo.sweep(BASE, {"dt": []})
    with pytest.raises(exo.ValidationError, match=r"sweep: configs\[0\]: dt"):
        exo.sweep(BASE, {"dt": [-1.0]})


def test_heatmap(tmp_path):
    df = exo.sweep(BASE, {"gains.lam": [50.0, 200.0], "gains.k_l": [1.0, 3.2]})
    fig = heatmap(df, "gains.lam", "gains.k_l", "rms", path=tmp_path / "h")
    assert (tmp_path / "h.png").stat().st_size > 0
    image = fig.axes[0].images[0].get_array()
    assert image.shape == (2, 2)
    assert image[1, 0] == df.loc[(df["gains.lam"] == 50.0) & (df["gains.k_l"] == 3.2), "rms"].item()
    with pytest.raises(exo.ValidationError, match="heatmap: 'nope'"):
        heatmap(df, "gains.lam", "nope")


def test_missing_pandas_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(ImportError, match=r'pip install "exo-rehab\[tune\]"'):
        exo.sweep(BASE, {"dt": [1e-3]})
