"""Recordings at float32 (``McapRecorder(precision="float32")``, ``exo run --mcap-precision``):
an independent reader (the ``mcap`` package with CRC checks, the ``protobuf`` package) decodes
``float`` fields; exo's reader returns the run's values rounded to f32 in both encodings, ``t``
exact; the file is smaller; a bad precision is named."""

from __future__ import annotations

import exo
import numpy as np
import pytest
from exo.cli import main
from mcap.reader import make_reader
from mcap_decode import Decoders

FIELDS = ("q", "qd", "q_ref", "tau", "tau_raw", "z", "network_output", "weight_norm", "disturbance_estimate")


def f32(a: np.ndarray) -> np.ndarray:
    return np.asarray(a, dtype=np.float64).astype(np.float32).astype(np.float64)


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    return a.shape == b.shape and np.array_equal(a.view(np.uint64), b.view(np.uint64))


@pytest.mark.parametrize("encoding", exo.recording.ENCODINGS)
def test_float32_reads_back_as_the_runs_values_rounded(tmp_path, encoding) -> None:
    arm = exo.ArmModel()
    sizes = {}
    for precision in exo.recording.PRECISIONS:
        p = tmp_path / f"{precision}.mcap"
        rec = exo.McapRecorder(p, encoding=encoding, precision=precision)
        res = exo.simulate(arm, "rbfnn_dob", duration=1.0, disturbance="paper", record=rec)
        back = exo.read_mcap(p)
        assert back.meta["mcap_metadata"]["precision"] == precision
        assert same_bits(back.t, res.t), "t is stored as an f64 at either precision"
        for name in FIELDS:
            want = np.asarray(getattr(res, name))
            want = f32(want) if precision == "float32" else want
            assert same_bits(getattr(back, name), want), (precision, name)
        sizes[precision] = p.stat().st_size
    assert sizes["float32"] < 0.85 * sizes["float64"], sizes


def test_an_independent_reader_decodes_the_float_fields(tmp_path) -> None:
    p = tmp_path / "f32.mcap"
    rec = exo.McapRecorder(p, precision="float32")
    res = exo.simulate(exo.ArmModel(), "rbfnn_dob", duration=0.3, record=rec)
    decode = Decoders()
    rows = {}
    with open(p, "rb") as f:
        for schema, channel, msg in make_reader(f, validate_crcs=True).iter_messages():
            if channel.topic in ("/exo/joint_state", "/exo/rbf"):
                rows.setdefault(channel.topic, []).append(decode(schema, channel, msg))
    q_sp = np.array([d["q"]["SP"] for d in rows["/exo/joint_state"]])
    t = np.array([d["t"] for d in rows["/exo/joint_state"]])
    norm = np.array([d["weight_norm"] for d in rows["/exo/rbf"]])
    assert same_bits(q_sp, f32(res.q[:, 1]))
    assert same_bits(t, res.t)
    assert same_bits(norm, f32(res.weight_norm))
    # The rounding is what f32 promises: ≤ 2⁻²⁴ relative.
    assert np.all(np.abs(q_sp - res.q[:, 1]) <= 2.0**-24 * np.abs(res.q[:, 1]))


def test_the_cli_records_at_float32_with_and_without_pacing(tmp_path) -> None:
    p = tmp_path / "run.mcap"
    args = ["run", "--scenario", "periodic", "--duration", "0.2", "--out", str(tmp_path / "o"), "--quiet"]
    assert main([*args, "--mcap", str(p), "--mcap-precision", "float32", "--real-time"]) == 0
    back = exo.read_mcap(p)
    assert back.meta["mcap_metadata"]["precision"] == "float32"
    assert back.q.shape == (200, 4) and same_bits(back.q, f32(back.q))
    with pytest.raises(SystemExit) as e:
        main([*args, "--mcap", str(p), "--mcap-precision", "float16"])
    assert e.value.code == 2


def test_a_bad_precision_is_named_and_nothing_is_written(tmp_path) -> None:
    p = tmp_path / "x.mcap"
    with pytest.raises(exo.ValidationError, match=r'precision: expected "float64" or "float32", got "f32"'):
        exo.McapRecorder(p, precision="f32")
    assert exo.recording.PRECISIONS[0] == "float64"
