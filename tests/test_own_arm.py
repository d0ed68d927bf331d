"""Bring your own arm (issue 11, "Shown by"): on the project's own description files — a 1-joint
elbow exoskeleton, a 4-joint desk arm with a gripper (outside the chain, or locked), one 5-joint
arm of a bilateral tree and a 7-joint arm — every ``for_arm`` controller tracks a multisine
inside the joint limits for 10 s at 1 kHz, on the nominal plant and on one 20 % heavier; the
paper's gains on a light arm raise ``exo.StabilityWarning``; stability margins by joint name;
range violations and hard stops; ``exo run --urdf`` end to end."""

from __future__ import annotations

import json
import subprocess
import sys
import warnings
from pathlib import Path

import exo
import numpy as np
import pytest
from own_arms import ARMS, DATA, FIT, RMS_TARGET, load


def _cases() -> list:
    # Every pair meets the target: the fit caps the PID's velocity, position and integral loops
    # one gain at a time and keeps the RBFNN-DOB's Ξ Λ where Λ is capped (docs/own-arm.md §4).
    return [
        pytest.param(arm_name, controller, id=f"{arm_name}-{controller}")
        for arm_name in sorted(ARMS)
        for controller in sorted(FIT)
    ]


@pytest.mark.parametrize(("arm_name", "controller"), _cases())
def test_every_fitted_controller_tracks_inside_the_limits_nominal_and_20_percent_heavier(
    arm_name, controller
):
    arm = load(arm_name)
    ref = exo.trajectory.within_limits(arm)
    effort = arm.params()["effort"]
    for plant_name, plant in (("nominal", arm), ("x1.2", arm.with_mass_scale(1.2))):
        ctrl = FIT[controller](arm, dt=1e-3)
        with warnings.catch_warnings():
            warnings.simplefilter("error", exo.StabilityWarning)  # fitted gains never warn
            res = exo.simulate(plant, ctrl, ref, duration=10.0, dt=1e-3, disturbance="none")
        what = f"{arm_name} / {plant_name} / {controller}"
        rms = res.rms_error()
        print(f"{what}: RMS {dict(zip(arm.joint_names, np.round(rms, 6)))}")
        assert res.status == "ok" and len(res.t) == 10_000, (what, res.reason)
        assert np.all(rms < RMS_TARGET), (what, dict(zip(arm.joint_names, rms)))
        # The controller never asked for more than the effort limits, nor left the joint range.
        assert np.all(np.max(np.abs(res.tau_raw), axis=0) <= effort), (what, res.max_abs_torque(), effort)
        assert not res.left_range and res.limit_violations == {}, (what, res.limit_violations)


