"""Issue 10, item 9: the Rust example a device engineer runs first —
``cargo run -p exo-sim --example record -- ARM.urdf OUT.mcap`` — writes an MCAP that an independent
reader (the ``mcap`` package, CRCs checked) reads, with every topic a Python-recorded run of the
same controller has. (Run here as ``cargo run --example record``, the same example, so that it is the
README's ``cargo test --workspace`` build: see ``cargo_example.py``.)"""

from __future__ import annotations

import subprocess
from pathlib import Path

import exo
import numpy as np
import pytest
from cargo_example import cargo_example
from mcap.reader import make_reader

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data" / "urdf"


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
        [*cargo_example("record"), "--", str(urdf), str(out), "1.0"],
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


def record(urdf: Path, out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    """The example on ``urdf`` (the one build serves every joint count)."""
    return subprocess.run(
        [*cargo_example("record"), "--", str(urdf), str(out), *extra],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.mark.parametrize(("name", "joints"), [("elbow_exo.urdf", 1), ("arm7_rpy.urdf", 7)])
def test_record_example_takes_the_joint_count_from_the_file(tmp_path, name, joints):
    """Issue 30: the same build records a 1- and a 7-joint arm (fitted gains, a sine in each
    joint's range, a passive patient); the independent reader finds every topic of a 4-joint log."""
    out = tmp_path / "run.mcap"
    proc = record(DATA / name, out, "0.5")
    assert proc.returncode == 0, proc.stderr
    assert f"{joints} joints, 500 steps, status ok" in proc.stdout
    found = topics(out)
    four = tmp_path / "four.mcap"
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(exo.ArmModel().to_urdf())
    assert record(urdf, four, "0.01").returncode == 0
    assert set(found) == set(topics(four)), set(topics(four)) ^ set(found)
    for topic in ("/exo/joint_state", "/exo/rbf"):
        assert found[topic] == 500, topic
    log = exo.read_mcap(out)
    assert log.status == "ok" and log.q.shape == (500, joints)
    assert log.joint_names == exo.ArmModel.from_urdf(DATA / name).joint_names
    md = log.meta["mcap_metadata"]
    assert md["gains"] == "fitted" and md["reference"] == "sine" and md["joints"] == str(joints)
    assert np.isfinite(log.tau).all() and np.abs(log.error).max() < 0.5


def chain_urdf(joints: int) -> str:
    """A serial chain of ``joints`` revolute joints about y, 0.2 m apart, 1 kg links."""
    links = ['<link name="l0"/>']
    for k in range(1, joints + 1):
        links.append(
            f'<joint name="j{k}" type="revolute"><parent link="l{k - 1}"/><child link="l{k}"/>'
            f'<origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>'
            f'<limit lower="-1" upper="1" velocity="2" effort="50"/></joint>'
            f'<link name="l{k}"><inertial><origin xyz="0 0 0.1" rpy="0 0 0"/><mass value="1"/>'
            f'<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.001"/></inertial></link>'
        )
    return '<?xml version="1.0"?><robot name="chain">' + "".join(links) + "</robot>"


def test_record_example_refuses_a_joint_count_it_does_not_hold_with_a_message(tmp_path):
    urdf = tmp_path / "nine.urdf"
    urdf.write_text(chain_urdf(9))
    proc = record(urdf, tmp_path / "x.mcap")
    assert proc.returncode == 2
    assert "9 revolute joints" in proc.stderr and "1 to 8" in proc.stderr and "j9" in proc.stderr
    assert not (tmp_path / "x.mcap").exists()
