"""Rehabilitation modes on the adaptive core (issue 33, ``docs/modes.md``).

The mode objects — :class:`Tracking`, :class:`Transparent`, :class:`Impedance`,
:class:`AssistAsNeeded` — are given to :class:`exo.RbfnnDobController` (``mode=``) and to its
:meth:`~exo.RbfnnDobController.set_mode` (online, bumpless: the torque moves by at most the rate
limit × dt at a switch). The controller then runs exo-core's ``ModalController``: the same
network weights ω̂ and observer state D̂ in every mode, and the patient-effort estimate
:attr:`~exo.RbfnnDobController.effort`. The modes other than Tracking compensate the *device
alone* (:func:`device_arm` for the default arm).

Patients that move by themselves: :func:`voluntary_patient` (a built-in disturbance) with a
:class:`CapacitySchedule` over a session of repetitions. :class:`ModeSchedule` switches a
controller's mode at given times during a run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from ._validate import number
from .errors import ValidationError, joints_named
from .model import ArmModel

__all__ = [
    "MODE_NAMES",
    "SWITCH_RATE_LIMIT",
    "AAN_WALL",
    "Mode",
    "Tracking",
    "Transparent",
    "Impedance",
    "AssistAsNeeded",
    "mode_from",
    "make_mode",
    "device_arm",
    "device_of",
    "CapacitySchedule",
    "voluntary_patient",
    "ModeSchedule",
    "PATIENT_STIFFNESS",
    "PATIENT_DAMPING",
    "PATIENT_STRENGTH",
]

#: The modes' names; the record's ``mode`` column holds the index (0 tracking … 3 assist-as-needed).
MODE_NAMES: tuple[str, ...] = tuple(_core.MODE_NAMES)
#: Default switch rate limit, per joint, as a fraction of its effort limit per second (1/s).
SWITCH_RATE_LIMIT: float = _core.SWITCH_RATE_LIMIT

#: The voluntary patient's defaults on the default arm (SR, SP, EP, WY), docs/modes.md:
#: feedback stiffness K_h N·m/rad, damping B_h N·m·s/rad, maximal torque τ_max N·m.
PATIENT_STIFFNESS = (30.0, 30.0, 20.0, 3.0)
PATIENT_DAMPING = (3.0, 3.0, 2.0, 0.3)
PATIENT_STRENGTH = (60.0, 60.0, 30.0, 8.0)


def _per_joint(value: Any) -> Any:
    """A gain as the binding takes it: a float, or a float64 array."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_)):
        return float(value)
    return np.asarray(value, dtype=float) if isinstance(value, (list, tuple, np.ndarray)) else value


class Mode:
    """Base of the rehabilitation modes (the binding takes ``_spec()``: ``(name, params)``)."""

    name: str = ""

    def _spec(self) -> tuple[str, dict[str, Any]]:
        raise NotImplementedError


@dataclass(frozen=True)
class Tracking(Mode):
    """The paper's position tracker, eq. (58), bit for bit."""

    name = "tracking"

    def _spec(self) -> tuple[str, dict[str, Any]]:
        return ("tracking", {})


@dataclass(frozen=True)
class Transparent(Mode):
    """Zero-torque mode: the device compensates its own gravity, Coriolis and friction (RNEA of
    eq. (1) at q̈ = 0 on the device model) and a fraction ``inertia_compensation`` c_I (0–1;
    usual 0–0.2, 0.5 oscillates on the default arm) of its diagonal inertia times the measured
    acceleration. The patient's torque is not fought."""

    inertia_compensation: float = 0.0
    name = "transparent"

    def _spec(self) -> tuple[str, dict[str, Any]]:
        return ("transparent", {"inertia_compensation": _per_joint(self.inertia_compensation)})


@dataclass(frozen=True)
class Impedance(Mode):
    """A virtual spring-damper about the reference on top of the transparent part (Hogan 1985):
    ``stiffness`` K N·m/rad (≥ 0; usual 5–100 shoulder/elbow, 1–10 wrist), ``damping`` D
    N·m·s/rad (≥ 0; usual 0.5–10), scalars or one per joint; ``inertia_feedforward`` adds the
    device's diagonal inertia times q̈_d."""

    stiffness: Any
    damping: Any
    inertia_feedforward: bool = False
    name = "impedance"

    def _spec(self) -> tuple[str, dict[str, Any]]:
        return (
            "impedance",
            {
                "stiffness": _per_joint(self.stiffness),
                "damping": _per_joint(self.damping),
                "inertia_feedforward": self.inertia_feedforward,
            },
        )


