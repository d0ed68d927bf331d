"""The controllers against independent numpy re-implementations of the paper's equations.

The proposed controller (eq. (58)) with the σ-modified weight law (59) and the disturbance observer
(50)–(54) with the corrected sign of eq. (54) (docs/paper-notes.md, errata 1–3 and 6–7), the PID
baseline (paper §4 and the pole-placement tuning) and computed torque, plus argument validation.

Tolerances: the re-implementations use the same formulas as the documentation, evaluated in float64
with the same M(q) (exo's own ``mass_matrix``/``inverse_dynamics``, tested against Pinocchio in
test_model.py). They differ from the Rust code only in rounding (summation order, ``exp`` of a
different libm), i.e. a few ulp per operation; over two or five steps that stays below 1e-14
relative, so 1e-12 relative (1e-10 for multi-step states) leaves a wide margin while still catching
any wrong term, sign, factor (e.g. a 2 in the Gaussian) or off-by-one-step ordering, all of which
change the results at the 1e-3 level or more.
"""

from __future__ import annotations

import json
import math

import exo
import numpy as np
import pytest

DT = 1e-3
Q_MID = np.array([0.55, 0.85, 1.25, -0.10])  # middle of the periodic reference (rad)


@pytest.fixture(scope="module")
def arm() -> exo.ArmModel:
    return exo.ArmModel()


# --------------------------------------------------------------------------------------------
# A numpy re-implementation of the proposed controller, written from the paper and the notes.
# --------------------------------------------------------------------------------------------


class NumpyRbfnnDob:
    """Eq. (58) with the weight law (59) and the observer (50)–(54), forward Euler over dt.

    τ_c = ω̂ᵀΦ(x) − Q̂ − Ω − K_l α z, e = q − q_d, z = Λe + ė, Ω = M_k(q)(Λė − q̈_d),
    M_k = diag(M(q)) of the nominal model, Φ_i = exp(−‖x − c_i‖²/σ_i²), τ_c clamped at the
    nominal effort limits (the default ``saturate=True``);
    then ω̂ ← ω̂ + dt·(−Ξ(Φ (αz)ᵀ + σ ω̂)) and D̂ ← D̂ + dt·(−K M_k⁻¹(−ω̂ᵀΦ + τ_c + Q̂)),
    Q̂ = D̂ + K q̇, with D̂ = −K q̇ on the first step (Q̂(0) = 0).

    With ``delay_compensation`` d > 0: the law (not the observer) acts on the state predicted d
    steps ahead, q̈ = (τ_j + Q̂ − ω̂ᵀΦ_prev)/M_k for each torque τ_j still in flight (oldest first,
    zero at the start; ω̂ᵀΦ_prev the previous step's network output), q ← q + dt q̇ + dt²/2 q̈,
    q̇ ← q̇ + dt q̈, against the reference's Taylor expansion over d·dt; the observer takes the
    measured q̇ and the torque applied in the period, the oldest in flight.
    """

    def __init__(
        self, arm, centers, widths, lam=200.0, k_obs=4.0, k_l=3.2, alpha=1.0, xi=1.5, sigma=0.55, inputs="q",
        saturate=True, delay_compensation=0, **_ignored,
    ):  # fmt: skip
        self.arm = arm
        self.c = np.array(centers, dtype=float)
        self.s = np.array(widths, dtype=float)

        def g(v):
            return np.broadcast_to(np.asarray(v, dtype=float), (4,)).copy()

        self.lam, self.k, self.kl, self.alpha, self.xi = g(lam), g(k_obs), g(k_l), g(alpha), g(xi)
        self.sigma = float(sigma)
        self.inputs = inputs
        self.saturate = saturate
        self.limit = arm.effort_limits
        self.w = np.zeros((self.c.shape[0], 4))
        self.d_hat: np.ndarray | None = None  # None = not initialised (Q̂(0) = 0)
        self.q_hat = np.zeros(4)
        self.in_flight = [np.zeros(4) for _ in range(delay_compensation)]
        self.net = np.zeros(4)

    def phi(self, x):
        d2 = np.sum((x[None, :] - self.c) ** 2, axis=1)
        return np.exp(-d2 / self.s**2)

    def step(self, q, qd, q_ref, qd_ref, qdd_ref, dt):
        mk = np.diag(self.arm.mass_matrix(q))
        q_hat = np.zeros(4) if self.d_hat is None else self.d_hat + self.k * qd
        measured_qd = qd
        if self.in_flight:
            for tau_j in self.in_flight:
                qdd = (tau_j + q_hat - self.net) / mk
                q, qd = q + dt * qd + 0.5 * dt**2 * qdd, qd + dt * qdd
            h = dt * len(self.in_flight)
            q_ref, qd_ref = q_ref + h * qd_ref + 0.5 * h**2 * qdd_ref, qd_ref + h * qdd_ref
        e = q - q_ref
        ed = qd - qd_ref
        z = self.lam * e + ed
        az = self.alpha * z
        x = {"q": q, "q_qd": np.concatenate([q, qd]), "e_ed": np.concatenate([e, ed])}[self.inputs]
        phi = self.phi(x)
        net = self.w.T @ phi
        if self.d_hat is None:
            self.d_hat = -self.k * measured_qd
        omega = mk * (self.lam * ed - qdd_ref)
        tau = net - q_hat - omega - self.kl * az
        if self.saturate:
            tau = np.clip(tau, -self.limit, self.limit)
        # eq. (53) with the applied torque, then eq. (59)
        applied = self.in_flight[0] if self.in_flight else tau
        self.d_hat = self.d_hat + dt * (-self.k / mk * (-net + applied + q_hat))
        if self.in_flight:
            self.in_flight = self.in_flight[1:] + [tau]
        self.net = net
        self.w = self.w + dt * (-self.xi[None, :] * (np.outer(phi, az) + self.sigma * self.w))
        self.q_hat = q_hat
        return tau


