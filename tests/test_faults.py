"""Fault-injection suite (docs/safety.md, fault matrix), from Python: sensor NaN, spike, stuck,
dropout and noise through a user-defined controller that corrupts the reading before a
SafetyLayer-wrapped built-in sees it; plant mass ±30 %; disturbance ×3; actuator saturation.
Every run checks the torque is finite and within the layer's limits at every step, that the
expected fault (or none) is latched, and that no exception escapes."""

from __future__ import annotations

import math
from typing import Any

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

    @property
    def brake(self) -> bool:
        """Read by the run after each step: the layer's request for the hardware's brake."""
        return self.layer.brake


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
    assert (f["check"], f["joint"], f["joint_name"]) == ("non_finite_position", 2, "EP")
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
    """A held (frozen) reading is, without a counter, a stale frame after 10 readings (issue 31);
    with that check off, the held velocity (≥ stuck_speed) is a stuck encoder after 20; with that
    off too, the frozen-reading check (issue 14, item 1: the model predicts motion from the
    torque the controller winds up) finds it within 25 readings (23 measured: its torque filter,
    session 23, costs ≈ 10 ms; before it, 15) — each check is shown."""
    res, layer = run(dropout(1.0, 1.3))
    f = layer.fault
    assert f["check"] == "stale_reading"
    assert f["time"] == pytest.approx(1.0 + 10 * DT, abs=DT / 2)
    assert res.t[-1] >= f["time"]
    res, layer = run(dropout(1.0, 1.3), stale_frame_limit=0)
    f = layer.fault
    assert f["check"] == "encoder_stuck"
    assert f["time"] == pytest.approx(1.0 + 20 * DT, abs=DT / 2)
    res, layer = run(dropout(1.0, 1.3), stale_frame_limit=0, stuck_steps=0)
    f = layer.fault
    assert f["check"] == "frozen_reading"
    assert 1.0 < f["time"] <= 1.0 + 25 * DT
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
    assert layer.fault["joint_name"] is None  # a check of the whole step, not of a joint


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
        ({"stuck_steps": 2.5}, "stuck_steps: expected an integer >= 0, got 2.5"),
        ({"overrun_limit": 0}, "overrun_limit: expected an integer >= 1, got 0"),
        ({"stale_limit": -1}, "stale_limit: expected an integer >= 1, got -1"),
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


# --- safety round 2 from Python (tracker issue 14) ----------------------------------------------

Q_HOLD = np.array([0.3, 0.5, 1.0, 0.1])
Z = np.zeros(4)


class FrozenBus:
    """A device that sends a sequence counter with every reading: a deadline overrun at ``trip``
    latches a fault (the layer holds), then from ``freeze`` the bus repeats one frame — the same
    reading and the same counter — while the real arm may move."""

    def __init__(self, layer: exo.SafetyLayer, trip: float, freeze: float) -> None:
        self.layer, self.trip, self.freeze = layer, trip, freeze
        self.frame: tuple[np.ndarray, np.ndarray, int] | None = None
        self.k = 0

    def reset(self) -> None:
        self.layer.reset()
        self.frame, self.k = None, 0

    def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):
        self.k += 1
        if t >= self.freeze:
            if self.frame is None:
                self.frame = (np.array(q), np.array(qd), self.k)
            q, qd, seq = self.frame
        else:
            seq = self.k
        if near(t, self.trip):  # one cycle far past max_cycle_factor × deadline
            return self.layer.step_timed(t, q, qd, q_ref, qd_ref, qdd_ref, dt, 1.0, sequence=seq)
        return self.layer.step(t, q, qd, q_ref, qd_ref, qdd_ref, dt, sequence=seq)


