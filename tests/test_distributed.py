"""simulate_batch on a Dask cluster: plain-data configs in chunks over a 2-process LocalCluster on
loopback give the same results, bit for bit and in order, as the local rayon pool; exo.tune on the
cluster finds the same history as locally; scores computed on the workers (score_batch, sweep) equal
local ones. Bounded: 6 runs of 0.4 s, one small tuning, one small sweep."""

from __future__ import annotations

import dataclasses
import pickle

import exo
import numpy as np
import pytest

pytest.importorskip("distributed", reason="needs the dask extra")

DURATION = 0.4

CONFIGS = [
    {"duration": DURATION},
    {"duration": DURATION, "mass_scale": 1.3, "gains": {"lam": 100.0, "xi": 3.0}},
    {"duration": DURATION, "controller": "pid_tuned", "disturbance": "none"},
    {"duration": DURATION, "controller": "computed_torque", "height": 1.6, "mass": 60.0},
    {"duration": DURATION, "scenario": "active_assisted", "mass_scale": 0.7},
    {
        "duration": DURATION,
        "controller": "pid_paper",
        "gains": {"kp": 40.0, "ki": 5.0, "kd": 2.0},
        "dt": 5e-4,
    },
]


@pytest.fixture(scope="module")
def client():
    from distributed import Client, LocalCluster

    cluster = LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
    )
    c = Client(cluster)
    yield c
    c.close()
    cluster.close()


def assert_bit_equal(a: exo.SimResult, b: exo.SimResult) -> None:
    for f in dataclasses.fields(exo.SimResult):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype and x.shape == y.shape, f.name
            assert x.tobytes() == y.tobytes(), f"{f.name} differs"
        else:
            assert x == y, f.name


def test_sim_result_pickles():
    res = exo.simulate_batch(CONFIGS[:1])[0]
    assert_bit_equal(pickle.loads(pickle.dumps(res)), res)


@pytest.mark.parametrize("chunk_size", [None, 1, 4])
def test_cluster_results_equal_local_bit_for_bit(client, chunk_size):
    local = exo.simulate_batch(CONFIGS)

    remote = exo.simulate_batch(CONFIGS, workers=1, client=client, chunk_size=chunk_size)
    assert len(remote) == len(local)
    for a, b in zip(remote, local):
        assert_bit_equal(a, b)
    # The runs differ from each other, so an order mix-up would show.
    assert len({r.q.tobytes() for r in remote}) == len(CONFIGS)


def test_simulate_batch_client_argument(client):
    remote = exo.simulate_batch(CONFIGS[:3], client=client)
    for a, b in zip(remote, exo.simulate_batch(CONFIGS[:3])):
        assert_bit_equal(a, b)
    assert exo.simulate_batch([], client=client) == []


def test_bad_config_is_named_before_anything_is_sent(client):
    with pytest.raises(exo.ValidationError, match=r"configs\[1\]: dt"):
        exo.simulate_batch([{"duration": DURATION}, {"dt": -1.0}], client=client)
    with pytest.raises(exo.ValidationError, match="client: expected a dask.distributed.Client"):
        exo.simulate_batch(CONFIGS[:1], client=object())


def test_tune_on_the_cluster_equals_local(client):
    pytest.importorskip("cma")
    kw = dict(controller="pid", plants=(1.0,), duration=0.3, budget=5, popsize=4, seed=3)
    local = exo.tune(**kw)
    remote = exo.tune(client=client, **kw)
    assert remote.history.equals(local.history)
    assert remote.gains == local.gains


def test_scores_on_the_workers_equal_local_scores(client):
    """score_batch(client=) scores on the workers and ships only the scores back: equal to the
    local scores (of results that are equal bit for bit), for one scorer and one per config."""
    arm = exo.ArmModel()
    scorer = exo.metrics.Scorer(arm.effort_limits, *arm.position_limits)
    local = exo.batch.score_batch(CONFIGS, scorer)
    assert all(_scores_equal(a, scorer(r)) for a, r in zip(local, exo.simulate_batch(CONFIGS)))
    for score in (scorer, [scorer] * len(CONFIGS)):
        remote = exo.batch.score_batch(CONFIGS, score, workers=1, client=client, chunk_size=2)
        assert len(remote) == len(local)
        for a, b in zip(remote, local):
            assert _scores_equal(a, b)
    with pytest.raises(exo.ValidationError, match=r"score: expected one callable per config \(6\), got 2"):
        exo.batch.score_batch(CONFIGS, [scorer] * 2, client=client)


def _scores_equal(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes()
        if isinstance(a[k], np.ndarray)
        else a[k] == b[k]
        for k in a
    )


def test_sweep_on_the_cluster_equals_local(client):
    pytest.importorskip("pandas")
    base = {"duration": 0.3}
    grid = {"gains.lam": [100.0, 200.0], "mass_scale": [0.7, 1.3]}
    assert exo.sweep(base, grid, client=client).equals(exo.sweep(base, grid))


def test_missing_dask_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(ImportError, match=r'pip install "exo-rehab\[dask\]"'):
        exo.simulate_batch(CONFIGS[:1], client=object())