#: Default rate ω_w of the assist-as-needed tunnel's wall, 1/s (:class:`AssistAsNeeded`): on the
#: default arm's assist-as-needed session it holds the path within 1 mm of the 0.05-rad tunnel
#: after the first half second (0.065 rad without a wall); dt·ω_w = 0.2 at 1 kHz.
AAN_WALL = 200.0


@dataclass(frozen=True)
class AssistAsNeeded(Mode):
    """Adaptive assistance that fades while the patient stays inside a tunnel about the path
    (Wolbrecht, Reinkensmeyer et al., IEEE TNSRE 2008): ``forgetting`` σ_a (≥ 0; usual 0.1–2,
    the weights decay at Ξ σ_a 1/s inside the tunnel), ``tunnel`` w rad (≥ 0; usual 0.02–0.2),
    ``bound`` b N·m on the learnt assistance (> 0; None: half of each joint's effort limit),
    ``wall`` ω_w 1/s, the rate of a critically damped wall on the position error beyond ±w
    (≥ 0; default :data:`AAN_WALL` = 200; 0: no wall, and the dead zone on z alone lets the path
    leave the tunnel on its way back; usual 100–300; a step of period dt runs it at most at
    0.5 / dt; docs/modes.md)."""

    forgetting: float = 0.3
    tunnel: Any = 0.05
    bound: Any = None
    wall: float = AAN_WALL
    name = "assist_as_needed"

    def _spec(self) -> tuple[str, dict[str, Any]]:
        if self.bound is None:
            raise ValidationError("bound: expected the assistance bound, N·m (resolved on the arm)")
        return (
            "assist_as_needed",
            {
                "forgetting": _per_joint(self.forgetting),
                "tunnel": _per_joint(self.tunnel),
                "bound": _per_joint(self.bound),
                "wall": self.wall,
            },
        )

    def on(self, effort_limits: Any) -> AssistAsNeeded:
        """This mode with ``bound`` resolved (None: half the ``effort_limits``, N·m)."""
        if self.bound is not None:
            return self
        return AssistAsNeeded(
            self.forgetting, self.tunnel, 0.5 * np.asarray(effort_limits, dtype=float), self.wall
        )


def _checked(name: str, mode: Any, effort_limits: Any = None) -> tuple[str, dict[str, Any]]:
    if not isinstance(mode, Mode):
        raise ValidationError(
            f"{name}: expected exo.Tracking(), exo.Transparent(), exo.Impedance(...) or "
            f"exo.AssistAsNeeded(...), got {mode!r}"
        )
    if isinstance(mode, AssistAsNeeded) and effort_limits is not None:
        mode = mode.on(effort_limits)
    return mode._spec()


def mode_from(spec: tuple[str, dict[str, Any]] | None) -> Mode | None:
    """The mode object of the binding's ``(name, params)``."""
    if spec is None:
        return None
    name, p = spec
    if name == "tracking":
        return Tracking()
    if name == "transparent":
        return Transparent(float(p["inertia_compensation"]))
    if name == "impedance":
        return Impedance(p["stiffness"], p["damping"], bool(p["inertia_feedforward"]))
    return AssistAsNeeded(float(p["forgetting"]), p["tunnel"], p["bound"], float(p["wall"]))