def test_reading_frozen_during_a_hold_is_detected_with_the_sequence_counter():
    """Without the paper's disturbance: with it, every reading frozen and no feedback left, the
    wrist is driven past the simulator's speed bound 22 ms after the freeze (the hold's torque is
    open-loop then; a brake, exo.Hardware(brake=...), engages too late for τ_h's wrist, which
    outruns its 20 ms; docs/safety.md)."""
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM)
    bus = FrozenBus(layer, trip=0.2, freeze=0.4)
    res = exo.simulate(ARM, bus, duration=1.0, dt=DT, disturbance="none")
    assert res.status == "ok"
    assert layer.fault["check"] == "deadline" and near(layer.fault["time"], 0.2)
    # stale_limit = 2 by default: the second repeated frame after the freeze latches it.
    hold = layer.hold_fault
    assert hold is not None and hold["check"] == "stale_reading", hold
    assert 0.4 <= hold["time"] <= 0.4 + 3 * DT
    assert not any(layer.trusted[0]), "the hold must stop trusting the frozen positions"
    # The real arm (the plant's state, not the frozen reading) stays near its range.
    lower, upper = ARM.position_limits
    assert np.all(res.q >= lower - 0.05) and np.all(res.q <= upper + 0.05)
    assert np.all(np.abs(res.tau) <= LIMIT + 1e-9)
    # A frozen sensor is not healthy: clearing is refused, naming the reason.
    with pytest.raises(exo.SimulationError, match="cannot be cleared"):
        layer.clear_fault()


def test_sequence_counter_is_checked_where_it_enters():
    layer = exo.SafetyLayer(exo.PidController.tuned(ARM), ARM)
    for bad in (-1, 2**64, 1.5, True, "3"):
        with pytest.raises(exo.ValidationError, match="sequence"):
            layer.step(0.0, Q_HOLD, Z, Q_HOLD, Z, Z, 1e-3, sequence=bad)
    with pytest.raises(exo.ValidationError, match="sequence"):
        exo.PidController.tuned(ARM)._inner.step(0.0, Q_HOLD, Z, Q_HOLD, Z, Z, 1e-3, 3)
    layer.step(0.0, Q_HOLD, Z, Q_HOLD, Z, Z, 1e-3, sequence=5)
    layer.step(1e-3, Q_HOLD + 1e-6, Z, Q_HOLD, Z, Z, 1e-3, sequence=4)  # backwards: trips at once
    assert layer.fault["check"] == "stale_reading"


@pytest.mark.parametrize(("window", "trips_at"), [(None, 3), (3, None)])
def test_two_overruns_in_every_three_cycles_trip_the_watchdog(window, trips_at):
    """Default: 3 overruns within 10 cycles trip — the pattern over, over, ok trips at its 4th
    cycle. With overrun_window = overrun_limit only consecutive overruns count, and it never does."""
    kwargs = {} if window is None else {"overrun_window": window}
    # A constant synthetic reading: the stale-frame and actuator checks (issue 31) are off here.
    kwargs |= {"stale_frame_limit": 0, "actuator_tolerance": 0.0}
    layer = exo.SafetyLayer(exo.PidController.tuned(ARM), ARM, **kwargs)
    dt = 1e-3
    tripped = None
    for k in range(30):
        cycle = 5 * dt if k % 3 != 2 else 0.5 * dt  # 5× the deadline: below max_cycle_factor = 10
        layer.step_timed(k * dt, Q_HOLD, Z, Q_HOLD, Z, Z, dt, cycle)
        if layer.fault is not None:
            tripped = k
            break
    assert tripped == trips_at, layer.fault
    if tripped is not None:
        assert layer.fault["check"] == "deadline"


def test_one_cycle_past_max_cycle_factor_trips_at_once():
    layer = exo.SafetyLayer(exo.PidController.tuned(ARM), ARM, max_cycle_factor=4.0)
    layer.step_timed(0.0, Q_HOLD, Z, Q_HOLD, Z, Z, 1e-3, 3e-3)
    assert layer.fault is None
    layer.step_timed(1e-3, Q_HOLD, Z, Q_HOLD, Z, Z, 1e-3, 5e-3)
    assert layer.fault["check"] == "deadline"


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"effort_limit": 1e300}, "effort_limit of joint SR is 1e300, beyond the model's limit 60"),
        (
            {"effort_limit": 10 * ARM.effort_limits},
            "effort_limit of joint SR is 600, beyond the model's limit 60",
        ),
        (
            {"velocity_limit": 1e300, "velocity_plausible": 1e300},
            "velocity_limit of joint SR is 1e300, beyond",
        ),
        ({"position_upper": 1e300}, "position_lower/position_upper of joint SR is 1e300, beyond"),
        ({"position_lower": -1e300}, "position_lower/position_upper of joint SR is -1e300, beyond"),
        ({"hold_damping": 20.0, "control_period": 1e-3}, "hold of joint EP would chatter or diverge"),
        ({"overrun_window": 2, "overrun_limit": 3}, "overrun_window"),
        ({"chatter_warn": 30}, "chatter_window/chatter_warn/chatter_limit"),
        ({"brake": 1}, "brake: expected True or False"),
        ({"frozen_travel": -1.0}, "frozen_travel"),
    ],
)
def test_absurd_limits_are_refused(kwargs, match):
    with pytest.raises(exo.ValidationError, match=match):
        exo.SafetyLayer(exo.PidController.tuned(ARM), ARM, **kwargs)


