"""exo.ArmModel: the public API, shapes, the identities of the dynamics, and argument errors."""

from __future__ import annotations

import contextlib

import exo
import numpy as np
import pytest

N = 4


@pytest.fixture(scope="module")
def arm() -> exo.ArmModel:
    return exo.ArmModel()


def states(seed: int, count: int = 20):
    """Random (q, qd, qdd) inside and around the joint ranges."""
    rng = np.random.default_rng(seed)
    for _ in range(count):
        yield rng.uniform(-np.pi, np.pi, N), rng.normal(0.0, 2.0, N), rng.normal(0.0, 5.0, N)


# ----------------------------------------------------------------------------------------------
# API and shapes


def test_default_arm_names_and_size(arm):
    assert arm.joint_names == ["SR", "SP", "EP", "WY"]
    assert arm.n_joints == 4
    assert exo.SUPPORTED_JOINT_COUNTS == (1, 2, 3, 4, 5, 6, 7, 8)
    assert "ArmModel" in repr(arm) and "SR" in repr(arm)


def test_params_keys_and_shapes(arm):
    p = arm.params()
    expected = {
        "origin_xyz": (N, 3),
        "origin_rpy": (N, 3),
        "axis": (N, 3),
        "mass": (N,),
        "com": (N, 3),
        "inertia": (N, 3, 3),
        "lower": (N,),
        "upper": (N,),
        "velocity": (N,),
        "effort": (N,),
        "viscous": (N,),
        "coulomb": (N,),
        "coulomb_velocity": (N,),
        "gravity": (3,),
    }
    assert list(p) == list(expected)
    for key, shape in expected.items():
        assert p[key].shape == shape, key
        assert p[key].dtype == np.float64, key
    np.testing.assert_array_equal(p["gravity"], [0.0, 0.0, -9.81])
    np.testing.assert_allclose(np.linalg.norm(p["axis"], axis=1), 1.0)
    assert np.all(p["lower"] < p["upper"])
    lower, upper = arm.position_limits
    np.testing.assert_array_equal(lower, p["lower"])
    np.testing.assert_array_equal(upper, p["upper"])
    np.testing.assert_array_equal(arm.effort_limits, p["effort"])


def test_output_shapes(arm):
    q, qd, qdd = np.zeros(N), np.ones(N), np.ones(N)
    assert arm.mass_matrix(q).shape == (N, N)
    assert arm.gravity(q).shape == (N,)
    assert arm.coriolis(q, qd).shape == (N,)
    assert arm.coriolis_matrix(q, qd).shape == (N, N)
    assert arm.friction(qd).shape == (N,)
    assert arm.inverse_dynamics(q, qd, qdd).shape == (N,)
    assert arm.forward_dynamics(q, qd, qdd).shape == (N,)
    assert arm.link_poses(q).shape == (N, 4, 4)
    assert isinstance(arm.kinetic_energy(q, qd), float)
    assert isinstance(arm.potential_energy(q), float)


def test_mass_matrix_symmetric_positive_definite(arm):
    for q, _, _ in states(1):
        m = arm.mass_matrix(q)
        np.testing.assert_allclose(m, m.T, rtol=0, atol=1e-15)
        assert np.linalg.eigvalsh(m).min() > 0


def test_coriolis_matrix_times_qd_is_coriolis(arm):
    for q, qd, _ in states(2):
        c = arm.coriolis_matrix(q, qd)
        np.testing.assert_allclose(c @ qd, arm.coriolis(q, qd), rtol=1e-12, atol=1e-12)


def test_mdot_minus_two_c_is_skew(arm):
    """Ṁ − 2C skew-symmetric (eq. (4)); Ṁ by central differences along qd."""
    h = 1e-6
    for q, qd, _ in states(3, 5):
        mdot = (arm.mass_matrix(q + h * qd) - arm.mass_matrix(q - h * qd)) / (2 * h)
        s = mdot - 2 * arm.coriolis_matrix(q, qd)
        np.testing.assert_allclose(s, -s.T, rtol=0, atol=1e-7)


