"""Issue 10, item 9: the Rust example a device engineer runs first —
``cargo run -p exo-sim --example record -- ARM.urdf OUT.mcap`` — writes an MCAP that an independent
reader (the ``mcap`` package, CRCs checked) reads, with every topic a Python-recorded run of the
same controller has."""

from __future__ import annotations

import subprocess
from pathlib import Path

import exo
import numpy as np
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parent.parent


def topics(path: Path) -> dict[str, int]:
    counts: dict[str, int] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, validate_crcs=True)
        for _schema, channel, _message in reader.iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def test_record_example_writes_a_log_an_independent_reader_reads(tmp_path):
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(exo.ArmModel().to_urdf())
    out = tmp_path / "run.mcap"
    proc = subprocess.run(
        ["cargo", "run", "--quiet", "-p", "exo-sim", "--example", "record", "--", str(urdf), str(out), "1.0"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 0, proc.stderr
    assert "1000 steps, status ok" in proc.stdout

    example = topics(out)
    py_log = tmp_path / "python.mcap"
    arm = exo.ArmModel.from_urdf(urdf)  # the same arm as the example's, through the same URDF
    exo.simulate(arm, exo.RbfnnDobController(arm), duration=1.0, disturbance="paper", record=py_log)
    python = topics(py_log)
    assert set(python) <= set(example), set(python) - set(example)
    for topic in ("/exo/joint_state", "/exo/rbf"):
        assert example[topic] == 1000, topic

    # exo's own reader gives the same run as the same simulation from Python.
    log = exo.read_mcap(out)
    res = exo.read_mcap(py_log)
    assert log.status == "ok" and len(log.t) == 1000
    assert log.joint_names == ["SR", "SP", "EP", "WY"]
    # Same run to rounding (the example is built in the dev profile, the extension in release;
    # measured: at most a few ulp on 2 % of the samples after 1 s).
    np.testing.assert_allclose(log.q, res.q, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(log.tau, res.tau, rtol=1e-9, atol=1e-9)


def test_record_example_refuses_a_wrong_arm_with_a_message(tmp_path):
    urdf = tmp_path / "one.urdf"
    urdf.write_text((ROOT / "tests" / "data" / "urdf" / "elbow_exo.urdf").read_text())
    proc = subprocess.run(
        [
            "cargo",
            "run",
            "--quiet",
            "-p",
            "exo-sim",
            "--example",
            "record",
            "--",
            str(urdf),
            str(tmp_path / "x.mcap"),
        ],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert proc.returncode == 2
    assert "expected 4" in proc.stderr and "4 joints" in proc.stderr