def _state(seed: int, scale: float = 1.0):
    """A reproducible state and reference near the middle of the workspace, nonzero error."""
    rng = np.random.default_rng(seed)
    q_ref = Q_MID + 0.2 * rng.standard_normal(4)
    qd_ref = 0.5 * rng.standard_normal(4)
    qdd_ref = 2.0 * rng.standard_normal(4)
    q = q_ref + scale * 0.01 * rng.standard_normal(4)
    qd = qd_ref + scale * 0.2 * rng.standard_normal(4)
    return q, qd, q_ref, qd_ref, qdd_ref


def _close(actual, expected, rtol):
    """Relative comparison; the absolute floor is rtol × the array's largest magnitude (entries far
    below it, e.g. Φ_i ≈ e⁻²⁰ of a distant unit, are then compared on the array's scale)."""
    expected = np.asarray(expected)
    floor = rtol * max(float(np.max(np.abs(expected))), 1e-300)
    np.testing.assert_allclose(actual, expected, rtol=rtol, atol=floor)


def test_paper_gain_constants_are_the_defaults(arm):
    assert exo.PAPER_GAINS == {"lam": 200.0, "k_obs": 4.0, "k_l": 3.2, "alpha": 1.0, "xi": 1.5, "sigma": 0.55}
    g = exo.RbfnnDobController(arm).gains
    for key, value in exo.PAPER_GAINS.items():
        np.testing.assert_array_equal(g[key], np.full(4, value) if key != "sigma" else value)


def test_default_network_shape_and_initial_state(arm):
    ctrl = exo.RbfnnDobController(arm)
    c, w = ctrl.centers, ctrl.widths
    assert c.shape == (128, 4) and w.shape == (128,)
    assert np.all(w > 0) and np.all(np.isfinite(c))
    # Default layout is documented as spread over the joint position limits (reading 5).
    lo, hi = arm.position_limits
    assert np.all(c >= lo) and np.all(c <= hi)
    assert len({tuple(r) for r in c}) == 128  # distinct centres
    np.testing.assert_array_equal(ctrl.weights, np.zeros((128, 4)))  # weights start at zero
    np.testing.assert_array_equal(ctrl.disturbance_estimate, np.zeros(4))


def test_first_step_is_eq58_with_zero_network_and_zero_estimate(arm):
    """Step 1: ω̂ = 0 and Q̂(0) = 0, so τ = clamp(−Ω − K_l α z)."""
    ctrl = exo.RbfnnDobController(arm)
    q_ref, qd_ref, qdd_ref = Q_MID, np.array([0.3, -0.2, 0.5, 0.1]), np.array([1.0, -2.0, 0.5, 3.0])
    # Errors of a few mrad on SR/SP/EP, 50 mrad on the wrist: K_l z there is 32 N·m > 10 N·m (saturates).
    q = q_ref + np.array([0.005, -0.01, 0.008, 0.05])
    qd = qd_ref + np.array([0.1, 0.2, -0.3, 0.4])
    tau = ctrl.step(0.0, q, qd, q_ref, qd_ref, qdd_ref, DT)

    e, ed = q - q_ref, qd - qd_ref
    z = 200.0 * e + ed
    mk = np.diag(arm.mass_matrix(q))
    omega = mk * (200.0 * ed - qdd_ref)
    raw = -omega - 3.2 * 1.0 * z
    expected = np.clip(raw, -arm.effort_limits, arm.effort_limits)
    _close(tau, expected, 1e-12)
    # The state is chosen so that the test exercises both branches of the clamp.
    assert np.any(np.abs(raw) > arm.effort_limits) and np.any(np.abs(raw) < arm.effort_limits)
    np.testing.assert_allclose(ctrl.z, z, rtol=1e-12, atol=1e-12 * np.abs(z).max())
    np.testing.assert_array_equal(ctrl.disturbance_estimate, np.zeros(4))  # Q̂ of step 1 is Q̂(0) = 0


