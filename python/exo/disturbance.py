"""Disturbances and human-torque models: the net external torque d = τ_h − F_ext (N·m) that the
plant adds to the actuators' τ_c (eq. (1)). Pass one to :func:`exo.simulate` as ``disturbance``;
the loop then runs in Rust without the GIL.

* :func:`paper` — the paper's τ_h (eq. (73)) and F_ext (eq. (74)); :func:`paper_interaction` and
  :func:`paper_external` give either part alone;
* :func:`passive` — a relaxed patient's passive stiffness and damping about a rest posture;
* :func:`active_assisted` — the patient supplies a fraction of the torque the motion needs, late
  by a reaction delay;
* :func:`resistive` — the patient opposes the motion (resistance training);
* :func:`fourier` — a periodic external torque given by its Fourier series;
* :func:`passive_for_arm`, :func:`resistive_for_arm`, :func:`external_for_arm` — the default
  patient and the paper's F_ext scaled to any arm by its joints' effective inertia;
* :func:`sum`, :func:`scaled` — combinations.

The default numbers are for the default arm, joint order SR, SP, EP, WY; positive torque acts
along positive joint motion. They are documented in ``docs/scenarios.md``, with the scaling to
other arms.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from . import _core
from ._validate import finite_array, number, positive
from .errors import ValidationError, joints_named
from .model import ArmModel

__all__ = [
    "Disturbance",
    "paper",
    "paper_interaction",
    "paper_external",
    "none",
    "passive",
    "active_assisted",
    "resistive",
    "fourier",
    "passive_for_arm",
    "resistive_for_arm",
    "external_for_arm",
    "sum",
    "scaled",
    "PASSIVE_STIFFNESS",
    "PASSIVE_DAMPING",
    "REST_POSTURE",
    "RESISTIVE_DAMPING",
    "RESISTIVE_FRICTION",
    "RESISTIVE_SPEED",
    "HUMAN_REST_FRACTION",
    "FOURIER_HARMONICS",
]

Disturbance = _core.Disturbance

#: Passive joint stiffness of a relaxed adult arm (SR, SP, EP, WY), N·m/rad (exo-core ARM_PASSIVE_STIFFNESS).
PASSIVE_STIFFNESS = tuple(_core.ARM_PASSIVE_STIFFNESS)
#: Passive joint damping (SR, SP, EP, WY), N·m·s/rad (exo-core ARM_PASSIVE_DAMPING).
PASSIVE_DAMPING = tuple(_core.ARM_PASSIVE_DAMPING)
#: Rest posture of the relaxed arm (SR, SP, EP, WY), rad (exo-core ARM_REST_POSTURE).
REST_POSTURE = tuple(_core.ARM_REST_POSTURE)
#: Viscous resistance of a resisting patient (SR, SP, EP, WY), N·m·s/rad (exo-core ARM_RESISTIVE_DAMPING).
RESISTIVE_DAMPING = tuple(_core.ARM_RESISTIVE_DAMPING)
#: Speed-independent resistance (SR, SP, EP, WY), N·m (exo-core ARM_RESISTIVE_FRICTION).
RESISTIVE_FRICTION = tuple(_core.ARM_RESISTIVE_FRICTION)
#: Speed below which the constant resistance fades in, rad/s (exo-core RESISTIVE_SPEED).
RESISTIVE_SPEED = _core.RESISTIVE_SPEED
#: Where :func:`passive_for_arm` puts the rest posture: this fraction of each joint's range above
#: its lower limit (exo-core HUMAN_REST_FRACTION).
HUMAN_REST_FRACTION = _core.HUMAN_REST_FRACTION
#: Harmonics :func:`fourier` can hold (exo-core FOURIER_HARMONICS).
FOURIER_HARMONICS = _core.FOURIER_HARMONICS


@contextmanager
def _by_index() -> Iterator[None]:
    """A model built without an arm has no joint names: its messages say "at index i (0-based
    joint order)" rather than the binding's bare "at joint i"."""
    try:
        yield
    except ValidationError as e:
        raise ValidationError(
            re.sub(r"\bat joint (\d+)\b", r"at index \1 (0-based joint order)", str(e))
        ) from None


