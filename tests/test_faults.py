"""Fault-injection suite (docs/safety.md, fault matrix), from Python: sensor NaN, spike, stuck,
dropout and noise through a user-defined controller that corrupts the reading before a
SafetyLayer-wrapped built-in sees it; plant mass ±30 %; disturbance ×3; actuator saturation.
Every run checks the torque is finite and within the layer's limits at every step, that the
expected fault (or none) is latched, and that no exception escapes."""

from __future__ import annotations

import math

import exo
import exo.paper.reproduce
import numpy as np
import pytest

DT = 5e-4  # the paper's gains are clean on the wrist at 2 kHz (RbfnnDob docs)
ARM = exo.ArmModel()
LIMIT = ARM.effort_limits


class Corrupting:
    """A user-defined controller: corrupts the measurement, then calls the wrapped layer."""

    def __init__(self, layer: exo.SafetyLayer, corrupt) -> None:
        self.layer = layer
        self.corrupt = corrupt
        self.held: tuple[np.ndarray, np.ndarray] | None = None
        self.rng = np.random.default_rng(7)

    def reset(self) -> None:
        self.layer.reset()
        self.held = None

    def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):
        q, qd = self.corrupt(self, t, np.array(q), np.array(qd))
        return self.layer.step(t, q, qd, q_ref, qd_ref, qdd_ref, dt)


def near(t: float, at: float) -> bool:
    return abs(t - at) < DT / 2


def nan_from(joint: int, start: float):
    def f(self, t, q, qd):
        if t >= start - DT / 2:
            q[joint] = math.nan
        return q, qd

    return f


def spike(joint: int, at: float, size: float):
    def f(self, t, q, qd):
        if near(t, at):
            q[joint] += size
        return q, qd

    return f


def stuck(joint: int, start: float):
    def f(self, t, q, qd):
        if t >= start - DT / 2:
            if self.held is None:
                self.held = (q.copy(), qd.copy())
            q[joint] = self.held[0][joint]
        return q, qd

    return f


def dropout(start: float, until: float):
    def f(self, t, q, qd):
        if start - DT / 2 <= t < until - DT / 2:
            if self.held is None:
                self.held = (q.copy(), qd.copy())
            return self.held[0].copy(), self.held[1].copy()
        return q, qd

    return f


def noise(sigma_q: float, sigma_qd: float):
    def f(self, t, q, qd):
        return q + sigma_q * self.rng.standard_normal(4), qd + sigma_qd * self.rng.standard_normal(4)

    return f


def run(corrupt=None, plant=ARM, scale=1.0, duration=1.5, **thresholds):
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, **thresholds)
    ctrl = layer if corrupt is None else Corrupting(layer, corrupt)
    res = exo.simulate(plant, ctrl, duration=duration, dt=DT, disturbance="paper", disturbance_scale=scale)
    limit = layer.config["effort_limit"]
    assert np.all(np.isfinite(res.tau_raw))
    assert np.all(np.abs(res.tau_raw) <= limit + 1e-12), "torque beyond the layer's limit"
    return res, layer


def rms_before(res, fault) -> np.ndarray:
    until = math.inf if fault is None else fault["time"]
    mask = res.t < until
    return np.sqrt(np.mean(res.error[mask] ** 2, axis=0))


def test_nominal_run_has_no_fault():
    res, layer = run()
    assert res.status == "ok" and layer.fault is None
    assert rms_before(res, None).max() < 0.01


def test_sensor_nan_latches_a_fault_at_that_step():
    res, layer = run(nan_from(2, 1.0))
    f = layer.fault
    assert res.status == "ok"
    assert (f["check"], f["joint"]) == ("non_finite_position", 2)
    assert f["time"] == pytest.approx(1.0, abs=1e-9)


def test_sensor_spike_is_a_jump_fault():
    res, layer = run(spike(1, 1.0, 0.1))
    f = layer.fault
    assert (f["check"], f["joint"]) == ("position_jump", 1)
    assert f["time"] == pytest.approx(1.0, abs=1e-9) and f["value"] == pytest.approx(0.1, abs=0.01)


def test_stuck_encoder_is_detected_after_stuck_steps():
    res, layer = run(stuck(1, 1.0))
    f = layer.fault
    assert (f["check"], f["joint"]) == ("encoder_stuck", 1)
    assert f["time"] == pytest.approx(1.0 + 20 * DT, abs=1.5 * DT)