def test_two_steps_match_numpy_reimplementation(arm):
    """Step 1 → ω̂ by eq. (59) and D̂ by eq. (53); step 2 uses both: torque, weights, Q̂ to 1e-10."""
    ctrl = exo.RbfnnDobController(arm)
    ref = NumpyRbfnnDob(arm, ctrl.centers, ctrl.widths)

    s1 = _state(2, scale=0.3)
    tau1 = ctrl.step(0.0, *s1, DT)
    tau1_np = ref.step(*s1, DT)
    _close(tau1, tau1_np, 1e-12)

    # Weights after step 1, written out explicitly from eq. (59) with ω̂(0) = 0.
    q1, qd1, q_ref1, qd_ref1, _ = s1
    z1 = 200.0 * (q1 - q_ref1) + (qd1 - qd_ref1)
    phi1 = np.exp(-np.sum((q1 - ctrl.centers) ** 2, axis=1) / ctrl.widths**2)
    w1 = DT * (-1.5 * (np.outer(phi1, 1.0 * z1) + 0.55 * 0.0))
    _close(ctrl.weights, w1, 1e-12)
    _close(ref.w, w1, 1e-12)
    assert np.abs(w1).max() > 1e-4  # the update is not trivially zero

    # Step 2 from another state: network output ω̂₁ᵀΦ(q₂) ≠ 0 and Q̂ = D̂₁ + K q̇₂ ≠ 0.
    s2 = _state(3, scale=0.3)
    tau2 = ctrl.step(DT, *s2, DT)
    tau2_np = ref.step(*s2, DT)
    qd2 = s2[1]
    mk1 = np.diag(arm.mass_matrix(q1))
    d_hat1 = -4.0 * qd1 + DT * (-4.0 / mk1 * (0.0 + tau1_np + 0.0))
    q_hat2 = d_hat1 + 4.0 * qd2
    np.testing.assert_allclose(ref.q_hat, q_hat2, rtol=1e-14, atol=1e-14)  # sanity of the reference
    _close(ctrl.disturbance_estimate, q_hat2, 1e-10)
    assert np.abs(q_hat2).max() > 1e-3
    _close(tau2, tau2_np, 1e-10)
    _close(ctrl.weights, ref.w, 1e-10)


@pytest.mark.parametrize(
    "kwargs, scale",
    [
        ({}, 0.5),
        (
            {"lam": [150.0, 200.0, 250.0, 100.0], "k_obs": [3.0, 4.0, 5.0, 2.0], "xi": [1.0, 2.0, 0.5, 1.5]},
            0.5,
        ),
        ({"inputs": "q_qd", "sigma": 0.1}, 0.5),
        ({"inputs": "e_ed", "alpha": [1.0, 0.5, 2.0, 1.0], "k_l": 5.0}, 0.5),
        ({}, 5.0),
        ({"saturate": False}, 5.0),
        ({"delay_compensation": 1}, 0.5),
        ({"delay_compensation": 3, "inputs": "q_qd", "k_obs": [3.0, 4.0, 5.0, 2.0]}, 0.5),
    ],
    ids=["paper", "per_joint", "q_qd", "e_ed", "saturating", "no_saturation", "delay_1", "delay_3"],
)
def test_five_steps_match_numpy_reimplementation(arm, kwargs, scale):
    """Five consecutive steps (every state carried over) for several gain/input settings.

    With ``scale=5`` the errors (≈ 0.05 rad, 1 rad/s) drive some joints past the effort limits: with
    ``saturate=True`` the torque is clamped *and the observer is fed the clamped torque* (erratum 2),
    with ``saturate=False`` neither; the re-implementation follows each.
    """
    ctrl = exo.RbfnnDobController(arm, **kwargs)
    ref = NumpyRbfnnDob(arm, ctrl.centers, ctrl.widths, **kwargs)
    beyond = 0
    for k in range(5):
        s = _state(10 + k, scale=scale)
        tau = ctrl.step(k * DT, *s, DT)
        tau_np = ref.step(*s, DT)
        _close(tau, tau_np, 1e-10)
        _close(ctrl.weights, ref.w, 1e-10)
        _close(ctrl.disturbance_estimate, ref.q_hat, 1e-10)
        beyond += int(np.sum(np.abs(tau) >= arm.effort_limits * (1 - 1e-12)))
    if scale > 1:
        assert beyond > 0  # the saturation branch was exercised
    elif "delay_compensation" not in kwargs:
        # (The random, unrelated states of consecutive steps make a prediction from the torques
        # in flight meet large jumps, so the delayed settings may saturate: not checked there.)
        assert beyond == 0


