"""The safety layer: wraps a built-in controller with torque saturation, an optional torque-rate
limit, joint position and velocity envelopes (soft zone + protective stop), sensor plausibility
checks (NaN, range, jump, stuck, frozen at standstill, drift, velocity consistency, an optional
sequence counter), a windowed deadline watchdog, chatter detection and a latched fault with a
safe state that holds (stiffness and damping around the last trusted posture, gravity
compensation, rate-limited, optional brake), cleared only under guard. See docs/safety.md.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from . import _core
from .controllers import Controller
from .errors import SafetyWarning, ValidationError, joints_named
from .model import ArmModel

__all__ = ["SafetyLayer", "THRESHOLDS"]

Array = np.ndarray

#: What each threshold means, its unit and default (documentation; the names themselves are the
#: binding's, ``exo._core.SAFETY_THRESHOLD_KEYS``, and a test keeps the two in step).
_DESCRIPTIONS: dict[str, str] = {
    "effort_limit": "N·m, (n,) or scalar; torque saturation. Default: the nominal effort limits.",
    "torque_rate_limit": "N·m/s; |Δτ| ≤ rate·dt per step. Default None (off); usual 100–1e4.",
    "position_lower": "rad; hard lower limit (protective stop). Default: the nominal limits.",
    "position_upper": "rad; hard upper limit (protective stop). Default: the nominal limits.",
    "soft_margin": "rad; soft zone inside each limit. Default 10 % of the range.",
    "soft_stiffness": "N·m/rad; restoring stiffness in the soft zone. Default effort / soft_margin.",
    "soft_damping": "N·m·s/rad; damping towards the limit. Default 2√(k·M_ii) (critical).",
    "velocity_limit": "rad/s; hard velocity limit (protective stop). Default: the nominal limits.",
    "velocity_soft": "rad/s; start of the velocity soft zone. Default 0.8 × velocity_limit.",
    "velocity_damping": "N·m·s/rad; brake above velocity_soft. Default = soft_damping.",
    "position_plausible_margin": "rad; beyond limit + margin a reading is a sensor fault. Default 25 % of range.",
    "velocity_plausible": "rad/s; faster readings are sensor faults. Default 3 × velocity_limit.",
    "jump_allowance": "rad; noise allowance of the jump check. Default 0.005.",
    "stuck_steps": "steps; repeated reading while the velocity reading says the joint moves → "
    "stuck encoder (0 disables). Default 20.",
    "stuck_speed": "rad/s; measured speed that counts as motion for the stuck check. Default 0.1.",
    "frozen_travel": "rad; motion the model predicts from the torque change while a reading repeats "
    "exactly, past which it is frozen (0 disables). Default 0.005; usual 1e-3 – 0.05.",
    "frozen_torque_allowance": "N·m; torque change a frozen reading may hide (the patient's effort). "
    "Default 5 % of effort_limit.",
    "drift_tolerance": "rad; |Δq − ∫q̇ dt| over drift_window past which the position drifts. Default 0.01.",
    "velocity_check_tolerance": "rad; the same over velocity_check_window: a velocity reading "
    "inconsistent with the position's change. Default 0.01.",
    "deadline": "s; watchdog deadline per cycle (step_timed). Default None (= dt).",
    "overrun_limit": "overruns within overrun_window cycles that latch a fault (≥ 1). Default 3.",
    "overrun_window": "cycles; window of the watchdog (overrun_limit ≤ window ≤ 64). Default 10: "
    "2 overruns in every 3 cycles trip.",
    "max_cycle_factor": "one cycle longer than this × deadline trips at once (≥ 1). Default 10.",
    "stale_limit": "readings whose sequence counter did not advance, consecutively, that latch a "
    "stale_reading fault (≥ 1); backwards trips at once. Default 2.",
    "drift_window": "s; window of the drift check (> 0). Default 0.1.",
    "velocity_check_window": "s; window of the velocity-consistency check (> 0). Default 0.02.",
    "chatter_window": "steps; window of the chatter detector (1 – 64). Default 20.",
    "chatter_warn": "torque sign reversals at the limit within the window that count a chatter warning "
    "(chatter_warnings). Default 4.",
    "chatter_limit": "reversals at the limit within the window that latch a chatter fault "
    "(warn ≤ limit ≤ window). Default 16.",
    "control_period": "s; the period the layer runs at: the hold's discrete-time stability is checked "
    "on construction (unstable gains refused). Default None (not checked; gains scaled at run time).",
    "min_safe_time": "s; least time in the safe state before clear_fault may clear (≥ 0). Default 0.5.",
    "brake": "bool; the device has a brake: brake is True while a fault is latched. Default False.",
    "safe_mode": "'hold' (stiffness and damping around the last trusted posture with gravity "
    "compensation of the nominal model, default) or 'zero_torque'.",
    "hold_damping": "N·m·s/rad; damping of the hold mode. Default = soft_damping.",
    "hold_stiffness": "N·m/rad; position stiffness of the hold around the last trusted posture. "
    "Default = soft_stiffness.",
    "sequence_bits": "bits (8 – 64); the sequence counter counts modulo 2**bits and wraps without "
    "a fault. Default 64.",
    "stale_frame_limit": "readings; without a counter, a whole frame (every q and q̇) repeating "
    "exactly this many times is a stale_reading (0 disables). Default 10.",
    "actuator_tolerance": "N·m; change of the momentum observer's residual (torque felt beyond the "
    "commanded one) within actuator_window that latches actuator_implausible (0 disables). "
    "Default 5 % of effort_limit.",
    "actuator_window": "s; window of the actuator check (> 0). Default 0.02.",
    "actuator_observer_rate": "1/s; bandwidth K_o of the actuator check's momentum observer per joint "
    "(> 0, ≤ 1000; at run time at most 0.5/dt): the residual follows a torque not applied with time "
    "constant 1/K_o and carries the velocity error with gain K_o. Default from the model: "
    "0.5·actuator_tolerance / (max Σ_j |M_ij| · 0.034 rad/s), within [10, 400] (default arm ≈ 57, 43, 55, 230).",
}

#: The thresholds :class:`SafetyLayer` takes (keyword arguments), with unit and default.
THRESHOLDS: dict[str, str] = {k: _DESCRIPTIONS.get(k, "") for k in _core.SAFETY_THRESHOLD_KEYS}


class SafetyLayer(Controller):
    """``controller`` (a built-in exo controller) inside the safety layer.

    Every step returns a finite torque within ``effort_limit``: the controller's torque plus the
    soft-zone torques, saturated (and rate-limited if ``torque_rate_limit`` is set) — or, once a
    check has failed, the safe output (``safe_mode``): the hold keeps the last trusted posture
    with stiffness, damping and gravity compensation, soft limits active, ramped at the rate
    limit. A failed check latches a fault: :attr:`fault` reads it (a dict ``{"check", "joint",
    "time", "value"}`` or ``None``), :attr:`hold_fault` a sensor failure seen during the hold,
    :attr:`trusted` which readings the hold trusts, :attr:`brake` whether to engage a brake.
    :meth:`clear_fault` clears it only when it is safe (guarded; refused with an
    :class:`exo.SimulationError` naming the reason). ``step`` accepts any reading, including NaN:
    a bad reading latches a fault instead of raising; ``sequence`` passes the reading's counter
    (a frozen bus frame is detected). :meth:`step_timed` also feeds the deadline watchdog.
    The thresholds (keyword arguments) are listed in :data:`THRESHOLDS`; defaults derive from
    the ``nominal`` model's limits and inertias, and no limit may exceed the model's.
    :meth:`set_config` tightens them at run time. The layer holds a copy of ``controller``
    (:attr:`controller` returns a snapshot of it); ``copy.copy`` is a full copy. Works with
    :func:`exo.simulate`.
    """

    __slots__ = ("name", "_joint_names", "_warned")

    def __init__(self, controller: Controller, nominal: ArmModel, **thresholds: Any) -> None:
        if not isinstance(controller, Controller):
            raise ValidationError(
                f"controller: expected a built-in exo controller (RbfnnDobController, PidController, "
                f"ComputedTorqueController), got {type(controller).__name__}"
            )
        if isinstance(controller, SafetyLayer):
            raise ValidationError(
                "controller: expected a controller that is not already inside a SafetyLayer"
            )
        if not isinstance(nominal, ArmModel):
            raise ValidationError(f"nominal: expected an exo.ArmModel, got {type(nominal).__name__}")
        # The binding checks the thresholds (names, shapes, ranges) where they enter.
        self._joint_names = nominal.joint_names
        with joints_named(self._joint_names):
            self._inner = _core.Controller.safety_layer(controller._inner, nominal._inner, dict(thresholds))
        self.name = f"safe_{controller.name}"
        self._warned = False

    def _warn_without_counter(self, sequence: int | None) -> None:
        if sequence is None and not self._warned:
            self._warned = True
            warnings.warn(
                f"{self.name}: stepped without a sequence counter (sequence=None): a frozen bus "
                f"frame is then only seen as a whole frame repeating exactly for "
                f"stale_frame_limit readings, and a frame repeating at rest trips there; pass the "
                f"reading's counter (docs/safety.md)",
                SafetyWarning,
                stacklevel=3,
            )

    def step(
        self,
        t: float,
        q: Any,
        qd: Any,
        q_ref: Any,
        qd_ref: Any,
        qdd_ref: Any,
        dt: float,
        sequence: int | None = None,
    ) -> Array:
        """One step (see :meth:`Controller.step`); ``sequence``: the reading's sequence counter
        or timestamp (an integer ≥ 0) if the device sends one. It must advance with every
        reading: ``stale_limit`` consecutive repeats (or one step backwards) latch a
        ``"stale_reading"`` fault — a bus value frozen while the arm holds still. Without it the
        first step warns (:class:`exo.SafetyWarning`, once per layer)."""
        self._warn_without_counter(sequence)
        return self._inner.step(t, q, qd, q_ref, qd_ref, qdd_ref, dt, sequence)

    def step_timed(
        self,
        t: float,
        q: Any,
        qd: Any,
        q_ref: Any,
        qd_ref: Any,
        qdd_ref: Any,
        dt: float,
        cycle_time: float,
        sequence: int | None = None,
    ) -> Array:
        """As :meth:`step`, first feeding the watchdog with ``cycle_time``, the measured duration of
        the previous control cycle, s. ``overrun_limit`` overruns (cycle_time > deadline, or a
        non-finite or negative cycle_time) within the last ``overrun_window`` cycles, or one cycle
        longer than ``max_cycle_factor`` × deadline, latch a ``"deadline"`` fault."""
        self._warn_without_counter(sequence)
        return self._inner.step_timed(t, q, qd, q_ref, qd_ref, qdd_ref, dt, cycle_time, sequence)

    @property
    def fault(self) -> dict[str, Any] | None:
        """The latched fault ``{"check": str, "joint": int, "joint_name": str | None, "time": s,
        "value": float}``, or None. ``joint`` is the 0-based index and ``joint_name`` the model's
        name of the joint the check is about, None for the checks of the whole step
        (invalid_time, controller, deadline, stale_reading; ``joint`` is 0 there).

        ``check`` is one of non_finite_position, non_finite_velocity, position_implausible,
        velocity_implausible, position_jump, encoder_stuck, position_limit, velocity_limit,
        non_finite_reference, invalid_time, controller, deadline, stale_reading, frozen_reading,
        position_drift, velocity_inconsistent, actuator_implausible, chatter."""
        return self._named(self._inner.fault)

    def _named(self, fault: dict[str, Any] | None) -> dict[str, Any] | None:
        if fault is None:
            return None
        per_joint = fault.pop("per_joint")
        fault["joint_name"] = self._joint_names[fault["joint"]] if per_joint else None
        return fault

    @property
    def hold_fault(self) -> dict[str, Any] | None:
        """The first sensor failure seen while the fault was latched (e.g. a reading that froze
        during the hold), as :attr:`fault`, or None."""
        return self._named(self._inner.hold_fault)

    @property
    def trusted(self) -> tuple[list[bool], list[bool]]:
        """Per joint, whether the safe state trusts the (position, velocity) readings."""
        trusted = self._inner.trusted
        assert trusted is not None
        return trusted

    @property
    def brake(self) -> bool:
        """Whether the device should engage its brake: ``brake=True`` and a fault latched."""
        return self._inner.brake

    @property
    def chatter_warnings(self) -> int:
        """Steps since reset with ``chatter_warn`` or more torque sign reversals at the effort
        limit within ``chatter_window`` (full-torque chatter, e.g. from a huge K_l)."""
        return self._inner.chatter_warnings

    def clear_fault(self, keep_adaptation: bool = False) -> None:
        """Clear the latched fault if it is safe to leave the safe state: at least
        ``min_safe_time`` in it (and since the last sensor failure seen in it), the last reading
        plausible and inside the envelope, every distrusted sensor seen healthy again. Raises
        :class:`exo.SimulationError` naming the reason otherwise (nothing changes). The wrapped
        controller's adaptive states (weights, observer, integrals) are reset unless
        ``keep_adaptation`` is True (explicit: what it learnt before the fault may be stale).
        Without a fault this does nothing."""
        with joints_named(self._joint_names):
            self._inner.clear_fault(keep_adaptation)

    def set_config(self, **thresholds: Any) -> None:
        """Change thresholds at run time (keywords of :data:`THRESHOLDS`): validated as on
        construction, and limits (effort, velocity, position range, torque rate) may only be
        tightened — loosening one raises :class:`exo.ValidationError` and changes nothing."""
        with joints_named(self._joint_names):
            self._inner.set_config(dict(thresholds))

    @property
    def config(self) -> dict[str, Any]:
        """The thresholds in use (the keys of :data:`THRESHOLDS`)."""
        cfg = self._inner.safety_config()
        assert cfg is not None
        return cfg

    @property
    def saturated_steps(self) -> int:
        """Steps since reset in which the saturation or the rate limit changed the torque."""
        counters = self._inner.safety_counters
        return 0 if counters is None else counters[0]

    @property
    def envelope_steps(self) -> int:
        """Steps since reset in which a soft zone added a torque."""
        counters = self._inner.safety_counters
        return 0 if counters is None else counters[1]

    @property
    def controller(self) -> _core.Controller | None:
        """A snapshot of the wrapped controller's engine (weights, observer, …)."""
        return self._inner.wrapped()

    def __repr__(self) -> str:
        return f"SafetyLayer({self.name}, fault={self.fault})"