def make_mode(name: str, **params: Any) -> Mode:
    """The mode called ``name`` (one of :data:`MODE_NAMES`) with ``params`` (the CLI's and the
    batch configs' form; parameters not given keep the mode's defaults; Impedance's stiffness
    defaults to 20 N·m/rad and its damping to a tenth of the stiffness, s)."""
    if name not in MODE_NAMES:
        raise ValidationError(f"mode: expected one of {', '.join(MODE_NAMES)}, got {name!r}")
    known = {
        "tracking": (),
        "transparent": ("inertia_compensation",),
        "impedance": ("stiffness", "damping", "inertia_feedforward"),
        "assist_as_needed": ("forgetting", "tunnel", "bound", "wall"),
    }[name]
    extra = sorted(k for k, v in params.items() if v is not None and k not in known)
    if extra:
        raise ValidationError(
            f"{', '.join(extra)}: not a parameter of the {name} mode; expected {', '.join(known) or 'none'}"
        )
    given = {k: v for k, v in params.items() if v is not None}
    if name == "tracking":
        return Tracking()
    if name == "transparent":
        return Transparent(**given)
    if name == "impedance":
        k = given.pop("stiffness", 20.0)
        d = given.pop("damping", None)
        return Impedance(k, np.asarray(k, dtype=float) * 0.1 if d is None else d, **given)
    return AssistAsNeeded(**given)


def device_arm(height: float = 1.75, mass: float = 75.0) -> ArmModel:
    """The default exoskeleton **alone** (its links, motors and friction, without the human
    segments) for a subject of ``height`` m and ``mass`` kg: what the modes other than Tracking
    compensate on the default arm (exo-core ``device_arm``)."""
    return device_of(ArmModel(height, mass), None)  # height and mass validated as ArmModel does


def device_of(arm: ArmModel, device: ArmModel | None, name: str = "device") -> ArmModel:
    """``device`` (checked), or the device-alone model of the default ``arm``."""
    if device is not None:
        if not isinstance(device, ArmModel):
            raise ValidationError(
                f"{name}: expected an exo.ArmModel (the device alone), got {type(device).__name__}"
            )
        if device.n_joints != arm.n_joints:
            raise ValidationError(
                f"{name}: expected a device model of {arm.n_joints} joints (the arm's), got {device.n_joints}"
            )
        return device
    subject = getattr(arm, "_subject", None)
    if subject is None:
        raise ValidationError(
            f"{name}: expected the model of the device alone (an exo.ArmModel: its links, motors and "
            "friction without the patient's limb) for an arm that is not exo's default one, got None"
        )
    return ArmModel._wrap(_core.device_arm(*subject))


@dataclass(frozen=True)
class CapacitySchedule:
    """The patient's voluntary capacity over a session: ``start`` in the first repetition,
    ``end`` in the last (each in [0, 1]; 0 passive, 1 full strength), linear in the repetition
    index in between, over ``repetitions`` (≥ 1) of ``period`` s each (> 0). ``end`` > ``start``
    is recovery, ``end`` < ``start`` fatigue (exo-core ``CapacitySchedule``)."""

    start: float
    end: float
    repetitions: int = 1
    period: float = 1.0

    @classmethod
    def constant(cls, c: float) -> CapacitySchedule:
        """A constant capacity ``c``."""
        return cls(c, c, 1, 1.0)

    def repetition(self, t: Any) -> Any:
        """The repetition index at time ``t`` s (clamped to the session)."""
        k = np.floor(np.asarray(t, dtype=float) / self.period)
        return np.clip(np.nan_to_num(k), 0, self.repetitions - 1).astype(int)

    def at(self, t: Any) -> Any:
        """The capacity at time ``t`` s."""
        if self.repetitions <= 1:
            return np.full_like(np.asarray(t, dtype=float), self.start)
        return self.start + (self.end - self.start) * self.repetition(t) / (self.repetitions - 1)


