"""exo.disturbance: argument validation (messages name the argument), combinations, and the
models run inside exo.simulate exactly as the equivalent Python callable."""

from __future__ import annotations

import exo
import numpy as np
import pytest

D = exo.disturbance


@pytest.fixture(scope="module")
def arm() -> exo.ArmModel:
    return exo.ArmModel()


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: D.passive(stiffness=-1.0), "stiffness"),
        (lambda: D.passive(damping=[0.1, 0.2]), "damping"),
        (lambda: D.passive(rest=[0.0, np.nan, 0.0, 0.0]), "rest"),
        (lambda: D.resistive(friction=-0.5), "friction"),
        (lambda: D.resistive(speed=0.0), "speed"),
        (lambda: D.sum(), "at least one"),
        (lambda: D.sum(D.paper(), "paper"), r"parts\[1\]"),
        (lambda: D.scaled(D.paper(), float("inf")), "factor"),
        (lambda: D.fourier([1.0, 2.0], cos=[[1.0, 2.0, 3.0]]), "cos: expected an \\(2, K\\)"),
        (lambda: D.fourier([1.0], sin=[[0.0] * 5]), r"K ≤ 4"),
        (lambda: D.fourier([0.0], frequency=-1.0), "frequency"),
        (lambda: D.fourier([np.inf]), "mean"),
        (lambda: D.passive_for_arm("arm"), "arm: expected an exo.ArmModel"),
    ],
)
def test_bad_arguments_name_the_argument(build, match: str) -> None:
    with pytest.raises(exo.ValidationError, match=match):
        build()


def test_active_assisted_validates(arm) -> None:
    ref = exo.trajectory.hold([0.3, 0.5, 1.0, 0.0])
    with pytest.raises(exo.ValidationError, match="delay"):
        D.active_assisted(arm, ref, 0.3, -0.1)
    with pytest.raises(exo.ValidationError, match="fraction"):
        D.active_assisted(arm, ref, -0.3, 0.1)
    with pytest.raises(exo.ValidationError, match="nominal"):
        D.active_assisted("arm", ref)


def test_sum_and_scaled(arm) -> None:
    q, qd = np.array([0.3, 0.5, 1.0, 0.0]), np.array([0.1, -0.2, 0.3, 0.4])
    parts = [D.passive(), D.resistive(), D.paper_interaction(), D.paper_external()]
    total = D.scaled(D.sum(*parts), 2.0)
    want = 2.0 * sum(p.torque(0.7, q, qd) for p in parts)
    np.testing.assert_allclose(total.torque(0.7, q, qd), want, atol=1e-12)
    np.testing.assert_allclose(
        D.paper().torque(0.7, q, qd),
        D.paper_interaction().torque(0.7, q, qd) + D.paper_external().torque(0.7, q, qd),
        atol=1e-12,
    )
    np.testing.assert_array_equal(D.none().torque(0.7, q, qd), 0.0)


def test_builtin_model_equals_the_python_callable_in_simulate(arm) -> None:
    d = D.sum(D.passive(), D.resistive())
    ref = exo.trajectory.min_jerk([0.2, 0.3, 0.5, 0.0], [0.4, 0.9, 1.2, 0.1], 0.0, 0.5)
    ctrl = exo.make_controller("pid_tuned", arm)
    a = exo.simulate(arm, ctrl, ref, duration=0.5, disturbance=d)
    b = exo.simulate(arm, ctrl, ref, duration=0.5, disturbance=lambda t, q, qd: d.torque(t, q, qd))
    np.testing.assert_allclose(a.q, b.q, atol=1e-12)
    np.testing.assert_allclose(a.disturbance_true, b.disturbance_true, atol=1e-12)


def test_fourier_is_the_papers_external_disturbance_in_series_form(arm) -> None:
    # eq. (74) rewritten with cos² t = (1 + cos 2t)/2 and cos t sin 2t = (sin t + sin 3t)/2.
    series = D.fourier(
        mean=[0.0, -1.0, 0.0, 0.0],
        cos=[[-1.5, 0, 0], [-1.8, -1.0, 0], [0, 0, 0], [0, 0, -0.5]],
        sin=[[0, -1.0, 0], [0, 0, 0], [-2.0, 0, 0.5], [0, -1.2, 0]],
        frequency=1 / (2 * np.pi),
    )
    q = np.zeros(4)
    for t in np.linspace(-2.0, 9.0, 57):
        assert np.allclose(series.torque(t, q, q), D.paper_external().torque(t, q, q), atol=1e-12)
    # The cycled paper F_ext on the default arm, scaled per joint by s_i (1 at SP).
    ext = D.external_for_arm(arm).torque(0.8, q, q)
    paper = D.paper_external().torque(0.8, q, q)
    assert ext[1] == pytest.approx(paper[1], rel=1e-12) and abs(ext[3]) < abs(paper[3])


def test_patients_for_an_arm_scale_the_default_shoulder_by_inertia_and_effort(arm) -> None:
    """On the default arm, SP keeps the default shoulder's numbers; a lighter arm gets a weaker
    patient on the joints its inertia sets; a motor a tenth as strong caps the patient there."""
    n = arm.n_joints
    p = arm.params()
    rest = p["lower"] + D.HUMAN_REST_FRACTION * (p["upper"] - p["lower"])
    zero = np.zeros(n)
    passive = D.passive_for_arm(arm)
    assert np.allclose(passive.torque(0.0, rest, zero), 0.0)
    unit = np.eye(n)[1]
    assert passive.torque(0.0, rest + unit, zero)[1] == pytest.approx(-D.PASSIVE_STIFFNESS[1])
    assert passive.torque(0.0, rest, unit)[1] == pytest.approx(-D.PASSIVE_DAMPING[1])
    fast = np.full(n, 10.0)
    light = arm.with_mass_scale(0.5)
    r, r_light = (
        D.resistive_for_arm(arm).torque(0, zero, fast),
        D.resistive_for_arm(light).torque(0, zero, fast),
    )
    assert r[1] == pytest.approx(-(10 * D.RESISTIVE_DAMPING[1] + D.RESISTIVE_FRICTION[1] * np.tanh(100)))
    assert np.allclose(r_light[1:], 0.5 * r[1:])
    weak = dict(p)
    weak["effort"] = p["effort"] * np.array([1.0, 0.1, 1.0, 1.0])
    r_weak = D.resistive_for_arm(exo.ArmModel.from_params(arm.joint_names, weak)).torque(0, zero, fast)
    assert r_weak[1] == pytest.approx(0.1 * r[1]) and np.allclose(r_weak[2:], r[2:])


def test_messages_say_which_joint_by_name_or_by_index(arm) -> None:
    """With an arm (active_assisted's nominal) the joint is named; a model built from bare arrays
    has no names, so its messages give the 0-based index rather than a bare "joint i"."""
    with pytest.raises(exo.ValidationError, match=r"fraction: .* got -1(\.0)? at joint EP$"):
        D.active_assisted(arm, exo.trajectory.periodic(), fraction=[0.1, 0.1, -1.0, 0.1])
    with pytest.raises(exo.ValidationError, match=r"stiffness: .* at index 1 \(0-based joint order\)$"):
        D.passive(stiffness=[1.0, -1.0, 1.0, 1.0])
    with pytest.raises(exo.ValidationError, match=r"friction: .* at index 2 \(0-based joint order\)$"):
        D.resistive(friction=[0.0, 0.0, -1.0, 0.0])