def paper() -> _core.Disturbance:
    """The paper's d = τ_h(q, q̇) − F_ext(t), eqs. (73)–(74) (same as ``disturbance="paper"``)."""
    return _core.Disturbance.paper()


def paper_interaction() -> _core.Disturbance:
    """The paper's human–exoskeleton interaction torque τ_h(q, q̇) alone, eq. (73)."""
    return _core.Disturbance.paper_interaction()


def paper_external() -> _core.Disturbance:
    """The paper's external disturbance alone, d = −F_ext(t), eq. (74)."""
    return _core.Disturbance.paper_external()


def none() -> _core.Disturbance:
    """No disturbance, d = 0."""
    return _core.Disturbance.none()


def passive(
    stiffness: Any = PASSIVE_STIFFNESS, damping: Any = PASSIVE_DAMPING, rest: Any = REST_POSTURE
) -> _core.Disturbance:
    """A relaxed patient: τ = −K (q − q_rest) − B q̇.

    ``stiffness`` K N·m/rad (usual 1–5 shoulder/elbow, 0.5–1.5 wrist), ``damping`` B N·m·s/rad
    (usual 0.05–0.5), scalars or (n,) ≥ 0; ``rest`` q_rest (n,) rad, the posture the relaxed arm
    settles to.
    """
    with _by_index():
        return _core.Disturbance.passive(stiffness, damping, rest)


def active_assisted(
    nominal: ArmModel, reference: Any, fraction: Any = 0.3, delay: float = 0.2
) -> _core.Disturbance:
    """An active patient: τ(t) = β ∘ ID_nominal(q_d, q̇_d, q̈_d at max(t − δ, 0)).

    ``nominal`` is the model whose inverse dynamics M q̈ + C q̇ + G + τ_f the patient supplies a
    share of; ``reference`` the intended motion (an :mod:`exo.trajectory` trajectory);
    ``fraction`` β (scalar or (n,), ≥ 0; 0 passive, 1 does all the work; usual 0.1–0.5);
    ``delay`` δ s (≥ 0; usual 0.1–0.3 s, a reaction time).
    """
    if not isinstance(nominal, ArmModel):
        raise ValidationError(f"nominal: expected an exo.ArmModel, got {type(nominal).__name__}")
    if not isinstance(reference, _core.Trajectory):
        raise ValidationError(
            f"reference: expected an exo.trajectory trajectory, got {type(reference).__name__}"
        )
    d = number("delay", delay, unit="s")
    if d < 0:
        raise ValidationError(f"delay: expected a number >= 0 s, got {delay!r}")
    with joints_named(nominal.joint_names):
        return _core.Disturbance.active_assisted(nominal._inner, reference, fraction, d)


def resistive(
    damping: Any = RESISTIVE_DAMPING, friction: Any = RESISTIVE_FRICTION, speed: float = RESISTIVE_SPEED
) -> _core.Disturbance:
    """A patient resisting the motion: τ = −B_r q̇ − F_r tanh(q̇ / v_s).

    ``damping`` B_r N·m·s/rad and ``friction`` F_r N·m (scalars or (n,), ≥ 0); ``speed`` v_s rad/s
    (> 0; usual 0.05–0.2), the speed below which F_r fades in smoothly. Always τ·q̇ ≤ 0.
    """
    speed = positive("speed", speed, unit="rad/s")
    with _by_index():
        return _core.Disturbance.resistive(damping, friction, speed)