def test_delay_compensation_is_read_back_and_recorded(arm, tmp_path):
    """The controller says which d it predicts across, inside a safety layer too, and a recording's
    metadata keeps it beside the gains."""
    assert exo.RbfnnDobController(arm).delay_compensation == 0
    ctrl = exo.RbfnnDobController(arm, gains="tuned", delay_compensation=2)
    assert ctrl.delay_compensation == 2
    assert exo.SafetyLayer(ctrl, arm)._inner.delay_compensation == 2
    assert exo.PidController(arm)._inner.delay_compensation is None
    path = tmp_path / "d.mcap"
    exo.simulate(arm, ctrl, duration=0.05, record=path)
    config = json.loads(exo.read_mcap(path).meta["mcap_metadata"]["config"])
    assert config["controller"]["delay_compensation"] == 2


def test_custom_centers_and_widths_are_used(arm):
    rng = np.random.default_rng(7)
    centers = Q_MID + 0.3 * rng.standard_normal((128, 4))
    widths = 0.5 + rng.random(128)
    ctrl = exo.RbfnnDobController(arm, centers=centers, widths=widths)
    np.testing.assert_array_equal(ctrl.centers, centers)
    np.testing.assert_array_equal(ctrl.widths, widths)
    # ... and used in the computation (Φ of eq. (22) with these centres and widths).
    ref = NumpyRbfnnDob(arm, centers, widths)
    for k in range(3):
        s = _state(20 + k, scale=0.3)
        _close(ctrl.step(k * DT, *s, DT), ref.step(*s, DT), 1e-10)
    _close(ctrl.weights, ref.w, 1e-10)

    scalar = exo.RbfnnDobController(arm, widths=0.7)
    np.testing.assert_array_equal(scalar.widths, np.full(128, 0.7))
    # Centres alone: the default widths are kept.
    only_c = exo.RbfnnDobController(arm, centers=centers)
    np.testing.assert_array_equal(only_c.centers, centers)
    np.testing.assert_array_equal(only_c.widths, exo.RbfnnDobController(arm).widths)


@pytest.mark.parametrize("inputs", ["q_qd", "e_ed"])
def test_eight_input_networks(arm, inputs):
    ctrl = exo.RbfnnDobController(arm, inputs=inputs)
    assert ctrl.centers.shape == (128, 8)
    assert ctrl.widths.shape == (128,)
    assert ctrl.weights.shape == (128, 4)
    with pytest.raises(exo.ValidationError, match="centers"):
        exo.RbfnnDobController(arm, inputs=inputs, centers=np.zeros((128, 4)))
    custom = np.linspace(-1, 1, 128 * 8).reshape(128, 8)
    np.testing.assert_array_equal(exo.RbfnnDobController(arm, inputs=inputs, centers=custom).centers, custom)


def test_default_e_ed_box_is_centred_on_zero_error(arm):
    # Documented box for 'e_ed': e ∈ ±(q_hi − q_lo)/4, ė ∈ ±v/4.
    c = exo.RbfnnDobController(arm, inputs="e_ed").centers
    lo, hi = arm.position_limits
    v = arm.params()["velocity"]
    bound = np.concatenate([(hi - lo) / 4, v / 4])
    assert np.all(np.abs(c) <= bound + 1e-12)


@pytest.mark.parametrize(
    "centers, widths, name",
    [
        (np.zeros((64, 4)), None, "centers"),
        (np.zeros((128, 3)), None, "centers"),
        (np.zeros(128 * 4), None, "centers"),
        (np.full((128, 4), np.nan), None, "centers"),
        ("abc", None, "centers"),
        (None, np.ones(64), "widths"),
        (None, -np.ones(128), "widths"),
        (None, 0.0, "widths"),
        (None, np.full(128, np.nan), "widths"),
    ],
)
def test_bad_centers_or_widths(arm, centers, widths, name):
    with pytest.raises(exo.ValidationError, match=name):
        exo.RbfnnDobController(arm, centers=centers, widths=widths)