def test_limits_may_be_tightened_at_run_time_never_loosened():
    layer = exo.SafetyLayer(exo.PidController.tuned(ARM), ARM, torque_rate_limit=1e4)
    layer.set_config(effort_limit=0.5 * ARM.effort_limits, torque_rate_limit=5e3, min_safe_time=1.0)
    cfg = layer.config
    assert np.allclose(cfg["effort_limit"], 0.5 * ARM.effort_limits)
    assert np.allclose(cfg["torque_rate_limit"], 5e3) and cfg["min_safe_time"] == 1.0
    for loosen, what in (
        ({"effort_limit": 0.8 * ARM.effort_limits}, "effort_limit"),
        ({"torque_rate_limit": 1e4}, "torque_rate_limit"),
        ({"velocity_limit": 1.5 * cfg["velocity_limit"]}, "velocity_limit"),
        ({"position_upper": cfg["position_upper"] + 0.1}, "position_lower/position_upper"),
    ):
        with pytest.raises(exo.ValidationError, match=f"{what} of joint SR would be loosened"):
            layer.set_config(**loosen)
    assert np.allclose(layer.config["effort_limit"], 0.5 * ARM.effort_limits), "a refusal changes nothing"
    with pytest.raises(exo.ValidationError, match="unknown threshold"):
        layer.set_config(effort_limt=1.0)


def test_clear_fault_is_guarded_and_resets_or_keeps_the_adaptation():
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, brake=True, min_safe_time=0.05)
    dt = 1e-3
    t = 0.0
    for k in range(50):  # adapt a little on a plausible reading (changing: not frozen)
        layer.step(t, Q_HOLD + 0.01 + 1e-6 * (k % 2), Z, Q_HOLD, Z, Z, dt)
        t += dt
    assert not layer.brake
    layer.step_timed(t, Q_HOLD, Z, Q_HOLD, Z, Z, dt, 1.0)  # latch a deadline fault
    assert layer.fault["check"] == "deadline" and layer.brake
    with pytest.raises(exo.SimulationError, match="min_safe_time"):
        layer.clear_fault()
    for k in range(60):  # past min_safe_time, readings plausible and changing
        t += dt
        layer.step(t, Q_HOLD + 1e-6 * (k % 2), Z, Q_HOLD, Z, Z, dt)
    weights = layer.controller.weights
    assert np.any(weights != 0.0)
    with pytest.raises(exo.ValidationError, match="keep_adaptation"):
        layer.clear_fault(keep_adaptation=1)
    layer.clear_fault(keep_adaptation=True)
    assert layer.fault is None and not layer.brake
    assert np.array_equal(layer.controller.weights, weights), "keep_adaptation keeps the weights"