def fourier(mean: Any, cos: Any = None, sin: Any = None, frequency: float = 1.0) -> _core.Disturbance:
    """A periodic external torque, d_i(t) = mean_i + Σ_k cos_ik cos(2π k f t) + sin_ik sin(2π k f t).

    ``mean`` (n,) N·m for n joints; ``cos`` and ``sin`` (n, K) N·m, column k − 1 the coefficients
    of harmonic k, K ≤ :data:`FOURIER_HARMONICS` (default none); ``frequency`` f the fundamental,
    Hz (≥ 0; usual 0.05–2 Hz for the loads of a session). E.g. the paper's F_ext of eq. (74) has
    f = 1/(2π) Hz (ω = 1 rad/s) and three harmonics.
    """
    mean = finite_array("mean", mean, ndim=1, unit="N·m")
    n = mean.shape[0]
    padded = []
    for name, value in (("cos", cos), ("sin", sin)):
        coeffs = np.zeros((n, FOURIER_HARMONICS))
        if value is not None:
            given = finite_array(name, value, unit="N·m")
            if given.ndim == 1 and n == 1:
                given = given[None, :]
            if given.ndim != 2 or given.shape[0] != n or given.shape[1] > FOURIER_HARMONICS:
                raise ValidationError(
                    f"{name}: expected an ({n}, K) array with K ≤ {FOURIER_HARMONICS} (one row per joint "
                    f"of mean, one column per harmonic), got shape {given.shape}"
                )
            coeffs[:, : given.shape[1]] = given
        padded.append(coeffs)
    # The binding (exo-sim's DisturbanceSpec::Fourier) checks the range of the frequency.
    f = number("frequency", frequency, unit="Hz")
    return _core.Disturbance.fourier(mean, padded[0], padded[1], f)


def _for_arm(arm: ArmModel, kind: str) -> _core.Disturbance:
    if not isinstance(arm, ArmModel):
        raise ValidationError(f"arm: expected an exo.ArmModel, got {type(arm).__name__}")
    return _core.Disturbance.for_arm(arm._inner, kind)


def passive_for_arm(arm: ArmModel) -> _core.Disturbance:
    """The default relaxed patient (:func:`passive`) on any ``arm``: joint i gets the default
    shoulder's (SP) stiffness and damping times s_i = m_i / m_SP, the ratio of its largest
    effective inertia over its range to the default shoulder's (the reference of the fitted
    gains, ``for_arm``), and rests at :data:`HUMAN_REST_FRACTION` of its range.

    Each joint thus sees the default shoulder's passive *rates* (K/m, B/m): a light arm gets a
    weak patient. A modelling choice for a device without a human model (``docs/scenarios.md``);
    for an identified patient use :func:`passive` with its numbers."""
    return _for_arm(arm, "passive")


def resistive_for_arm(arm: ArmModel) -> _core.Disturbance:
    """The default resisting patient (:func:`resistive`) on any ``arm``: the default shoulder's
    B_r and F_r times s_i per joint, as in :func:`passive_for_arm`."""
    return _for_arm(arm, "resistive")


def external_for_arm(arm: ArmModel) -> _core.Disturbance:
    """The paper's external disturbance −F_ext (eq. (74)) on any ``arm``: joint i takes the
    paper's component (i mod 4) + 1 times s_i, as in :func:`passive_for_arm` (a :func:`fourier`
    series with f = 1/(2π) Hz)."""
    return _for_arm(arm, "external")


def sum(*parts: _core.Disturbance) -> _core.Disturbance:  # noqa: A001 - the natural name
    """d = Σ parts (each an :mod:`exo.disturbance` model)."""
    for i, p in enumerate(parts):
        if not isinstance(p, _core.Disturbance):
            raise ValidationError(f"parts[{i}]: expected an exo.disturbance model, got {type(p).__name__}")
    if not parts:
        raise ValidationError("parts: expected at least one exo.disturbance model, got none")
    return _core.Disturbance.sum(list(parts))


def scaled(inner: _core.Disturbance, factor: float) -> _core.Disturbance:
    """``inner`` × ``factor`` (finite)."""
    if not isinstance(inner, _core.Disturbance):
        raise ValidationError(f"inner: expected an exo.disturbance model, got {type(inner).__name__}")
    return _core.Disturbance.scaled(inner, number("factor", factor))