def test_gains_scalar_or_per_joint(arm):
    per_joint = [10.0, 20.0, 30.0, 40.0]
    ctrl = exo.RbfnnDobController(
        arm,
        lam=per_joint,
        k_obs=2.0,
        k_l=np.array([1.0, 2.0, 3.0, 4.0]),
        alpha=0.5,
        xi=(1, 2, 3, 4),
        sigma=0.1,
    )
    g = ctrl.gains
    np.testing.assert_array_equal(g["lam"], per_joint)
    np.testing.assert_array_equal(g["k_obs"], np.full(4, 2.0))
    np.testing.assert_array_equal(g["k_l"], [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(g["alpha"], np.full(4, 0.5))
    np.testing.assert_array_equal(g["xi"], [1.0, 2.0, 3.0, 4.0])
    assert g["sigma"] == 0.1
    # sigma = 0 (no leakage) is allowed, documented "0 disables the leakage".
    assert exo.RbfnnDobController(arm, sigma=0.0).gains["sigma"] == 0.0


@pytest.mark.parametrize("name", ["lam", "k_obs", "k_l", "alpha", "xi"])
@pytest.mark.parametrize(
    "value",
    [-1.0, 0.0, math.nan, math.inf, [1.0, 2.0, 3.0], [1.0, -2.0, 3.0, 4.0], "abc", np.ones((2, 4))],
    ids=["negative", "zero", "nan", "inf", "shape3", "negative_entry", "string", "shape2x4"],
)
def test_bad_rbfnn_gain_names_the_gain(arm, name, value):
    with pytest.raises(exo.ValidationError, match=rf"\b{name}\b"):
        exo.RbfnnDobController(arm, **{name: value})


@pytest.mark.parametrize("value", [-0.1, math.nan, "abc", True])
def test_bad_sigma(arm, value):
    with pytest.raises(exo.ValidationError, match="sigma"):
        exo.RbfnnDobController(arm, sigma=value)


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"inputs": "qd"}, "inputs"),
        ({"inputs": 3}, "inputs"),
        ({"observer_sign": "minus"}, "observer_sign"),
        ({"use_rbf": 1}, "use_rbf"),
        ({"use_observer": "yes"}, "use_observer"),
        ({"saturate": None}, "saturate"),
        ({"delay_compensation": -1}, "delay_compensation"),
        ({"delay_compensation": 1.0}, "delay_compensation"),
        ({"delay_compensation": True}, "delay_compensation"),
        ({"delay_compensation": exo.hardware.MAX_DELAY_SAMPLES + 1}, "delay_compensation"),
    ],
)
def test_bad_rbfnn_options(arm, kwargs, name):
    with pytest.raises(exo.ValidationError, match=name):
        exo.RbfnnDobController(arm, **kwargs)


@pytest.mark.parametrize("name", ["lamda", "gamma"])
def test_unknown_rbfnn_keyword_is_pythons_signature_error(arm, name):
    with pytest.raises(TypeError, match=name):
        exo.RbfnnDobController(arm, **{name: 1.0})


def test_nominal_must_be_an_arm_model():
    with pytest.raises(exo.ValidationError, match="nominal"):
        exo.RbfnnDobController("arm")
    with pytest.raises(exo.ValidationError, match="nominal"):
        exo.ComputedTorqueController(None)
    with pytest.raises(exo.ValidationError, match="nominal"):
        exo.PidController.tuned(42)


def test_reset_zeroes_weights_and_estimate(arm):
    ctrl = exo.RbfnnDobController(arm)
    first = ctrl.step(0.0, *_state(30, 0.3), DT)
    for k in range(1, 4):
        ctrl.step(k * DT, *_state(30 + k, 0.3), DT)
    assert np.abs(ctrl.weights).max() > 1e-4
    assert np.abs(ctrl.disturbance_estimate).max() > 1e-3
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.weights, np.zeros((128, 4)))
    np.testing.assert_array_equal(ctrl.disturbance_estimate, np.zeros(4))
    np.testing.assert_array_equal(ctrl.z, np.zeros(4))
    # After reset the next step is a first step again (ω̂ = 0, Q̂(0) = 0): bit-identical.
    again = ctrl.step(0.0, *_state(30, 0.3), DT)
    np.testing.assert_array_equal(again, first)