def test_chatter_from_a_huge_k_l_is_flagged():
    """Velocity readings flipping by ±0.02 rad/s at standstill: with the paper's K_l the torque
    stays smooth; with K_l = 1e4 it flips between the effort limits every step — chatter warnings
    from the 4th reversal (chatter_warn), a latched "chatter" fault at the 16th (chatter_limit)."""
    results = {}
    for k_l in (None, 1e4):
        gains = {} if k_l is None else {"k_l": k_l}
        layer = exo.SafetyLayer(exo.RbfnnDobController(ARM, **gains), ARM)
        for k in range(100):
            qd = np.full(4, 0.02 * (-1) ** k)
            tau = layer.step(k * 1e-3, Q_HOLD + 1e-6 * (k % 2), qd, Q_HOLD, Z, Z, 1e-3)
            assert np.all(np.isfinite(tau)) and np.all(np.abs(tau) <= LIMIT + 1e-9)
            if layer.fault is not None:
                break
        results[k_l] = (layer.chatter_warnings, layer.fault)
    assert results[None] == (0, None)
    warnings, fault = results[1e4]
    assert warnings > 0 and fault is not None and fault["check"] == "chatter", results


# ---- round 3 (issue 31 items 1-3): a fault never makes the device push ----------------------


class Round3(Corrupting):
    """Corrupts the reading from ``start`` (``kind``: "flip" EP's q and q̇, "frame" the whole
    frame frozen) or the torque the plant gets ("frozen" for 0.1 s, "late" by 20 ms); records
    the layer's output, the true state and when the layer latched its fault."""

    def __init__(self, layer, kind: str, start: float = 1.0, counter: bool = False) -> None:
        super().__init__(layer, None)
        self.kind, self.start, self.counter = kind, start, counter
        self.k = 0
        self.queue: list[np.ndarray] = []
        self.frozen_tau: np.ndarray | None = None
        self.rows: list[tuple[float, np.ndarray, np.ndarray, np.ndarray, bool]] = []

    def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):
        on = t >= self.start - DT / 2
        true_q, true_qd = np.array(q), np.array(qd)
        mq, mqd = true_q.copy(), true_qd.copy()
        self.k += 1
        if on and self.kind == "flip":
            mq[2], mqd[2] = -mq[2], -mqd[2]
        if on and self.kind == "frame":
            if self.held is None:
                self.held = (mq.copy(), mqd.copy())
            mq, mqd = self.held[0].copy(), self.held[1].copy()
        seq = self.k if self.counter else None
        tau = np.array(self.layer.step(t, mq, mqd, q_ref, qd_ref, qdd_ref, dt, sequence=seq))
        self.rows.append((t, tau, true_q, true_qd, self.layer.fault is not None))
        self.queue.append(tau)
        if on and self.kind == "frozen" and t < self.start + 0.1:
            if self.frozen_tau is None:
                self.frozen_tau = tau
            return self.frozen_tau
        if on and self.kind == "late":
            return self.queue[-41]  # 40 steps of 0.5 ms
        return tau


STILL = np.array([0.3, 0.5, 1.0, 0.1])


def standstill(t: float):
    return STILL, np.zeros(4), np.zeros(4)


def round3(kind: str, disturbance: Any = "none", counter: bool = False, reference=None, brake: bool = False):
    """The round-3 bench; ``brake``: the layer's ``brake=True`` and holding brakes in the plant
    (``exo.Brake()``: 20 ms, the effort limits), else neither."""
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, brake=brake)
    bench = Round3(layer, kind, counter=counter)
    hardware = exo.Hardware(brake=exo.Brake()) if brake else None
    res = exo.simulate(
        ARM, bench, duration=1.5, dt=DT, disturbance=disturbance, reference=reference, hardware=hardware
    )
    return res, layer, bench


@pytest.mark.parametrize("disturbance", ["none", "paper"])
def test_sign_flipped_encoder_is_detected_at_once_and_the_hold_does_not_push(disturbance):
    res, layer, bench = round3("flip", disturbance)
    f = layer.fault
    assert (f["check"], f["joint"]) == ("position_implausible", 2)
    assert f["time"] == pytest.approx(1.0, abs=DT / 2), "detected at the first flipped reading"
    assert layer.trusted == ([True, True, False, True], [True, True, False, True])
    before = [r for r in bench.rows if not r[4]][-1][2]  # the last trusted posture
    pushes = []
    for _, tau, q, qd, latched in bench.rows:
        if latched and qd[2] != 0.0:
            q_hat = q.copy()
            q_hat[2] = before[2]
            g = ARM.gravity(q_hat)[2]
            s = math.copysign(1.0, qd[2])
            pushes.append(tau[2] * s - max(0.0, g * s))
    assert pushes and max(pushes) <= 1e-9, f"the hold pushed along EP's velocity by {max(pushes)} N·m"