def voluntary_patient(
    arm: ArmModel,
    intention: _core.Trajectory,
    *,
    device: ArmModel | None = None,
    reaction: float = 0.15,
    stiffness: Any = PATIENT_STIFFNESS,
    damping: Any = PATIENT_DAMPING,
    strength: Any = PATIENT_STRENGTH,
    capacity: CapacitySchedule | float = 1.0,
) -> _core.Disturbance:
    """A voluntary patient moving their own limb along ``intention`` (an :mod:`exo.trajectory`
    trajectory, e.g. :func:`exo.trajectory.min_jerk`), seen ``reaction`` s late (≥ 0; usual
    0.1–0.3):

    τ_h = sat_{c τ_max}(c [ID_limb(q_i, q̇_i, q̈_i) + K_h (q_i − q) + B_h (q̇_i − q̇)]),

    ID_limb the inverse dynamics of ``arm`` (limb and device, the lumped plant) minus
    ``device``'s (default: :func:`device_of`), ``stiffness`` K_h N·m/rad and ``damping`` B_h
    N·m·s/rad (≥ 0; usual 5–50 and 0.5–5), ``strength`` τ_max N·m (> 0), ``capacity`` c a
    number in [0, 1] or a :class:`CapacitySchedule`. The defaults are the default arm's
    (:data:`PATIENT_STIFFNESS`, …); give per-joint values for another arm. A built-in
    disturbance: pass it as ``disturbance=`` to :func:`exo.simulate`.
    """
    if not isinstance(arm, ArmModel):
        raise ValidationError(f"arm: expected an exo.ArmModel, got {type(arm).__name__}")
    if not isinstance(intention, _core.Trajectory):
        raise ValidationError(
            f"intention: expected an exo.trajectory trajectory, got {type(intention).__name__}"
        )
    dev = device_of(arm, device)
    if not isinstance(capacity, CapacitySchedule):
        c = number("capacity", capacity)
        capacity = CapacitySchedule.constant(c)
    reps = capacity.repetitions
    if isinstance(reps, bool) or not isinstance(reps, (int, np.integer)) or not 1 <= reps < 2**32:
        raise ValidationError(f"repetitions: expected an integer >= 1, got {reps!r}")
    with joints_named(arm.joint_names):
        return _core.voluntary_patient(
            arm._inner,
            dev._inner,
            intention,
            number("reaction", reaction, unit="s"),
            _per_joint(stiffness),
            _per_joint(damping),
            _per_joint(strength),
            number("start", capacity.start),
            number("end", capacity.end),
            int(reps),
            number("period", capacity.period, unit="s"),
        )


class ModeSchedule:
    """A controller with modes whose mode is switched at given times during a run:
    ``ModeSchedule(controller, [(t_0, mode_0), (t_1, mode_1), …])``, times in s, increasing;
    at the first step at or after t_k the controller switches to mode_k (bumplessly). The
    controller is an :class:`exo.RbfnnDobController` built with a mode, or an
    :class:`exo.SafetyLayer` around one. Runs through :func:`exo.simulate` as a Python
    controller (with the GIL); the wrapped controller keeps its final state.
    """

    def __init__(self, controller: Any, schedule: Sequence[tuple[float, Mode]]) -> None:
        inner = getattr(controller, "_inner", None)
        if not isinstance(inner, _core.Controller) or inner.mode is None:
            raise ValidationError(
                "controller: expected an exo.RbfnnDobController built with a mode (or a SafetyLayer "
                f"around one), got {type(controller).__name__}"
            )
        times: list[float] = []
        modes: list[tuple[str, dict[str, Any]]] = []
        for i, item in enumerate(schedule):
            if not (isinstance(item, (tuple, list)) and len(item) == 2):
                raise ValidationError(f"schedule[{i}]: expected a pair (time s, mode), got {item!r}")
            t = number(f"schedule[{i}] time", item[0], unit="s")
            if not math.isfinite(t) or (times and t <= times[-1]):
                raise ValidationError(
                    f"schedule[{i}]: expected a finite time after the previous one, got {t}"
                )
            times.append(t)
            modes.append(_checked(f"schedule[{i}] mode", item[1]))
        self.controller = controller
        self.times = tuple(times)
        self._modes = modes
        self._next = 0
        self._layer = inner.kind == "safety_layer"
        self._sequence = 0
        self.switch_steps: list[float] = []
        self.name = getattr(controller, "name", "modes")

    def reset(self) -> None:
        """Resets the controller; the schedule starts again."""
        self.controller.reset()
        self._next = 0
        self._sequence = 0
        self.switch_steps = []

    def step(self, t: float, q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any, dt: float) -> Any:
        """Switches if a time of the schedule has come, then one step of the controller."""
        while self._next < len(self.times) and t >= self.times[self._next] - 1e-12:
            self.controller._inner.set_mode(self._modes[self._next])
            self.switch_steps.append(t)
            self._next += 1
        if self._layer:  # a safety layer judges the readings' sequence counter too
            self._sequence += 1
            return self.controller.step(t, q, qd, q_ref, qd_ref, qdd_ref, dt, sequence=self._sequence)
        return self.controller.step(t, q, qd, q_ref, qd_ref, qdd_ref, dt)