def test_inverse_dynamics_is_sum_of_terms(arm):
    for q, qd, qdd in states(4):
        tau = arm.mass_matrix(q) @ qdd + arm.coriolis(q, qd) + arm.gravity(q) + arm.friction(qd)
        np.testing.assert_allclose(arm.inverse_dynamics(q, qd, qdd), tau, rtol=1e-12, atol=1e-12)


def test_forward_inverse_round_trip(arm):
    for q, qd, qdd in states(5):
        tau = arm.inverse_dynamics(q, qd, qdd)
        np.testing.assert_allclose(arm.forward_dynamics(q, qd, tau), qdd, rtol=1e-9, atol=1e-9)
        back = arm.inverse_dynamics(q, qd, arm.forward_dynamics(q, qd, tau))
        np.testing.assert_allclose(back, tau, rtol=1e-10, atol=1e-10)


def test_friction_law(arm):
    p = arm.params()
    qd = np.array([0.3, -0.02, 1.5, -4.0])
    expected = p["viscous"] * qd + p["coulomb"] * np.tanh(qd / p["coulomb_velocity"])
    np.testing.assert_allclose(arm.friction(qd), expected, rtol=1e-14)


def test_gravity_is_gradient_of_potential(arm):
    h = 1e-6
    for q, _, _ in states(6, 5):
        grad = [
            (arm.potential_energy(q + h * e) - arm.potential_energy(q - h * e)) / (2 * h) for e in np.eye(N)
        ]
        np.testing.assert_allclose(arm.gravity(q), grad, rtol=0, atol=1e-7)


def test_hanging_arm(arm):
    """At q = 0 the arm hangs along −z: SP, EP and WY need no torque; SR holds the exoskeleton
    links, whose centres of mass sit lateral (−y) of the arm, against an adduction torque."""
    g = arm.gravity(np.zeros(N))
    np.testing.assert_allclose(g[1:], 0.0, atol=1e-12)
    p = arm.params()
    # τ_SR = axis · Σ c_i × m_i g with every joint frame at the base origin or straight below it.
    lateral = np.sum(p["mass"] * p["com"][:, 1])
    np.testing.assert_allclose(g[0], -lateral * 9.81, rtol=1e-12)
    assert g[0] > 0
    assert arm.kinetic_energy(np.zeros(N), np.zeros(N)) == 0.0


def test_bigger_subject_is_heavier(arm):
    big = exo.ArmModel(height=1.80, mass=82.0)
    assert big.params()["mass"].sum() > arm.params()["mass"].sum()
    q = np.array([0.3, 0.8, 1.0, 0.1])
    assert np.linalg.norm(big.gravity(q)) > np.linalg.norm(arm.gravity(q))
    assert np.trace(big.mass_matrix(q)) > np.trace(arm.mass_matrix(q))
    # Positional arguments and keywords are the same thing.
    np.testing.assert_array_equal(exo.ArmModel(1.80, 82.0).mass_matrix(q), big.mass_matrix(q))


def test_lists_are_accepted(arm):
    q, qd, qdd = [0.1, 0.2, 0.3, 0.4], [1, 0, -1, 0], [0.5, 0.5, 0.5, 0.5]
    np.testing.assert_array_equal(arm.mass_matrix(q), arm.mass_matrix(np.array(q)))
    np.testing.assert_array_equal(arm.gravity(q), arm.gravity(np.array(q)))
    np.testing.assert_array_equal(arm.coriolis(q, qd), arm.coriolis(np.array(q), np.array(qd, float)))
    np.testing.assert_array_equal(
        arm.inverse_dynamics(q, qd, qdd), arm.inverse_dynamics(*(np.array(x, float) for x in (q, qd, qdd)))
    )
    # Tuples and integer arrays too.
    np.testing.assert_array_equal(arm.gravity(tuple(q)), arm.gravity(np.array(q)))
    np.testing.assert_array_equal(arm.coriolis(q, np.array(qd)), arm.coriolis(q, np.array(qd, float)))