def test_whole_frame_frozen_without_a_counter_is_stale_within_20_ms():
    res, layer, _ = round3("frame", "none", reference=standstill)
    f = layer.fault
    assert f["check"] == "stale_reading" and f["joint_name"] is None
    assert 1.0 < f["time"] <= 1.02
    assert layer.trusted == ([False] * 4, [False] * 4)


@pytest.mark.parametrize("kind", ["frozen", "late"])
def test_frozen_or_late_actuator_is_detected(kind):
    # The passive arm as the patient, without a brake (with one:
    # test_with_the_brake_the_arm_stays_where_the_layer_stopped_it).
    res, layer, _ = round3(kind, exo.disturbance.passive(), counter=True)
    f = layer.fault
    # The wrist's observer is fast (actuator_observer_rate ≈ 230 1/s on the light wrist, from
    # the model): the actuator check names both on WY, the late torque at 20 ms (before the
    # wrist reaches its speed limit, which latched first at 37.5 ms with 50 1/s on every joint),
    # the frozen one at 40 ms.
    assert f is not None and (f["check"], f["joint"]) == ("actuator_implausible", 3), f
    assert 1.0 < f["time"] <= (1.02 if kind == "late" else 1.04) + 1e-9
    lower, upper = ARM.position_limits
    if kind == "late":
        # Measured, not wanted: without a brake the hold's damping through the 20 ms-late
        # actuator rings the wrist up after the stop, and the run diverges (docs/safety.md,
        # fault matrix; with exo.Brake() it completes in range). Until the stop the arm is in
        # range.
        stop = res.t <= f["time"]
        assert np.all(res.q[stop] >= lower) and np.all(res.q[stop] <= upper)
        return
    assert np.all(res.q >= lower) and np.all(res.q <= upper), "no excursion"


def excursion_after_stop(res, fault) -> np.ndarray:
    """Per joint, the largest distance of the true arm from where it was at the stop, rad."""
    k = int(np.searchsorted(res.t, fault["time"]))
    return np.max(np.abs(res.q[k:] - res.q[k]), axis=0)


def outside_range(res) -> float:
    """The farthest the true arm went past its range, rad (< 0: inside by that much)."""
    lower, upper = (np.asarray(x) for x in ARM.position_limits)
    return float(np.max(np.maximum(lower - res.q, res.q - upper)))


# (kind, patient, reference, counter, bound on the excursion after the stop with the brake, rad)
# Measured (docs/safety.md, fault matrix): EP sign flip 0.030 / 0.014 rad (1.61 / 0.89 without
# a brake); whole frame frozen at standstill 0; actuator 20 ms late 0.041 rad (the wrist, before
# the 20 ms brake engages; 0.161 when the speed stop at 37.5 ms came first; without a brake the
# run diverges); actuator frozen 0.020 rad.
BRAKED_ROWS = [
    ("flip", "none", None, False, 0.05),
    ("flip", "paper", None, False, 0.05),
    ("frame", "none", standstill, False, 0.01),
    ("late", "passive", None, True, 0.05),
    ("frozen", "passive", None, True, 0.05),
]


@pytest.mark.parametrize(("kind", "patient", "reference", "counter", "bound"), BRAKED_ROWS)
def test_with_the_brake_the_arm_stays_where_the_layer_stopped_it(kind, patient, reference, counter, bound):
    """The faults whose hold lets the arm move (a distrusted joint gets gravity only; a late
    actuator rings the wrist up) with the plant's brake (``exo.Brake()``: 20 ms, the effort
    limits) asked for by the layer (``brake=True``): the run completes, the arm stays in its
    range, and moves at most ``bound`` after the stop."""
    disturbance = exo.disturbance.passive() if patient == "passive" else patient
    res, layer, bench = round3(kind, disturbance, counter=counter, reference=reference, brake=True)
    f = layer.fault
    assert f is not None and 1.0 <= f["time"] <= 1.05, f
    assert res.status == "ok", (res.status, f)
    assert layer.brake, "the layer asks for the brake while latched"
    moved = excursion_after_stop(res, f)
    print(
        f"{kind}, {patient}: {f['check']} at {f['time']:.4f} s, moved after the stop {np.round(moved, 4)} rad"
    )
    assert moved.max() <= bound, moved
    assert outside_range(res) < 0.0, "inside the range"
    torques = np.array([r[1] for r in bench.rows])
    assert np.all(np.isfinite(torques)) and np.all(np.abs(torques) <= np.asarray(LIMIT) + 1e-9)


