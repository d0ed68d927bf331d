"""exo.assess and `exo check` (issue 29): margins through the hardware that the simulation
confirms, and a verdict that is a promise.

* The loop model's margin is where the simulated loop really turns unstable: on a one-joint arm
  without gravity, PID gains at 0.8 × the margin through the hardware settle and at 1.25 × they
  do not (the hardware's dynamics in the run are exo-core's own models, not the loop model).
* Gains fitted without the hardware can be past the limit through it; gains fitted through it
  keep the margin ≥ 2 there, the RBF network's adaptive loop included.
* For every lab arm, controller and hardware preset assessed, ``runs`` is never given with a run
  that diverged, left a range or over-sped, and a ``fails`` names its reason.
"""

from __future__ import annotations

import dataclasses
import json

import exo
import exo.cli
import lab_arms
import numpy as np
import pytest
from exo.assess import VERDICT_EXIT_CODES, VERDICTS

#: A horizontal one-joint arm (axis along gravity: no gravity torque), 0.02 kg·m², no friction.
ONE_JOINT = """<robot name="turntable">
  <link name="base"/>
  <joint name="yaw" type="revolute"><parent link="base"/><child link="plate"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" velocity="20" effort="50"/></joint>
  <link name="plate"><inertial><origin xyz="0.05 0 0"/><mass value="2"/>
    <inertia ixx="0.01" iyy="0.01" izz="0.015" ixy="0" ixz="0" iyz="0"/></inertial></link>
</robot>
"""

#: Hardware whose loop effects are linear (no quantisation, no noise): one sample of actuator
#: delay, an alpha-beta tracker at 200 Hz and a 500 Hz current loop.
LINEAR_HW = exo.Hardware(
    estimator=exo.hardware.alpha_beta(200.0),
    actuator=exo.Actuator(delay=1, current_loop_hz=500.0),
)


def _final_swing(arm, ctrl, q0) -> float:
    """|q| over the last second of a 4 s hold of 0 from ``q0`` (rad), through LINEAR_HW."""
    ref = exo.trajectory.hold(np.zeros(1))
    res = exo.simulate(arm, ctrl, ref, duration=4.0, dt=1e-3, disturbance="none", hardware=LINEAR_HW, q0=q0)
    if res.status != "ok":
        return float("inf")
    return float(np.max(np.abs(res.q[-1000:, 0])))


@pytest.mark.parametrize("kind", ["pd", "pid"])
def test_the_margin_through_the_hardware_is_where_the_run_turns_unstable(kind):
    arm = exo.ArmModel.from_urdf(ONE_JOINT)
    base = exo.PidController.for_arm(arm, 1e-3).gains
    gains = {k: np.asarray(v, float) for k, v in base.items()}
    if kind == "pd":
        gains["ki"] = np.zeros(1)
    ctrl = exo.PidController(arm, **gains)
    margin = exo.check_stability(ctrl, arm, 1e-3, hardware=LINEAR_HW).worst.margin
    ideal = exo.check_stability(ctrl, arm, 1e-3).worst.margin
    assert 0.05 < margin < ideal, (margin, ideal)
    # Scale the gains around the limit: the margin is a factor on all of them (velocity loop)
    # or on the stiffness / integral alone; scaling all is below the smallest of those.
    report = exo._core.hardware_margins(ctrl._inner, arm._inner, 1e-3, LINEAR_HW._inner)
    velocity = float(report["velocity"][0])
    q0 = np.array([0.05])
    below = exo.PidController(arm, **{k: v * 0.8 * velocity for k, v in gains.items()})
    above = exo.PidController(arm, **{k: v * 1.25 * velocity for k, v in gains.items()})
    if float(report["margins"][0]) == velocity:
        assert _final_swing(arm, below, q0) < 1e-3
    # Past the limit the loop does not settle (it grows until the torque saturates, a limit cycle).
    assert _final_swing(arm, above, q0) > 0.1 * q0[0]