def test_with_mass_scale(arm):
    q = np.array([0.3, 0.8, 1.0, 0.1])
    heavy = arm.with_mass_scale(1.2)
    np.testing.assert_allclose(heavy.mass_matrix(q), 1.2 * arm.mass_matrix(q), rtol=1e-12)
    np.testing.assert_allclose(heavy.gravity(q), 1.2 * arm.gravity(q), rtol=1e-12)


def test_from_params_round_trip(arm):
    copy = exo.ArmModel.from_params(arm.joint_names, arm.params())
    for key, value in arm.params().items():
        np.testing.assert_array_equal(copy.params()[key], value, err_msg=key)
    # Lists work as parameters too.
    listed = {k: v.tolist() for k, v in arm.params().items()}
    q = np.array([0.3, 0.8, 1.0, 0.1])
    np.testing.assert_array_equal(
        exo.ArmModel.from_params(tuple(arm.joint_names), listed).mass_matrix(q), arm.mass_matrix(q)
    )


# ----------------------------------------------------------------------------------------------
# Errors: exo.ExoError and ValueError, message names the argument and what was given


@contextlib.contextmanager
def raises(parts: str):
    """An ``exo.ValidationError`` (an ``ExoError`` and a ``ValueError``) whose message contains
    every ``|``-separated part of ``parts``."""
    with pytest.raises(exo.ExoError) as info:
        yield info
    err = info.value
    assert isinstance(err, ValueError), type(err)
    assert isinstance(err, exo.ValidationError), type(err)
    for part in parts.split("|"):
        assert part in str(err), (part, str(err))


@pytest.mark.parametrize(
    ("call", "parts"),
    [
        (lambda a: a.mass_matrix([0.0, 0.0, 0.0]), "q|(4,)|(3,)"),
        (lambda a: a.mass_matrix(np.zeros((4, 1))), "q|(4,)|(4, 1)"),
        (lambda a: a.mass_matrix(np.zeros(5)), "q|(5,)"),
        (lambda a: a.gravity(0.0), "q|(4,)"),
        (lambda a: a.coriolis(np.zeros(4), np.zeros(3)), "qd|(3,)"),
        (lambda a: a.coriolis_matrix(np.zeros(4), np.zeros(2)), "qd|(2,)"),
        (lambda a: a.inverse_dynamics(np.zeros(4), np.zeros(4), [1, 2, 3]), "qdd|(3,)"),
        (lambda a: a.forward_dynamics(np.zeros(4), np.zeros(4), np.zeros(6)), "tau|(6,)"),
        (lambda a: a.friction(np.zeros(3)), "qd|(3,)"),
        (lambda a: a.kinetic_energy(np.zeros(4), np.zeros(3)), "qd|(3,)"),
        (lambda a: a.link_poses(np.zeros(2)), "q|(2,)"),
    ],
)
def test_wrong_shape(arm, call, parts):
    with raises(parts):
        call(arm)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite(arm, bad):
    q = np.array([0.0, bad, 0.0, 0.0])
    with raises("q|finite|index 1"):
        arm.mass_matrix(q)
    with raises("qd|finite"):
        arm.coriolis(np.zeros(N), q)
    with raises("tau|finite"):
        arm.forward_dynamics(np.zeros(N), np.zeros(N), q)
    with raises("qdd|finite"):
        arm.inverse_dynamics(np.zeros(N), np.zeros(N), q)


def test_strings(arm):
    # A bare string is refused quoting it (it is neither an array nor a number).
    with raises("q|shape (4,)|got '0000'"):
        arm.mass_matrix("0000")
    with raises("qd|list"):
        arm.coriolis(np.zeros(N), ["a", "b", "c", "d"])