@pytest.mark.parametrize("kind", ["flip", "late"])
def test_without_the_brake_the_same_faults_move_the_arm(kind):
    """The same two runs without a brake, so the bounds above are the brake's: the sign-flipped
    EP falls 1.6 rad past its range; the late actuator's run diverges after the stop."""
    if kind == "flip":
        res, layer, _ = round3("flip", "none")
        assert excursion_after_stop(res, layer.fault)[2] > 1.0 and outside_range(res) > 0.1
    else:
        res, layer, _ = round3("late", exo.disturbance.passive(), counter=True)
        assert res.status == "diverged", res.status


def test_a_controller_objects_brake_must_be_a_bool():
    class Asks:
        brake = "yes"

        def reset(self):
            pass

        def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):
            return np.zeros(4)

    with pytest.raises(exo.ValidationError, match="controller.brake: expected True or False, got 'yes'"):
        exo.simulate(ARM, Asks(), duration=0.01, dt=DT, hardware=exo.Hardware(brake=exo.Brake()))


@pytest.mark.parametrize("bits", [8, 16, 32])
def test_a_wrapping_counter_is_not_a_fault(bits):
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, sequence_bits=bits, actuator_tolerance=0.0)
    q = np.array([0.3, 0.5, 1.0, 0.1])
    top = 2**bits - 1
    seq = top - 3
    for k in range(10):
        layer.step(k * DT, q + 1e-6 * k, np.zeros(4), q, np.zeros(4), np.zeros(4), DT, sequence=seq)
        seq = 0 if seq == top else seq + 1
    assert layer.fault is None
    layer.step(10 * DT, q, np.zeros(4), q, np.zeros(4), np.zeros(4), DT, sequence=top)
    assert layer.fault["check"] == "stale_reading" and layer.fault["value"] == 0.0


def test_stepping_without_a_counter_warns_once():
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM)
    q = np.array([0.3, 0.5, 1.0, 0.1])
    with pytest.warns(exo.SafetyWarning, match="without a sequence counter") as caught:
        for k in range(3):
            layer.step(k * DT, q + 1e-6 * k, np.zeros(4), q, np.zeros(4), np.zeros(4), DT)
    assert len([w for w in caught if issubclass(w.category, exo.SafetyWarning)]) == 1
    other = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", exo.SafetyWarning)
        other.step(0.0, q, np.zeros(4), q, np.zeros(4), np.zeros(4), DT, sequence=1)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"sequence_bits": 7}, "sequence_bits"),
        ({"actuator_window": 0.0}, "actuator_window"),
        ({"actuator_observer_rate": 0.0}, "actuator_observer_rate.*joint SR"),
        ({"actuator_observer_rate": [50.0, 50.0, 50.0, 2000.0]}, "actuator_observer_rate.*joint WY"),
        ({"actuator_observer_rate": float("nan")}, "actuator_observer_rate"),
    ],
)
def test_round3_thresholds_are_validated(kwargs, match):
    with pytest.raises(exo.ValidationError, match=match):
        exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, **kwargs)


def test_the_actuator_observer_rate_is_per_joint_and_fast_on_the_light_wrist():
    rate = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM).config["actuator_observer_rate"]
    assert rate.shape == (4,) and np.all((rate >= 10.0) & (rate <= 400.0)), rate
    assert rate[3] > 3.0 * rate[1], "the wrist (3.6 g·m²) gets the fast observer"
    given = [40.0, 40.0, 80.0, 300.0]
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, actuator_observer_rate=given)
    assert layer.config["actuator_observer_rate"] == pytest.approx(given)