def test_gains_fitted_through_the_hardware_keep_their_margin_there():
    arm = lab_arms.load("desk4")
    for cls in (exo.RbfnnDobController, exo.PidController, exo.ComputedTorqueController):
        plain = cls.for_arm(arm, 1e-3)
        fitted = cls.for_arm(arm, 1e-3, hardware="typical")
        through = exo.check_stability(fitted, arm, 1e-3, hardware="typical")
        assert min(through.margins.values()) >= 2.0 * (1 - 1e-3), (cls.__name__, through)
        before = exo.check_stability(plain, arm, 1e-3, hardware="typical")
        assert min(before.margins.values()) < min(through.margins.values()), cls.__name__
        # Ideal hardware: bitwise the plain fit.
        same = cls.for_arm(arm, 1e-3, hardware="ideal")
        for k, v in plain.gains.items():
            np.testing.assert_array_equal(np.asarray(same.gains[k]), np.asarray(v))
        ripple = [m.torque_ripple for m in through.joints.values()]
        assert all(r is not None and 0.0 < r < np.inf for r in ripple), ripple


def test_the_network_margin_is_where_the_adaptive_loop_turns_unstable():
    """The RBFNN-DOB's weights (eq. (59)) are a leaky integral of z in the loop (exo-core
    ``RbfnnDobLoop``): on the desk arm through typical hardware the fit keeps that loop's margin
    ≥ 2 and the runs complete on the nominal and ±20 % plants; the same gains with a learning
    rate 3× faster are past the network's limit (< 1) and the run diverges."""
    arm = lab_arms.load("desk4")
    typical = exo.hardware.typical()
    fitted = exo.RbfnnDobController.for_arm(arm, 1e-3, hardware=typical)
    gains = {k: np.asarray(v, float) if not np.isscalar(v) else v for k, v in fitted.gains.items()}
    fast = exo.RbfnnDobController(arm, **{**gains, "xi": gains["xi"] * 3.0})
    network = {
        name: exo._core.hardware_margins(c._inner, arm._inner, 1e-3, typical._inner)["network"]
        for name, c in (("fitted", fitted), ("fast", fast))
    }
    assert np.all(network["fitted"] >= 2.0 * (1 - 1e-6)), network
    assert np.any(network["fast"] < 1.0), network
    ref = exo.trajectory.within_limits(arm)
    for scale in (1.0, 0.8, 1.2):
        plant = arm.with_mass_scale(scale)
        res = exo.simulate(plant, fitted, ref, duration=10.0, disturbance="none", hardware=typical)
        assert res.status == "ok", (scale, res.reason)
    res = exo.simulate(arm, fast, ref, duration=10.0, disturbance="none", hardware=typical)
    assert res.status == "diverged", res.status


def _check_promise(a: exo.Assessment) -> None:
    assert a.verdict in VERDICTS
    first = next(iter(a.controllers.values()))
    assert VERDICTS.index(a.verdict) >= VERDICTS.index(first.verdict)
    for c in a.controllers.values():
        for r in c.runs:
            bad = r.status not in ("ok", "not_run") or not r.passed
            if bad:
                assert c.verdict == "fails", (c.name, r)
                assert any(r.name in reason for reason in c.reasons), (c.reasons, r)
        if c.verdict == "runs":
            assert all(r.status == "ok" and r.passed and not r.problems for r in c.runs), c.runs
            assert all(m >= 2.0 * (1 - 1e-3) for m in c.margins.values()), c.margins
        if c.verdict != "runs":
            assert c.reasons, c.name


