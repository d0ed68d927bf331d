"""Discrete-time stability of a controller's gains on an arm at a control period:
:func:`check_stability` (exo-core ``stability_margins``, docs/own-arm.md §3) and the
:class:`exo.StabilityWarning` that :func:`exo.simulate` issues for gains past the limit.

The model (``crates/exo-core/src/controller/stability.rs``): zero-order hold on the torque, the
arm M(q) q̈ = τ at a frozen posture, and the torque the controller applies at once to the sampled
error. A joint's margin is limit / actual, the smallest over 512 postures of the joint ranges;
it includes the joint's own loop dt·K_v / M_eff, its share of the fastest *coupled* velocity
mode of dt·M⁻¹K_v, and the stiffness condition K_x·dt < 2·K_v. Below 1 the joint is past its
limit; ``for_arm`` gains keep every margin ≥ 1 / :data:`FIT_SAFETY` = 2.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Any

from . import _core
from ._validate import positive
from .errors import StabilityWarning, ValidationError
from .hardware import as_hardware, ideal
from .model import ArmModel

__all__ = ["JointMargin", "StabilityReport", "check_stability", "warn_if_unstable", "FIT_SAFETY"]

#: The fraction of each joint's stability limit the ``for_arm`` gains use (margins ≥ 1 / 0.5 = 2).
FIT_SAFETY: float = float(_core.FIT_SAFETY)


@dataclass(frozen=True)
class JointMargin:
    """One joint's discrete-time stability margin: ``margin`` = limit / actual (dimensionless,
    at most 1e6), ``stable`` = margin ≥ 1. Checked through hardware, also ``torque_ripple``:
    the RMS torque (N·m) that the encoder's quantisation and noise cause through the loop at
    the joint's worst posture (infinite where the loop is unstable; None without hardware)."""

    joint: str
    margin: float
    stable: bool
    torque_ripple: float | None = None


@dataclass(frozen=True)
class StabilityReport:
    """The result of :func:`check_stability`.

    Attributes:
        joints: per joint, by name and in chain order, its :class:`JointMargin`.
        dt: the control period checked, s.
        coupled_margin: the whole arm's sampled velocity loop, its joints' modes together:
            2 / λ_max(dt·K_v^½ M⁻¹ K_v^½ (+ dt·K_d for computed torque)), the smallest over the
            joint ranges (exo-core ``coupled_margin``); below 1 the fastest coupled mode is past
            its limit.
        stable: every joint's margin ≥ 1 and the coupled margin ≥ 1. (Each joint is charged its
            share of the fastest coupled mode, so a coupled margin < 1 shows in some joint's
            margin too; always so without rates through the model, RBFNN-DOB and PID.)
        worst: the joint with the smallest margin.
        hardware: the :class:`exo.Hardware` the margins were computed through (None: the ideal
            loop, the exact state and the torque at once).
    """

    joints: dict[str, JointMargin]
    dt: float
    coupled_margin: float
    stable: bool
    worst: JointMargin
    hardware: Any = None

    @property
    def margins(self) -> dict[str, float]:
        """The margins by joint name."""
        return {name: m.margin for name, m in self.joints.items()}

    @property
    def unstable(self) -> list[JointMargin]:
        """The joints past their limit (margin < 1), in chain order."""
        return [m for m in self.joints.values() if not m.stable]

    def __str__(self) -> str:
        body = ", ".join(f"{m.joint} {m.margin:.3g}" for m in self.joints.values())
        body += f"; coupled {self.coupled_margin:.3g}"
        verdict = "stable" if self.stable else "past the limit: " + ", ".join(m.joint for m in self.unstable)
        return f"stability margins at dt = {self.dt:g} s: {body} ({verdict})"


def _controller_inner(controller: Any) -> Any:
    from .controllers import Controller  # at call time: exo.controllers imports this module

    if isinstance(controller, Controller):
        return controller._inner
    if isinstance(controller, _core.Controller):
        return controller
    raise ValidationError(
        "controller: expected an exo built-in controller (RbfnnDobController, PidController, "
        f"ComputedTorqueController or a SafetyLayer of one), got {type(controller).__name__}"
    )


def check_stability(
    controller: Any, arm: ArmModel, dt: float = 1e-3, hardware: Any = None
) -> StabilityReport:
    """Each joint's discrete-time stability margin of ``controller``'s gains on ``arm`` (the
    plant; :class:`exo.ArmModel` of the controller's joint count) at control period ``dt`` (s),
    by joint name (module docs). A :class:`exo.SafetyLayer` is checked by the controller it wraps.

    With ``hardware`` (a preset name, an :class:`exo.Hardware` or its dict form) the loop model
    carries its sensor and actuator delays, the velocity estimator's dynamics, the current loop
    and the joints' viscous friction, and each joint gets the torque ripple of the encoder
    (exo-core ``hardware_margins``; docs/own-arm.md, "Margins through the hardware"). Ideal
    hardware gives the margins without it.

    >>> import exo
    >>> arm = exo.ArmModel()
    >>> exo.check_stability(exo.RbfnnDobController(arm), arm, 1e-3).worst.joint
    'WY'
    """
    inner = _controller_inner(controller)
    if not isinstance(arm, ArmModel):
        raise ValidationError(f"arm: expected an exo.ArmModel, got {type(arm).__name__}")
    dt = positive("dt", dt, unit="s")
    hw = as_hardware(hardware)
    if hw is None or hw == ideal():
        margins, coupled = _core.stability_margins(inner, arm._inner, dt)
        ripple = [None] * len(margins)
    else:
        got = _core.hardware_margins(inner, arm._inner, dt, hw._inner)
        margins, coupled, ripple = got["margins"], got["coupled"], [float(x) for x in got["torque_ripple"]]
    joints = {
        name: JointMargin(name, float(m), bool(m >= 1.0), r)
        for name, m, r in zip(arm.joint_names, margins, ripple)
    }
    worst = min(joints.values(), key=lambda m: m.margin)
    stable = all(m.stable for m in joints.values()) and coupled >= 1.0
    return StabilityReport(
        joints=joints, dt=dt, coupled_margin=float(coupled), stable=stable, worst=worst, hardware=hw
    )


def warn_if_unstable(controller: Any, plant: ArmModel, dt: float, *, stacklevel: int = 3) -> None:
    """Issues :class:`exo.StabilityWarning` naming every joint of ``plant`` whose margin for
    ``controller``'s gains at ``dt`` is below 1 (nothing for a user-defined controller)."""
    try:
        inner = _controller_inner(controller)
    except ValidationError:
        return
    if inner.n_joints != plant.n_joints:
        return  # exo.simulate refuses the run, naming both counts
    report = check_stability(inner, plant, dt)
    if report.stable:
        return
    name = getattr(controller, "name", "controller")
    bad = ", ".join(f"{m.joint} (margin {m.margin:.2g})" for m in report.unstable)
    warnings.warn(
        f"{name}: the gains are past the discrete-time stability limit at dt = {dt:g} s on joint(s) "
        f"{bad} of this plant; expect chatter or divergence there. Fit them with "
        f"{type(controller).__name__}.for_arm(arm, dt) or lower dt (exo.check_stability).",
        StabilityWarning,
        stacklevel=stacklevel,
    )