def test_short_dropout_is_tolerated():
    res, layer = run(dropout(1.0, 1.004))
    assert res.status == "ok" and layer.fault is None
    assert rms_before(res, None).max() < 0.01


def test_long_dropout_is_a_frozen_reading_fault():
    """A held (frozen) reading while the model predicts motion from the applied torque is caught by
    the frozen-reading check (issue 14, item 1) before the 20-step stuck-encoder count."""
    res, layer = run(dropout(1.0, 1.3))
    f = layer.fault
    assert f["check"] == "frozen_reading"
    assert 1.0 < f["time"] <= 1.0 + 20 * DT
    # Every step up to the fault is kept (a later plant divergence is reported, not raised).
    assert res.t[-1] >= f["time"]
    assert res.status in ("ok", "diverged")


@pytest.mark.parametrize("corrupt", [nan_from(2, 0.5), dropout(0.5, 0.8)], ids=["nan", "long_dropout"])
def test_mcap_log_keeps_every_step_up_to_the_fault(corrupt, tmp_path):
    """Issue 7, item 5: the MCAP log of a faulted run holds every control step the run emitted —
    those before the fault, the fault step and after it (the safe output) — bit for bit, up to a
    later plant divergence if there is one."""
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM)
    path = tmp_path / "fault.mcap"
    res = exo.simulate(ARM, Corrupting(layer, corrupt), duration=1.0, dt=DT, disturbance="paper", record=path)
    fault = layer.fault
    assert fault is not None and fault["time"] >= 0.5
    log = exo.read_mcap(path)
    assert len(log.t) == len(res.t) and log.t[-1] >= fault["time"]
    for name in ("t", "q", "qd", "q_ref", "tau", "tau_raw", "disturbance_true"):
        assert np.array_equal(getattr(log, name), getattr(res, name)), name
    assert log.status == res.status


def test_sensor_noise_is_tolerated():
    res, layer = run(noise(1e-3, 1e-2), duration=1.0)
    assert res.status == "ok" and layer.fault is None
    assert rms_before(res, None).max() < 0.02


@pytest.mark.parametrize("scale", [0.7, 1.3])
def test_plant_mass_plus_minus_30_percent(scale):
    res, layer = run(plant=ARM.with_mass_scale(scale), duration=2.0)
    assert res.status == "ok" and layer.fault is None
    assert rms_before(res, None).max() < 0.02


def test_disturbance_times_three():
    res, layer = run(scale=3.0, duration=2.0)
    assert res.status == "ok" and layer.fault is None
    assert rms_before(res, None).max() < 0.05


def test_actuator_saturation_keeps_torque_at_the_limit():
    res, layer = run(duration=1.0, effort_limit=0.2 * LIMIT)
    assert res.status == "ok" and layer.fault is None
    assert layer.saturated_steps > 0
    peak = np.abs(res.tau_raw).max(axis=0)
    assert np.all(peak <= 0.2 * LIMIT + 1e-12)
    assert np.any(np.isclose(peak, 0.2 * LIMIT, rtol=1e-12, atol=0)), "no joint reached its limit"


def test_python_exception_in_a_wrapper_is_raised_not_a_crash():
    def boom(self, t, q, qd):
        if t > 0.01:
            raise RuntimeError("sensor driver failed")
        return q, qd

    layer = exo.SafetyLayer(exo.PidController.tuned(ARM), ARM)
    with pytest.raises(RuntimeError, match="sensor driver failed"):
        exo.simulate(ARM, Corrupting(layer, boom), duration=0.05, dt=DT)


def test_step_accepts_any_reading_and_returns_bounded_torque():
    layer = exo.SafetyLayer(exo.ComputedTorqueController(ARM), ARM, safe_mode="zero_torque")
    q = np.array([0.3, 0.5, 1.0, 0.1])
    z = np.zeros(4)
    for bad in (math.nan, math.inf, -1e308, 1e308):
        layer.reset()
        qb = q.copy()
        qb[3] = bad
        tau = layer.step(0.0, qb, z, q, z, z, 1e-3)
        assert np.all(tau == 0.0)
        assert layer.fault["joint"] == 3
    # Clearing straight after the fault is refused (issue 14, item 4: a minimum time in the safe
    # state); a reset is the power-up path and clears it.
    with pytest.raises(exo.ExoError, match="cannot be cleared"):
        layer.clear_fault()
    assert layer.fault is not None
    layer.reset()
    assert layer.fault is None
    tau = layer.step(0.0, q, z, q, z, z, math.nan)
    assert np.all(np.isfinite(tau)) and layer.fault["check"] == "invalid_time"


