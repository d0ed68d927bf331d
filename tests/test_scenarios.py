"""exo.scenarios: every scenario runs with every built-in controller, the proposed controller
(rbfnn_dob) stays bounded on the four rehabilitation modes over their full duration, and each
scenario's reference and human-torque model are what docs/scenarios.md says."""

from __future__ import annotations

import dataclasses

import exo
import numpy as np
import pytest

REHAB = ("passive", "active_assisted", "resistive", "task_specific")


@pytest.fixture(scope="module")
def arm() -> exo.ArmModel:
    return exo.ArmModel()


def test_registry_has_the_four_modes_and_periodic() -> None:
    assert set(REHAB) | {"periodic"} <= set(exo.scenarios.SCENARIOS)
    for name in REHAB:
        s = exo.scenarios.get(name)
        assert s.name == name and s.title and s.meaning and s.duration > 0


@pytest.mark.parametrize("name", REHAB)
def test_references_stay_inside_the_limits_and_start_at_rest(name: str, arm) -> None:
    s = exo.scenarios.get(name)
    ref = s.reference(arm)
    exo.trajectory.check_limits(ref, arm, s.duration, dt=0.005)
    _, qd0, _ = ref.sample(0.0)
    np.testing.assert_allclose(qd0, 0.0, atol=1e-12)  # the plant starts at rest on the reference


@pytest.mark.parametrize("name", REHAB)
@pytest.mark.parametrize("controller", list(exo.BUILTIN_CONTROLLERS))
def test_every_scenario_runs_with_every_controller(name: str, controller: str, arm) -> None:
    res = exo.scenarios.get(name).run(exo.make_controller(controller, arm), arm, duration=1.0)
    assert res.meta["scenario"] == name
    assert res.status in ("ok", "diverged")  # the paper's PID may diverge (docs/paper-notes.md, 9)
    assert np.all(np.isfinite(res.tau))
    assert np.all(np.abs(res.tau) <= arm.effort_limits + 1e-9)
    if controller != "pid_paper":
        assert res.ok, res.summary()


@pytest.mark.parametrize("name", REHAB)
def test_proposed_controller_stays_bounded_over_the_full_scenario(name: str, arm) -> None:
    s = exo.scenarios.get(name)
    res = s.run(exo.make_controller("rbfnn_dob", arm), arm)
    print(f"\n{name}: {res.summary()}")
    assert res.ok, res.summary()
    assert res.t[-1] == pytest.approx(s.duration - res.dt)
    # Bounded: RMS error below 0.02 rad per joint (measured ≤ 0.008 rad, the wrist), weights bounded.
    assert np.all(res.rms_error() < 0.02)
    assert np.all(np.isfinite(res.weight_norm)) and res.weight_norm.max() < 1e3


def test_human_torque_models_are_the_documented_ones(arm) -> None:
    q = np.array([0.3, 0.5, 1.0, 0.0])
    qd = np.array([0.2, -0.4, 0.6, 0.1])
    passive = exo.disturbance.passive()
    want = (
        -np.array(exo.disturbance.PASSIVE_STIFFNESS) * (q - exo.disturbance.REST_POSTURE)
        - np.array(exo.disturbance.PASSIVE_DAMPING) * qd
    )
    np.testing.assert_allclose(passive.torque(0.0, q, qd), want, atol=1e-12)
    res = exo.disturbance.resistive()
    assert np.all(res.torque(0.0, q, qd) * qd < 0)  # opposes every moving joint
    s = exo.scenarios.get("passive")
    d = s.disturbance(arm, s.reference(arm))
    paper = exo.disturbance.paper()
    np.testing.assert_allclose(d.torque(1.0, q, qd), want + paper.torque(1.0, q, qd), atol=1e-12)
    # Active-assisted: 30 % of the nominal inverse dynamics 0.2 s late, plus passive, minus F_ext.
    s = exo.scenarios.get("active_assisted")
    ref = s.reference(arm)
    d = s.disturbance(arm, ref)
    r = ref.sample(1.5 - exo.scenarios.ASSIST_DELAY)
    expected = (
        exo.scenarios.ASSIST_FRACTION * arm.inverse_dynamics(*r)
        + want
        + exo.disturbance.paper_external().torque(1.5, q, qd)
    )
    np.testing.assert_allclose(d.torque(1.5, q, qd), expected, atol=1e-10)


def test_simulate_accepts_disturbance_objects_and_scenario_checks_limits(arm) -> None:
    ctrl = exo.make_controller("pid_tuned", arm)
    ref = exo.trajectory.hold([0.3, 0.5, 1.0, 0.0])
    a = exo.simulate(arm, ctrl, ref, duration=0.3, disturbance=exo.disturbance.paper())
    b = exo.simulate(arm, ctrl, ref, duration=0.3, disturbance="paper")
    np.testing.assert_array_equal(a.q, b.q)
    assert a.meta["disturbance"] == "paper"
    bad = dataclasses.replace(
        exo.scenarios.get("passive"), reference=lambda nominal: exo.trajectory.hold([0.0, 0.0, 3.0, 0.0])
    )
    with pytest.raises(exo.ValidationError, match="joint EP"):
        bad.run(ctrl, arm, duration=0.1)
    with pytest.raises(exo.ValidationError, match="reference"):
        exo.disturbance.active_assisted(arm, lambda t: t)


def test_replace_takes_a_trajectory_or_a_factory(arm) -> None:
    hold = exo.trajectory.hold([0.3, 0.5, 1.0, 0.0])
    by_traj = exo.scenarios.get("periodic").replace(reference=hold, duration=0.1)
    by_factory = exo.scenarios.get("periodic").replace(reference=lambda nominal: hold, duration=0.1)
    assert by_traj.reference(arm) is hold and by_factory.reference(arm) is hold
    a = by_traj.run(exo.make_controller("pid", arm), arm)
    b = by_factory.run(exo.make_controller("pid", arm), arm)
    np.testing.assert_array_equal(a.q, b.q)