@pytest.mark.parametrize(
    ("kwargs", "parts"),
    [
        ({"height": 0.0}, "height|> 0|0.0"),
        ({"height": -1.75}, "height|> 0|-1.75"),
        ({"mass": 0}, "mass|> 0|0"),
        ({"mass": -75.0}, "mass|> 0|-75.0"),
        ({"height": np.nan}, "height|finite|nan"),
        ({"mass": np.inf}, "mass|finite|inf"),
        ({"height": "tall"}, "height|str|'tall'"),
        ({"mass": None}, "mass|NoneType"),
        ({"height": True}, "height|True"),
        ({"height": 5.0}, "height|1–2.3 m|anthropometric|5.0"),
        ({"height": 0.5}, "height|1–2.3 m|0.5"),
        ({"mass": 300.0}, "mass|25–250 kg|300.0"),
        ({"mass": 10.0}, "mass|25–250 kg|10.0"),
    ],
)
def test_default_arm_arguments(kwargs, parts):
    with raises(parts):
        exo.ArmModel(**kwargs)


def test_default_arm_unknown_keyword_is_pythons_signature_error():
    # A real signature: Python itself names the argument (no hand-made keyword check).
    with pytest.raises(TypeError, match="weight"):
        exo.ArmModel(weight=80.0)


@pytest.mark.parametrize(("height", "mass"), [(1.0, 25.0), (2.3, 250.0), (1.2, 30.0)])
def test_default_arm_accepts_the_anthropometric_range(height, mass):
    assert exo.ArmModel(height=height, mass=mass).n_joints == 4


def test_with_mass_scale_rejects_non_positive(arm):
    with raises("scale|> 0|-1"):
        arm.with_mass_scale(-1)
    with raises("scale|> 0|0"):
        arm.with_mass_scale(0)


def test_from_params_three_joints_is_a_three_joint_arm(arm):
    p = arm.params()
    three = {k: (v if k == "gravity" else v[:3]) for k, v in p.items()}
    sub = exo.ArmModel.from_params(["SR", "SP", "EP"], three)
    assert sub.n_joints == 3 and sub.joint_names == ["SR", "SP", "EP"]
    assert sub.mass_matrix(np.zeros(3)).shape == (3, 3)


def test_from_params_nine_joints_is_model_error(arm):
    p = arm.params()
    nine = {k: (v if k == "gravity" else np.concatenate([v, v, v[:1]])) for k, v in p.items()}
    with pytest.raises(exo.ModelError) as info:
        exo.ArmModel.from_params([f"j{i}" for i in range(9)], nine)
    message = str(info.value)
    assert "9 revolute joints" in message
    assert "SUPPORTED_JOINT_COUNTS" in message
    assert isinstance(info.value, ValueError)


def test_from_params_bad_values(arm):
    p = arm.params()
    with raises('unknown key|"foo"|origin_xyz'):
        exo.ArmModel.from_params(arm.joint_names, {**p, "foo": 1.0})
    missing = {k: v for k, v in p.items() if k != "mass"}
    with raises("missing key|mass"):
        exo.ArmModel.from_params(arm.joint_names, missing)
    with raises("inertia|(4, 3, 3)"):
        exo.ArmModel.from_params(arm.joint_names, {**p, "inertia": np.zeros((4, 3))})
    mass = p["mass"].copy()
    mass[1] = -1.0
    with pytest.raises(exo.ModelError, match='joint "SP".*mass'):
        exo.ArmModel.from_params(arm.joint_names, {**p, "mass": mass})
    lower = p["lower"].copy()
    lower[2] = p["upper"][2]
    with pytest.raises(exo.ModelError, match='joint "EP".*position limits'):
        exo.ArmModel.from_params(arm.joint_names, {**p, "lower": lower})
    com = p["com"].copy()
    com[0, 0] = np.nan
    with raises('params["com"]|finite|NaN'):
        exo.ArmModel.from_params(arm.joint_names, {**p, "com": com})