def test_ablation_switches_remove_their_term(arm):
    """use_rbf=False: ω̂ not adapted and no network term; use_observer=False: Q̂ ≡ 0."""
    s = [_state(40 + k, 0.3) for k in range(3)]
    no_rbf = exo.RbfnnDobController(arm, use_rbf=False)
    no_obs = exo.RbfnnDobController(arm, use_observer=False)
    for k in range(3):
        no_rbf.step(k * DT, *s[k], DT)
        no_obs.step(k * DT, *s[k], DT)
    np.testing.assert_array_equal(no_rbf.weights, np.zeros((128, 4)))
    assert np.abs(no_rbf.disturbance_estimate).max() > 1e-3
    np.testing.assert_array_equal(no_obs.disturbance_estimate, np.zeros(4))
    assert np.abs(no_obs.weights).max() > 1e-4
    # Both off: τ = clamp(−Ω − K_l α z) on every step (no state at all).
    both = exo.RbfnnDobController(arm, use_rbf=False, use_observer=False)
    for k in range(3):
        q, qd, q_ref, qd_ref, qdd_ref = s[k]
        tau = both.step(k * DT, q, qd, q_ref, qd_ref, qdd_ref, DT)
        z = 200.0 * (q - q_ref) + (qd - qd_ref)
        expected = -np.diag(arm.mass_matrix(q)) * (200.0 * (qd - qd_ref) - qdd_ref) - 3.2 * z
        _close(tau, np.clip(expected, -arm.effort_limits, arm.effort_limits), 1e-12)


def test_printed_observer_sign_flips_k_qd(arm):
    """observer_sign='printed' is eq. (54) as printed, Q̂ = D̂ − K q̇ (with Q̂(0) = 0 kept)."""
    ctrl = exo.RbfnnDobController(arm, observer_sign="printed", use_rbf=False)
    s1, s2 = _state(50, 0.3), _state(51, 0.3)
    tau1 = ctrl.step(0.0, *s1, DT)
    ctrl.step(DT, *s2, DT)
    qd1, qd2 = s1[1], s2[1]
    mk1 = np.diag(arm.mass_matrix(s1[0]))
    d_hat1 = 4.0 * qd1 + DT * (-4.0 / mk1 * (tau1 + 0.0))  # D̂(0) = +K q̇ so that Q̂(0) = 0
    _close(ctrl.disturbance_estimate, d_hat1 - 4.0 * qd2, 1e-10)


# --------------------------------------------------------------------------------------------
# PID and computed torque
# --------------------------------------------------------------------------------------------


def test_pid_defaults_are_the_paper_gains():
    assert exo.PAPER_PID_GAINS == {"kp": 3.0, "ki": 2.5, "kd": 0.1}
    g = exo.PidController().gains
    for key, value in exo.PAPER_PID_GAINS.items():
        np.testing.assert_array_equal(g[key], np.full(4, value))


@pytest.mark.parametrize(
    "q0, omega, extra",
    [(None, 30.0, 1.5), (np.array([0.1, 0.2, 0.3, 0.0]), 20.0, 0.5)],
    ids=["default", "custom"],
)
def test_pid_tuned_pole_placement(arm, q0, omega, extra):
    """K_d = 3mω + d, K_p = 3mω², K_i = mω³ with m = diag(M(q0)) (triple pole at −ω)."""
    kwargs = {} if q0 is None else {"q0": q0, "omega": omega, "extra_damping": extra}
    ctrl = exo.PidController.tuned(arm, **kwargs)
    m = np.diag(arm.mass_matrix(Q_MID if q0 is None else q0))
    g = ctrl.gains
    np.testing.assert_allclose(g["kd"], 3 * m * omega + extra, rtol=1e-12)
    np.testing.assert_allclose(g["kp"], 3 * m * omega**2, rtol=1e-12)
    np.testing.assert_allclose(g["ki"], m * omega**3, rtol=1e-12)
    assert ctrl.name == "pid_tuned"


@pytest.mark.parametrize(
    "kwargs, name",
    [({"omega": 0.0}, "omega"), ({"omega": -3.0}, "omega"), ({"extra_damping": -1.0}, "extra_damping"),
     ({"q0": [0.0, 0.0]}, "q0"), ({"q0": [0.0, np.nan, 0.0, 0.0]}, "q0")],
)  # fmt: skip
def test_pid_tuned_bad_arguments(arm, kwargs, name):
    with pytest.raises(exo.ValidationError, match=name):
        exo.PidController.tuned(arm, **kwargs)
    with pytest.raises(TypeError, match="bandwidth"):  # Python's own signature check
        exo.PidController.tuned(arm, bandwidth=3.0)