@pytest.mark.parametrize("arm_name", sorted(ARMS))
def test_a_callable_reference_runs_on_every_joint_count_as_the_same_trajectory(arm_name):
    """A Python callable t -> (q_d, qd_d, qdd_d) of (n,) arrays is a reference for an arm of any
    joint count, and the run equals the one with the same motion as a built-in trajectory; a
    callable returning arrays of another length is refused naming the plant's (n,)."""
    arm = load(arm_name)
    n = arm.n_joints
    p = arm.params()
    mid = (p["lower"] + p["upper"]) / 2
    freq = np.linspace(0.3, 0.9, n)
    w = 2 * np.pi * freq
    # Within half of each velocity limit (simulate refuses a reference that leaves one).
    amp = np.minimum(0.1 * (p["upper"] - p["lower"]), 0.5 * p["velocity"] / w)

    def motion(t: float):
        return mid + amp * np.sin(w * t), amp * w * np.cos(w * t), -amp * w**2 * np.sin(w * t)

    ctrl = exo.PidController.for_arm(arm, 1e-3)
    builtin = exo.simulate(
        arm, ctrl, exo.trajectory.multisine(mid, amp, freq), duration=0.3, disturbance=None
    )
    called = exo.simulate(arm, ctrl, motion, duration=0.3, disturbance=None)
    assert builtin.ok and called.ok
    assert called.q.shape == (300, n)
    np.testing.assert_allclose(called.q_ref, builtin.q_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(called.q, builtin.q, rtol=0, atol=1e-9)
    with pytest.raises(exo.ValidationError, match=rf"three arrays of shape \({n},\)"):
        exo.simulate(arm, ctrl, lambda t: (np.zeros(n + 1),) * 3, duration=0.01, disturbance=None)


@pytest.mark.parametrize("arm_name", sorted(ARMS))
def test_fitted_gains_keep_every_margin_at_least_two_by_joint_name(arm_name):
    arm = load(arm_name)
    for build in FIT.values():
        ctrl = build(arm, dt=1e-3)
        report = exo.check_stability(ctrl, arm, 1e-3)
        assert list(report.joints) == arm.joint_names
        assert report.stable and report.unstable == []
        assert all(m.margin >= 2 * (1 - 1e-6) and m.stable for m in report.joints.values()), report
        assert report.worst.joint in arm.joint_names
        if not isinstance(ctrl, exo.ComputedTorqueController):  # no rate through the model
            assert report.coupled_margin >= report.worst.margin * (1 - 1e-9), report
        # The fitted values are per joint and show in the controller's gains.
        for v in ctrl.gains.values():
            assert np.ndim(v) == 0 or np.shape(v) == (arm.n_joints,)


def test_paper_gains_on_a_light_arm_raise_a_stability_warning_naming_the_joints():
    arm = load("desk_arm")
    report = exo.check_stability(exo.RbfnnDobController(arm), arm, 1e-3)
    assert not report.stable
    bad = [m.joint for m in report.unstable]
    assert bad and set(bad) <= set(arm.joint_names)
    ref = exo.trajectory.within_limits(arm)
    with pytest.warns(exo.StabilityWarning, match=bad[0]) as caught:
        exo.simulate(arm, "rbfnn_dob", ref, duration=0.05, disturbance="none")
    assert issubclass(exo.StabilityWarning, UserWarning)
    message = str(caught[0].message)
    assert all(name in message for name in bad) and "joint 3" not in message


def test_the_default_arm_with_the_paper_gains_warns_about_its_wrist_only():
    arm = exo.ArmModel()
    report = exo.check_stability(exo.RbfnnDobController(arm), arm, 1e-3)
    # docs/own-arm.md §3: 2.74, 1.12, 0.93, 0.52 at 1 kHz; 5.48, 2.24, 1.87, 1.04 at 2 kHz.
    np.testing.assert_allclose(list(report.margins.values()), [2.74, 1.12, 0.93, 0.52], atol=0.01)
    assert [m.joint for m in report.unstable] == ["EP", "WY"]
    assert report.coupled_margin == pytest.approx(0.518, abs=1e-3)  # the wrist's mode
    assert "coupled 0.518" in str(report)
    assert exo.check_stability(exo.RbfnnDobController(arm), arm, 5e-4).stable


def test_check_stability_refuses_bad_arguments_naming_them():
    arm = exo.ArmModel()
    with pytest.raises(exo.ValidationError, match="controller: expected an exo built-in controller"):
        exo.check_stability(object(), arm, 1e-3)
    with pytest.raises(exo.ValidationError, match=r"dt: expected a number > 0"):
        exo.check_stability(exo.PidController(arm), arm, 0.0)
    with pytest.raises(exo.ValidationError, match=r"controller: .*4 joints.*7 joints|7 joints.*4 joints"):
        exo.check_stability(exo.PidController(arm), load("arm7"), 1e-3)
    with pytest.raises(exo.ValidationError, match="k_l: for_arm fits the gains"):
        exo.RbfnnDobController.for_arm(arm, k_l=1.0)
    with pytest.raises(exo.ValidationError, match="dt: expected a number > 0"):
        exo.PidController.for_arm(arm, dt=-1.0)
    with pytest.raises(exo.ValidationError, match="'pid_paper' has no gains fitted"):
        exo.fitted_controller("pid_paper", arm)


def test_limit_violations_by_joint_name_and_hard_stops_keep_the_joint_near_its_limit():
    arm = load("elbow_exo")
    p = arm.params()
    (name,) = arm.joint_names
    beyond = exo.trajectory.hold([p["upper"][0] + 0.3])  # a set-point 0.3 rad past the upper limit
    ctrl = exo.ComputedTorqueController.for_arm(arm)
    # check_reference=False: the reference is past the limit on purpose (simulate refuses it).
    free = exo.simulate(
        arm, ctrl, beyond, duration=2.0, disturbance="none", q0=[p["upper"][0] - 0.2], check_reference=False
    )
    assert free.status == "ok" and free.left_range
    v = free.limit_violations[name]
    assert v.joint == name and v.steps > 0 and v.max_excursion > 0.25 and 0 < v.first_time < 2.0
    assert name in free.summary() and "left its range" in free.summary()
    stopped = exo.simulate(
        arm,
        ctrl,
        beyond,
        duration=2.0,
        disturbance="none",
        q0=[p["upper"][0] - 0.2],
        hard_stops=True,
        check_reference=False,
    )
    assert stopped.left_range  # it rests in the stop, a little past the limit
    assert stopped.limit_violations[name].max_excursion < 0.05 < v.max_excursion
    inside = exo.simulate(arm, ctrl, exo.trajectory.within_limits(arm), duration=1.0, disturbance="none")
    assert not inside.left_range and inside.limit_violations == {}
    with_stops = exo.simulate(
        arm,
        ctrl,
        exo.trajectory.within_limits(arm),
        duration=1.0,
        disturbance="none",
        hard_stops=exo.HardStops(),
    )
    np.testing.assert_array_equal(inside.q, with_stops.q)  # inside the range the plant is unchanged
    with pytest.raises(exo.ValidationError, match="hard_stops: expected step_fraction finite in"):
        exo.simulate(
            arm, ctrl, beyond, duration=0.01, hard_stops={"step_fraction": 2.0}, check_reference=False
        )
    with pytest.raises(exo.ValidationError, match="hard_stops: unknown key"):
        exo.simulate(arm, ctrl, beyond, duration=0.01, hard_stops={"stiffness": 2.0}, check_reference=False)
    with pytest.raises(exo.ValidationError, match="hard_stops: expected False, True"):
        exo.simulate(arm, ctrl, beyond, duration=0.01, hard_stops="yes", check_reference=False)


def exo_run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [sys.executable, "-m", "exo", "run", "--quiet", *args], capture_output=True, text=True, timeout=300
    )


