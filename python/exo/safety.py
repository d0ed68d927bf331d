"""The safety layer: wraps a built-in controller with torque saturation, an optional torque-rate
limit, joint position and velocity envelopes (soft zone + protective stop), sensor plausibility
checks, a deadline watchdog and a latched fault with a defined safe output. See docs/safety.md.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .controllers import Controller
from .errors import ValidationError
from .model import ArmModel

__all__ = ["SafetyLayer", "THRESHOLDS"]

Array = np.ndarray

#: What each threshold means, its unit and default (documentation; the names themselves are the
#: binding's, ``exo._core.SAFETY_THRESHOLD_KEYS``, and a test keeps the two in step).
_DESCRIPTIONS: dict[str, str] = {
    "effort_limit": "N·m, (4,) or scalar; torque saturation. Default: the nominal effort limits.",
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
    "stuck_steps": "steps; repeated reading under motion → stuck encoder (0 disables). Default 20.",
    "stuck_speed": "rad/s; speed that counts as motion for the stuck check. Default 0.1.",
    "deadline": "s; watchdog deadline per cycle (step_timed). Default None (= dt).",
    "overrun_limit": "consecutive overruns that latch a fault (≥ 1). Default 3.",
    "safe_mode": "'hold' (gravity compensation of the nominal model + damping, default) or 'zero_torque'.",
    "hold_damping": "N·m·s/rad; damping of the hold mode. Default = soft_damping.",
}

#: The thresholds :class:`SafetyLayer` takes (keyword arguments), with unit and default.
THRESHOLDS: dict[str, str] = {k: _DESCRIPTIONS.get(k, "") for k in _core.SAFETY_THRESHOLD_KEYS}


class SafetyLayer(Controller):
    """``controller`` (a built-in exo controller) inside the safety layer.

    Every step returns a finite torque within ``effort_limit``: the controller's torque plus the
    soft-zone torques, saturated (and rate-limited if ``torque_rate_limit`` is set) — or, once a
    check has failed, the safe output (``safe_mode``). A failed check latches a fault:
    :attr:`fault` reads it (a dict ``{"check", "joint", "time", "value"}`` or ``None``),
    :meth:`clear_fault` clears it. ``step`` accepts any reading, including NaN: a bad reading
    latches a fault instead of raising. :meth:`step_timed` also feeds the deadline watchdog.
    The thresholds (keyword arguments) are listed in :data:`THRESHOLDS`; defaults derive from
    the ``nominal`` model's limits and inertias. The layer holds a copy of ``controller``
    (:attr:`controller` returns a snapshot of it). Works with :func:`exo.simulate`.
    """

    __slots__ = ("name",)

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
        self._inner = _core.Controller.safety_layer(controller._inner, nominal._inner, dict(thresholds))
        self.name = f"safe_{controller.name}"

    def step_timed(
        self, t: float, q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any, dt: float, cycle_time: float
    ) -> Array:
        """As :meth:`step`, first feeding the watchdog with ``cycle_time``, the measured duration of
        the previous control cycle, s. ``overrun_limit`` consecutive overruns (cycle_time >
        deadline, or a non-finite or negative cycle_time) latch a ``"deadline"`` fault."""
        return self._inner.step_timed(t, q, qd, q_ref, qd_ref, qdd_ref, dt, cycle_time)

    @property
    def fault(self) -> dict[str, Any] | None:
        """The latched fault ``{"check": str, "joint": int, "time": s, "value": float}``, or None.

        ``check`` is one of non_finite_position, non_finite_velocity, position_implausible,
        velocity_implausible, position_jump, encoder_stuck, position_limit, velocity_limit,
        non_finite_reference, invalid_time, controller, deadline."""
        return self._inner.fault

    def clear_fault(self) -> None:
        """Clear the latched fault and the plausibility history; the wrapped controller keeps its state."""
        self._inner.clear_fault()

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