def test_pid_step_is_kp_e_plus_kd_ed_then_integral(arm):
    """τ = K_p e + K_i ∫e + K_d ė, e = q_d − q; ∫e advances after the torque (first step: none)."""
    kp, ki, kd = (
        np.array([3.0, 5.0, 7.0, 11.0]),
        np.array([2.0, 4.0, 6.0, 8.0]),
        np.array([0.1, 0.2, 0.3, 0.4]),
    )
    ctrl = exo.PidController(kp=kp, ki=ki, kd=kd)
    np.testing.assert_array_equal(ctrl.gains["kp"], kp)
    q1, qd1, r1, rd1, rdd1 = _state(60)
    e1, ed1 = r1 - q1, rd1 - qd1
    tau1 = ctrl.step(0.0, q1, qd1, r1, rd1, rdd1, DT)
    np.testing.assert_allclose(tau1, kp * e1 + kd * ed1, rtol=1e-12, atol=1e-15)
    q2, qd2, r2, rd2, rdd2 = _state(61)
    e2, ed2 = r2 - q2, rd2 - qd2
    tau2 = ctrl.step(DT, q2, qd2, r2, rd2, rdd2, DT)
    np.testing.assert_allclose(tau2, kp * e2 + ki * (e1 * DT) + kd * ed2, rtol=1e-12, atol=1e-15)
    # reset clears the integral: the same first step again.
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.step(0.0, q1, qd1, r1, rd1, rdd1, DT), tau1)
    # The PID does not saturate (the simulation's actuator does): a huge error gives a huge torque.
    big = exo.PidController(kp=1000.0).step(
        0.0, np.zeros(4), np.zeros(4), np.ones(4), np.zeros(4), np.zeros(4), DT
    )
    np.testing.assert_allclose(big, np.full(4, 1000.0), rtol=1e-12)


@pytest.mark.parametrize("name", ["kp", "ki", "kd"])
@pytest.mark.parametrize(
    "value", [-1.0, math.nan, [1.0, 2.0], "x"], ids=["negative", "nan", "shape", "string"]
)
def test_pid_bad_gain_names_the_gain(name, value):
    with pytest.raises(exo.ValidationError, match=rf"\b{name}\b"):
        exo.PidController(**{name: value})


def test_pid_zero_gain_allowed_and_unknown_keyword():
    np.testing.assert_array_equal(exo.PidController(ki=0.0).gains["ki"], np.zeros(4))
    with pytest.raises(TypeError, match="kq"):
        exo.PidController(kq=1.0)


def test_computed_torque_first_and_second_step(arm):
    """τ = ID(q, q̇, q̈_d + K_d ė + K_p e + K_i ∫e) + D ė, e = q_d − q; defaults from ω = 30."""
    ctrl = exo.ComputedTorqueController(arm)
    g = ctrl.gains
    w = 30.0
    np.testing.assert_allclose(g["kp"], np.full(4, 3 * w * w), rtol=1e-15)
    np.testing.assert_allclose(g["ki"], np.full(4, w**3), rtol=1e-15)
    np.testing.assert_allclose(g["kd"], np.full(4, 3 * w), rtol=1e-15)
    np.testing.assert_allclose(g["damping"], np.full(4, 1.5), rtol=1e-15)

    q1, qd1, r1, rd1, rdd1 = _state(70)
    e1, ed1 = r1 - q1, rd1 - qd1
    tau1 = ctrl.step(0.0, q1, qd1, r1, rd1, rdd1, DT)
    expected1 = arm.inverse_dynamics(q1, qd1, rdd1 + 90.0 * ed1 + 2700.0 * e1) + 1.5 * ed1
    _close(tau1, expected1, 1e-12)
    q2, qd2, r2, rd2, rdd2 = _state(71)
    e2, ed2 = r2 - q2, rd2 - qd2
    tau2 = ctrl.step(DT, q2, qd2, r2, rd2, rdd2, DT)
    expected2 = arm.inverse_dynamics(q2, qd2, rdd2 + 90.0 * ed2 + 2700.0 * e2 + 27000.0 * e1 * DT) + 1.5 * ed2
    _close(tau2, expected2, 1e-12)


def test_computed_torque_explicit_gains(arm):
    ctrl = exo.ComputedTorqueController(arm, kp=[100.0, 200.0, 300.0, 400.0], ki=0.0, kd=20.0, damping=0.0)
    np.testing.assert_array_equal(ctrl.gains["kp"], [100.0, 200.0, 300.0, 400.0])
    q, qd, r, rd, rdd = _state(72)
    tau = ctrl.step(0.0, q, qd, r, rd, rdd, DT)
    a = rdd + 20.0 * (rd - qd) + np.array([100.0, 200.0, 300.0, 400.0]) * (r - q)
    _close(tau, arm.inverse_dynamics(q, qd, a), 1e-12)
    with pytest.raises(exo.ValidationError, match="damping"):
        exo.ComputedTorqueController(arm, damping=-1.0)
    with pytest.raises(exo.ValidationError, match="omega"):
        exo.ComputedTorqueController(arm, omega=0.0)
    with pytest.raises(TypeError, match="zeta"):  # Python's own signature check
        exo.ComputedTorqueController(arm, zeta=1.0)


# --------------------------------------------------------------------------------------------
# step() argument validation, for every built-in controller
# --------------------------------------------------------------------------------------------