def test_exo_run_urdf_end_to_end_writes_figures_and_summary_by_joint_name(tmp_path):
    out = tmp_path / "run"
    r = exo_run(
        "--urdf", str(DATA / "bilateral_exo.urdf"), "--base-link", "torso", "--tip-link", "left_handle",
        "--controller", "rbfnn_dob", "--duration", "2", "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    arm = load("bilateral_left")
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["joints"] == arm.joint_names
    assert list(summary["stability_margins"]) == arm.joint_names
    assert summary["left_range"] is False and summary["limit_violations"] == {}
    assert max(summary["rms_error_rad"]) < RMS_TARGET
    assert {"tracking.png", "torque.png", "tracking.svg"} <= set(summary["figures"])
    assert all((out / f).stat().st_size > 0 for f in summary["figures"])
    assert "warning:" not in r.stdout and "Warning" not in r.stderr
    assert all(name in r.stdout for name in arm.joint_names)


def test_exo_run_urdf_with_a_reference_csv_named_by_joint(tmp_path):
    arm = load("desk_arm")
    t = np.arange(0.0, 2.0 + 1e-9, 0.01)
    p = arm.params()
    mid = (p["lower"] + p["upper"]) / 2
    q = mid + 0.1 * np.sin(2 * np.pi * 0.5 * t)[:, None] * (p["upper"] - p["lower"]) / 2
    csv = tmp_path / "ref.csv"
    rows = [",".join(["time", *arm.joint_names])] + [
        ",".join(f"{x:.9g}" for x in (ti, *qi)) for ti, qi in zip(t, q)
    ]
    csv.write_text("\n".join(rows) + "\n")
    out = tmp_path / "run"
    r = exo_run(
        "--urdf", str(DATA / "desk_arm_gripper.urdf"), "--tip-link", "gripper_link", "--reference", str(csv),
        "--controller", "computed_torque", "--duration", "1.5", "--out", str(out),
    )  # fmt: skip
    assert r.returncode == 0, r.stdout + r.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["joints"] == arm.joint_names


def test_exo_run_exits_non_zero_on_a_diverging_controller_and_on_bad_options(tmp_path):
    # The paper's gains on the light desk arm: every joint past its limit at 1 kHz.
    r = exo_run(
        "--urdf", str(DATA / "desk_arm_gripper.urdf"), "--tip-link", "gripper_link", "--gains", "paper",
        "--controller", "rbfnn_dob", "--duration", "2", "--out", str(tmp_path / "paper"),
    )  # fmt: skip
    assert r.returncode == 3, r.stdout + r.stderr
    summary = json.loads((tmp_path / "paper" / "summary.json").read_text())
    assert summary["status"] in ("diverged", "controller_error") and summary["figures"]
    # exo run reports a StabilityWarning on stdout, with the margins, naming the joints.
    assert "warning: rbfnn_dob: the gains are past" in r.stdout and "wrist_pitch (margin" in r.stdout
    r = exo_run("--scenario", "stroll", "--urdf", str(DATA / "elbow_exo.urdf"), "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "--scenario" in r.stderr and "passive" in r.stderr
    r = exo_run("--tip-link", "hand", "--out", str(tmp_path / "y"))
    assert r.returncode == 2 and "--tip-link" in r.stderr
    r = exo_run(
        "--urdf", str(DATA / "elbow_exo.urdf"), "--controller", "pid_paper", "--out", str(tmp_path / "z")
    )
    assert r.returncode == 2 and "'pid_paper' has no gains fitted" in r.stderr


def test_exo_run_exits_4_when_a_joint_leaves_its_range(tmp_path):
    arm = load("elbow_exo")
    (name,) = arm.joint_names
    upper = arm.params()["upper"][0]
    csv = tmp_path / "past.csv"
    # Up to 2 mrad short of the upper limit in 0.3 s (smoothstep), then held: inside the range,
    # but the fitted PID overshoots it by ≈ 2 mrad (measured 2.3 mrad, from t = 0.27 s).
    t = np.arange(0.0, 1.01, 0.01)
    s = np.clip(t / 0.3, 0.0, 1.0)
    q = upper - 0.5 + 0.498 * s * s * s * (10 - 15 * s + 6 * s * s)
    csv.write_text("t," + name + "\n" + "\n".join(f"{a:.9g},{b:.9g}" for a, b in zip(t, q)) + "\n")
    r = exo_run(
        "--urdf", str(DATA / "elbow_exo.urdf"), "--reference", str(csv), "--controller", "pid",
        "--duration", "1", "--out", str(tmp_path / "past"),
    )  # fmt: skip
    assert r.returncode == 4, r.stdout + r.stderr
    summary = json.loads((tmp_path / "past" / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["left_range"] and name in summary["limit_violations"]
    assert f"{name} left its range" in r.stdout


def test_the_own_arm_guide_python_blocks_run_as_pasted(tmp_path, monkeypatch):
    # docs/own-arm.md: every ```python block, in order, in one namespace, from a directory that
    # holds the repository's tests/data/urdf (the guide's paths are relative to the root).
    import re

    import matplotlib

    matplotlib.use("Agg")
    guide = Path(__file__).resolve().parents[1] / "docs" / "own-arm.md"
    blocks = re.findall(r"^```python\n(.*?)^```", guide.read_text(encoding="utf-8"), flags=re.S | re.M)
    assert len(blocks) >= 5
    (tmp_path / "tests" / "data").mkdir(parents=True)
    (tmp_path / "tests" / "data" / "urdf").symlink_to(DATA)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for k, block in enumerate(blocks):
        exec(compile(block, f"docs/own-arm.md python block {k + 1}", "exec"), namespace)  # noqa: S102
    assert (tmp_path / "left_arm.mcap").is_file() and (tmp_path / "left_tracking.png").is_file()


def test_to_urdf_loads_unchanged_in_mujoco_and_the_loop_tracks_as_in_exo():
    # MuJoCo is a test dependency only (the test extra), not a dependency of exo (docs/own-arm.md §7).
    import mujoco

    for arm_name in ("desk_arm", "arm7", "elbow_exo"):
        arm = load(arm_name)
        model = mujoco.MjModel.from_xml_string(arm.to_urdf())
        assert [model.joint(i).name for i in range(model.njnt)] == arm.joint_names
        p = arm.params()
        np.testing.assert_allclose(model.jnt_range, np.column_stack([p["lower"], p["upper"]]))
        data = mujoco.MjData(model)
        q = (p["lower"] + p["upper"]) / 2 + 0.2
        data.qpos[:] = q
        mujoco.mj_forward(model, data)
        m = np.zeros((model.nv, model.nv))
        mujoco.mj_fullM(model, data, m)
        np.testing.assert_allclose(m, arm.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(data.qfrc_bias, arm.gravity(q), atol=1e-12)  # at rest: gravity only
        dt = model.opt.timestep = 1e-3
        data = mujoco.MjData(model)
        ctrl = exo.RbfnnDobController.for_arm(arm, dt=dt)
        ref = exo.trajectory.within_limits(arm)
        data.qpos[:] = ref.sample(0.0)[0]
        err = []
        for k in range(5000):
            t = k * dt
            q_d, qd_d, qdd_d = ref.sample(t)
            data.qfrc_applied[:] = ctrl.step(t, data.qpos, data.qvel, q_d, qd_d, qdd_d, dt)
            mujoco.mj_step(model, data)
            err.append(data.qpos - ref.sample(t + dt)[0])
        ours = exo.simulate(
            arm, exo.RbfnnDobController.for_arm(arm, dt), ref, duration=5.0, disturbance="none"
        )
        np.testing.assert_allclose(np.sqrt(np.mean(np.square(err), axis=0)), ours.rms_error(), atol=2e-4)