@pytest.mark.parametrize("name", ["desk4", "coupled5", "wrist3"])
@pytest.mark.parametrize("hardware", [None, "typical"])
def test_a_runs_verdict_is_confirmed_by_every_run(name, hardware):
    a = exo.assess(lab_arms.load(name), hardware=hardware)
    _check_promise(a)
    assert set(a.controllers) == {"rbfnn_dob", "pid"}
    for c in a.controllers.values():
        names = [r.name for r in c.runs]
        assert names[:3] == ["nominal", "mass ×0.8", "mass ×1.2"]
        assert sum(n.startswith("scenario ") for n in names) == len(exo.batch.SCENARIO_RUNS)
        # typical() has no random part: a seed would repeat the nominal run, and none is run.
        assert not any(n.startswith("hardware seed") for n in names), names


def test_noisy_hardware_is_confirmed_on_every_seed():
    typical = exo.hardware.typical()
    noisy = dataclasses.replace(typical, sensor=dataclasses.replace(typical.sensor, noise=1e-4))
    a = exo.assess(lab_arms.load("wrist3"), controller="pid", hardware=noisy, seeds=3)
    _check_promise(a)
    runs = {r.name: r for r in a.controllers["pid"].runs}
    assert {"hardware seed 1", "hardware seed 2"} <= set(runs)
    # The noise is drawn from the seed: the runs differ from the nominal one.
    assert runs["hardware seed 1"].rms != runs["nominal"].rms


def test_gimbal_lock_inside_the_ranges_is_named():
    a = exo.assess(lab_arms.load("gimbal4"), controller="pid")
    assert a.singular_postures, a.min_eigenvalue
    assert any("near-singular" in r for r in a.arm_reasons)
    assert a.verdict != "runs"
    _check_promise(a)


def test_a_controller_that_cannot_hold_the_arm_fails_with_its_reason():
    arm = lab_arms.load("planar2")
    weak = exo.PidController(arm, kp=[0.5, 0.5], ki=[0.0, 0.0], kd=[0.05, 0.05])
    a = exo.assess(arm, controller=weak)
    assert a.verdict in ("fails", "marginal")
    assert a.reasons
    _check_promise(a)


def test_exo_check_writes_its_report_and_exits_with_the_verdict(tmp_path):
    path = tmp_path / "desk4.urdf"
    path.write_text(lab_arms.urdf("desk4", lab_arms.DESK4))
    out = tmp_path / "check"
    rc = exo.cli.main(["check", "--urdf", str(path), "--hardware", "typical", "--out", str(out)])
    data = json.loads((out / "report.json").read_text())
    assert rc == VERDICT_EXIT_CODES[data["verdict"]]
    assert (out / "report.md").read_text().startswith("# exo check")
    assert (out / "assessment.png").stat().st_size > 10_000
    assert set(data["controllers"]) == {"rbfnn_dob", "pid"}
    hw = tmp_path / "hw.json"
    hw.write_text(json.dumps({"estimator": {"name": "low_pass", "param": 150.0}, "actuator": {"delay": 2}}))
    rc2 = exo.cli.main(
        ["check", "--urdf", str(path), "--hardware", str(hw), "--controller", "pid", "--out", str(out)]
    )
    assert rc2 in VERDICT_EXIT_CODES.values()
    assert exo.cli.main(["check", "--urdf", str(path), "--hardware", str(tmp_path / "none.json")]) == 2


def test_exo_check_assesses_a_gains_file(tmp_path):
    path = tmp_path / "planar2.urdf"
    path.write_text(lab_arms.urdf("planar2", lab_arms.PLANAR2))
    arm = exo.ArmModel.from_urdf(path)
    ctrl = exo.PidController.for_arm(arm, 1e-3)
    gains = tmp_path / "gains.json"
    exo.gain_sets.write_gains_file(gains, controller="pid", gains=ctrl.gains, arm=arm, dt=1e-3)
    out = tmp_path / "check"
    rc = exo.cli.main(["check", "--urdf", str(path), "--gains", str(gains), "--out", str(out)])
    data = json.loads((out / "report.json").read_text())
    assert rc == VERDICT_EXIT_CODES[data["verdict"]]
    first = next(iter(data["controllers"].values()))
    assert first["gains"]["kp"] == pytest.approx(list(ctrl.gains["kp"]))