CONTROLLERS = {
    "rbfnn_dob": lambda a: exo.RbfnnDobController(a),
    "rbfnn_q_qd": lambda a: exo.RbfnnDobController(a, inputs="q_qd"),
    "pid": lambda a: exo.PidController(),
    "computed_torque": lambda a: exo.ComputedTorqueController(a),
}


@pytest.mark.parametrize("kind", list(CONTROLLERS))
@pytest.mark.parametrize(
    "position, value, name",
    [
        (0, math.nan, "t"),
        (0, math.inf, "t"),
        (1, np.zeros(3), "q"),
        (1, np.zeros((4, 1)), "q"),
        (1, [0.0, math.nan, 0.0, 0.0], "q"),
        (1, "abcd", "q"),
        (2, np.zeros(5), "qd"),
        (2, [0.0, 0.0, math.inf, 0.0], "qd"),
        (3, np.zeros(2), "q_ref"),
        (3, [math.nan] * 4, "q_ref"),
        (4, [1.0], "qd_ref"),
        (5, [0.0, 0.0, 0.0, math.nan], "qdd_ref"),
        (5, None, "qdd_ref"),
        (6, 0.0, "dt"),
        (6, -1e-3, "dt"),
        (6, math.nan, "dt"),
        (6, math.inf, "dt"),
    ],
)
def test_step_argument_validation(arm, kind, position, value, name):
    ctrl = CONTROLLERS[kind](arm)
    args: list = [0.0, Q_MID, np.zeros(4), Q_MID, np.zeros(4), np.zeros(4), DT]
    args[position] = value
    with pytest.raises(exo.ValidationError, match=rf"(^|\W){name}\W"):
        ctrl.step(*args)
    # A rejected step leaves the controller untouched: the next valid step is a first step.
    good = [0.0, Q_MID + 0.01, np.full(4, 0.1), Q_MID, np.zeros(4), np.zeros(4), DT]
    np.testing.assert_array_equal(ctrl.step(*good), CONTROLLERS[kind](arm).step(*good))


def test_step_returns_float64_vector(arm):
    for make in CONTROLLERS.values():
        tau = make(arm).step(0.0, Q_MID, np.zeros(4), Q_MID + 0.01, np.zeros(4), np.zeros(4), DT)
        assert isinstance(tau, np.ndarray) and tau.shape == (4,) and tau.dtype == np.float64
        assert np.all(np.isfinite(tau))
    # lists and integer arrays are accepted as inputs
    tau = exo.PidController().step(
        0, [0, 0, 0, 0], [0, 0, 0, 0], [1, 1, 1, 1], [0, 0, 0, 0], [0, 0, 0, 0], 1e-3
    )
    np.testing.assert_allclose(tau, np.full(4, 3.0), rtol=1e-15)


def test_repr_lists_gains(arm):
    r = repr(exo.PidController())
    assert r.startswith("PidController(") and "kp=" in r and "kd=" in r
    assert "lam=" in repr(exo.RbfnnDobController(arm))


def test_pid_takes_the_arm_first(arm):
    a = exo.PidController(arm, kp=40.0, ki=5.0, kd=2.0)
    b = exo.PidController(kp=40.0, ki=5.0, kd=2.0)  # the old form without the arm still works
    np.testing.assert_array_equal(a.gains["kp"], b.gains["kp"])
    with pytest.raises(exo.ValidationError, match=r"nominal: .*the arm comes first: PidController\(arm, kp="):
        exo.PidController(3.0)
    with pytest.raises(exo.ValidationError, match="nominal: expected an exo.ArmModel"):
        exo.make_controller("pid_paper", "arm")


@pytest.mark.parametrize(
    "make",
    [
        lambda arm: exo.PidController(arm, kp=[1.0, 1.0, -1.0, 1.0][: arm.n_joints]),
        lambda arm: exo.RbfnnDobController(arm, k_l=[1.0, 1.0, -1.0, 1.0][: arm.n_joints]),
        lambda arm: exo.ComputedTorqueController(arm, damping=[1.0, 1.0, -1.0, 1.0][: arm.n_joints]),
    ],
    ids=["pid", "rbfnn_dob", "computed_torque"],
)
def test_a_bad_per_joint_gain_names_the_joint(make) -> None:
    """Messages name joints as the model does (issue 11): the third joint of the default arm is EP,
    and an arm of other names gets its own."""
    with pytest.raises(exo.ValidationError, match=r"at joint EP\b"):
        make(exo.ArmModel())
    renamed = exo.ArmModel.from_params(["a", "b", "elbow", "d"], exo.ArmModel().params())
    with pytest.raises(exo.ValidationError, match=r"at joint elbow\b") as e:
        make(renamed)
    assert "joint 2" not in str(e.value)