def test_watchdog_from_python():
    layer = exo.SafetyLayer(exo.PidController.tuned(ARM), ARM, overrun_limit=2)
    q = np.array([0.3, 0.5, 1.0, 0.1])
    z = np.zeros(4)
    layer.step_timed(0.0, q, z, q, z, z, 1e-3, 5e-3)
    assert layer.fault is None
    layer.step_timed(1e-3, q, z, q, z, z, 1e-3, 5e-3)
    assert layer.fault["check"] == "deadline" and layer.fault["value"] == 5e-3


def test_bounded_adaptation_is_reported():
    ctrl = exo.RbfnnDobController(ARM, weight_bound=0.05, disturbance_bound=0.5)
    res = exo.simulate(ARM.with_mass_scale(1.3), ctrl, duration=0.5)
    assert res.status == "ok"
    assert ctrl.bound_hits["weight"] > 0 and ctrl.bound_hits["disturbance"] > 0
    assert np.linalg.norm(ctrl.weights, axis=0).max() <= 0.05 + 1e-12
    assert exo.RbfnnDobController(ARM).bound_hits == {"weight": 0, "disturbance": 0}


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"soft_margni": 0.1}, 'unknown threshold "soft_margni"'),
        ({"soft_margin": -0.1}, "soft_margin"),
        ({"effort_limit": [1.0, 2.0]}, "effort_limit"),
        ({"velocity_soft": 100.0}, "velocity_soft"),
        ({"stuck_steps": 2.5}, "stuck_steps"),
        ({"overrun_limit": 0}, "overrun_limit"),
        ({"safe_mode": "brake"}, "safe_mode"),
        ({"deadline": math.nan}, "deadline"),
        ({"torque_rate_limit": 0.0}, "torque_rate_limit"),
    ],
)
def test_safety_layer_validates_its_thresholds(kwargs, match):
    with pytest.raises(exo.ValidationError, match=match):
        exo.SafetyLayer(exo.PidController(), ARM, **kwargs)


def test_safety_layer_validates_its_arguments():
    with pytest.raises(exo.ValidationError, match="controller"):
        exo.SafetyLayer(object(), ARM)  # type: ignore[arg-type]
    with pytest.raises(exo.ValidationError, match="nominal"):
        exo.SafetyLayer(exo.PidController(), "arm")  # type: ignore[arg-type]
    inner = exo.SafetyLayer(exo.PidController(), ARM)
    with pytest.raises(exo.ValidationError, match="already"):
        exo.SafetyLayer(inner, ARM)
    with pytest.raises(exo.ValidationError, match="weight_bound"):
        exo.RbfnnDobController(ARM, weight_bound=-1.0)


# ----------------------------------------------------------------------------------------------
# Validation audit: every public function checks its arguments before any work starts.


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda: exo.trajectory.multisine("abc", 0.1, 0.2), "offset"),
        (lambda: exo.trajectory.multisine(np.zeros(4), [[math.nan]] * 4, 0.2), "amplitude"),
        (lambda: exo.trajectory.multisine(np.zeros(4), np.ones(4), -1.0), "frequency"),
        (lambda: exo.trajectory.multisine(np.zeros(4), np.ones((4, 2)), np.ones((4, 3))), "frequency"),
        (lambda: exo.make_controller(["pid"], ARM), "controller"),
        (lambda: exo.ArmModel.from_params("SR", {}), "joint_names"),
        (lambda: exo.ArmModel.from_params(["a"], [1, 2]), "params"),
        (lambda: ARM.to_urdf(name=3), "name"),
        (lambda: exo.scenarios.get("periodic").run(exo.PidController(), dt=0.0), "dt"),
        (lambda: exo.scenarios.get("periodic").run(exo.PidController(), nominal="arm"), "nominal"),
        (lambda: exo.scenarios.get("periodic").replace(duration=-1.0), "duration"),
        (lambda: exo.scenarios.get("periodic").replace(reference=3), "reference"),
        (lambda: exo.paper.reproduce.run_table2(duration=0.0), "duration"),
        (lambda: exo.paper.reproduce.run_table2(plant_mass_scales=(1.0, -0.8)), "plant_mass_scales"),
        (lambda: exo.simulate(ARM, exo.PidController(), duration=0.1).rms_error("x"), "t_from"),
    ],
)
def test_public_functions_validate_arguments(call, match):
    with pytest.raises(exo.ValidationError, match=match):
        call()
