"""The result of a run, :class:`SimResult`: the per-step arrays of :func:`exo.simulate`,
:func:`exo.simulate_batch` and :func:`exo.read_mcap`, its metrics and its figures.

A leaf module: it imports nothing of exo but :mod:`exo.errors`, so that the simulation, the
batch, the recording and the figures can all depend on it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._validate import number
from .errors import name_joints

__all__ = ["SimResult", "LimitViolation", "SUMMARY_KEYS", "UNFINISHED"]

Array = np.ndarray

#: Statuses of a run that stopped before its end (:meth:`SimResult.rms_error` is NaN for them).
UNFINISHED: tuple[str, ...] = ("diverged", "controller_error")

#: The keys of :meth:`SimResult.summary_dict`, in order (snake case, unit last).
SUMMARY_KEYS: tuple[str, ...] = (
    "controller",
    "status",
    "reason",
    "diverged_at",
    "steps",
    "dt_s",
    "duration_s",
    "joints",
    "rms_error_rad",
    "max_abs_error_rad",
    "max_abs_torque_nm",
)


#: The fields :meth:`SimResult.from_arrays` takes from every run, and those only an RBFNN run has.
_RUN_FIELDS: tuple[str, ...] = ("t", "q", "qd", "q_ref", "qd_ref", "qdd_ref", "tau", "tau_raw")
_RUN_FIELDS += ("disturbance_true", "status", "diverged_at", "reason")
_RBF_FIELDS: tuple[str, ...] = ("disturbance_estimate", "z", "network_output", "weight_norm")
_HARDWARE_FIELDS: tuple[str, ...] = ("q_measured", "qd_estimated", "tau_commanded")
#: The fields of a controller with rehabilitation modes (exo.modes): the mode's index in
#: exo.modes.MODE_NAMES (steps,) and the patient-effort estimate τ̂_h (steps, n), N·m.
_MODE_FIELDS: tuple[str, ...] = ("mode", "effort")


@dataclass(frozen=True)
class LimitViolation:
    """How one joint left its position range [lower, upper] during a run (exo-core
    ``RangeViolation``, recorded at every control step).

    Attributes:
        joint: the joint's name.
        steps: control steps whose position was outside the range.
        max_excursion: the largest distance outside the range, rad.
        first_time: the time of the first step outside, s.
    """

    joint: str
    steps: int
    max_excursion: float
    first_time: float

    def __str__(self) -> str:
        return (
            f"{self.joint} left its range at t = {self.first_time:.3f} s "
            f"(by up to {self.max_excursion:.3g} rad, {self.steps} steps)"
        )


def _violations(raw: Any, joint_names: list[str]) -> dict[str, LimitViolation]:
    """The binding's per-joint ``(steps, max_excursion, first_time)`` as a dict, by joint name,
    of the joints that left their range."""
    out = {}
    for name, (steps, excursion, first) in zip(joint_names, raw or ()):
        if steps:
            t = math.nan if first is None else float(first)
            out[name] = LimitViolation(name, int(steps), float(excursion), t)
    return out


def _named(reason: str | None, joint_names: list[str]) -> str | None:
    """``reason`` with the joints named (:func:`exo.errors.name_joints`)."""
    return name_joints(reason, joint_names) if reason else reason


def _json_list(a: Any) -> list[float | None]:
    return [float(x) if math.isfinite(x) else None for x in np.asarray(a, dtype=float).ravel()]


@dataclass(frozen=True)
class SimResult:
    """The result of :func:`simulate`: one row per control step, time k·dt.

    Arrays are float64: ``t`` (steps,) s; ``q``, ``q_ref`` (steps, n) rad (n the plant's joints); ``qd``, ``qd_ref`` rad/s;
    ``qdd_ref`` rad/s²; ``tau`` the applied (saturated) torque and ``tau_raw`` the controller's
    output, N·m; ``disturbance_true`` the net external torque τ_h − F_ext acting on the plant, N·m.
    For the RBFNN controller also ``disturbance_estimate`` Q̂, ``z``, ``network_output`` ω̂ᵀΦ
    (steps, n) and ``weight_norm`` ‖ω̂‖ (steps,); ``None`` for the baselines. For a run with
    hardware (:mod:`exo.hardware`) also ``q_measured`` (the encoder reading q̃, rad),
    ``qd_estimated`` (the estimated q̂̇, rad/s) and ``tau_commanded`` (τ_c, N·m; ``tau`` is then
    the applied torque), all (steps, n); ``None`` without hardware, equal to ``q``, ``qd`` and
    ``tau`` for ideal hardware. For an :class:`exo.RbfnnDobController` built with a mode
    (:mod:`exo.modes`) also ``mode`` (steps,), the mode's index in :data:`exo.modes.MODE_NAMES`,
    and ``effort`` (steps, n), the patient-effort estimate τ̂_h, N·m; ``None`` otherwise.

    ``status`` is ``"ok"``, ``"diverged"`` (``diverged_at`` gives the time, ``reason`` why) or
    ``"controller_error"``. A diverged run keeps every finite step before the divergence.

    ``limit_violations`` names, by joint, every joint whose position left the plant's range
    [lower, upper] (:class:`LimitViolation`: steps outside, worst excursion, first time);
    :attr:`left_range` is True when it is not empty. Empty for a recording read back from MCAP
    (which does not store it).
    """

    t: Array
    q: Array
    qd: Array
    q_ref: Array
    qd_ref: Array
    qdd_ref: Array
    tau: Array
    tau_raw: Array
    disturbance_true: Array
    status: str
    diverged_at: float | None
    reason: str | None
    dt: float
    controller: str
    joint_names: list[str]
    disturbance_estimate: Array | None = None
    z: Array | None = None
    network_output: Array | None = None
    weight_norm: Array | None = None
    q_measured: Array | None = None
    qd_estimated: Array | None = None
    tau_commanded: Array | None = None
    mode: Array | None = None
    effort: Array | None = None
    limit_violations: dict[str, LimitViolation] = field(default_factory=dict)
    meta: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when the run completed."""
        return self.status == "ok"

    @property
    def left_range(self) -> bool:
        """True when some joint left its position range during the run (:attr:`limit_violations`)."""
        return bool(self.limit_violations)

    @property
    def duration(self) -> float:
        """The run's configured duration, s (``meta["duration"]``), else the time its steps cover."""
        if "duration" in self.meta:
            return float(self.meta["duration"])
        return float(self.t[-1] + self.dt) if len(self.t) else 0.0

    @property
    def error(self) -> Array:
        """Tracking error e = q − q_d (eq. (14)), (steps, 4), rad."""
        return self.q - self.q_ref

    def rms_error(self, t_from: float = 0.0) -> Array:
        """RMS of the tracking error per joint (joints,), rad, over t ≥ ``t_from`` (the paper's
        Table 2 metric).

        A run that did not finish (``status`` ``"diverged"`` or ``"controller_error"``) has no
        error for the time after it stopped, so its RMS is NaN for every joint — not the RMS of
        the finite steps before, which would look small and plausible. (A ``"truncated"``
        recording, :func:`exo.read_mcap` of a killed process's file, gives the RMS over the
        steps it holds.) NaN too when no step has t ≥ ``t_from``.
        """
        t_from = number("t_from", t_from, unit="s")
        if self.status in UNFINISHED:
            return np.full(self.q.shape[1], math.nan)
        mask = self.t >= t_from
        if not mask.any():
            return np.full(self.q.shape[1], math.nan)
        return np.sqrt(np.mean(self.error[mask] ** 2, axis=0))

    def max_abs_torque(self) -> Array:
        """Largest |τ_c| per joint (n,), N·m."""
        return np.max(np.abs(self.tau), axis=0) if len(self.t) else np.zeros(self.q.shape[1])

    def summary_dict(self) -> dict[str, Any]:
        """The run's status and per-joint metrics, JSON-ready (NaN as None), keyed by
        :data:`SUMMARY_KEYS`: the ``summary.json`` of ``exo run`` and of ``exo report``."""
        steps = len(self.t)
        metrics = steps > 0
        out = {
            "controller": self.controller,
            "status": self.status,
            "reason": self.reason,
            "diverged_at": self.diverged_at,
            "steps": steps,
            "dt_s": self.dt,
            "duration_s": self.duration,
            "joints": list(self.joint_names),
            "rms_error_rad": _json_list(self.rms_error()) if metrics else None,
            "max_abs_error_rad": _json_list(np.max(np.abs(self.error), axis=0)) if metrics else None,
            "max_abs_torque_nm": _json_list(self.max_abs_torque()) if metrics else None,
        }
        return out

    def summary(self) -> str:
        """One line: controller, status, RMS error per joint."""
        if self.ok:
            rms = ", ".join(f"{n} {v:.4f}" for n, v in zip(self.joint_names, self.rms_error()))
            left = "".join(f"; {v}" for v in self.limit_violations.values())
            return f"{self.controller}: ok, RMS error (rad) {rms}{left}"
        at = "" if self.diverged_at is None else f" at t = {self.diverged_at:.3f} s"
        return f"{self.controller}: {self.status}{at} ({self.reason})"

    @classmethod
    def from_arrays(
        cls,
        out: dict[str, Any],
        *,
        dt: float,
        controller: str,
        joint_names: list[str],
        meta: dict[str, Any] | None = None,
    ) -> SimResult:
        """A result from the arrays of a run (the dict ``exo._core.simulate``, ``simulate_batch`` and
        ``read_mcap`` return): the per-step arrays, status, and the RBFNN internals where present."""
        fields: dict[str, Any] = {k: out[k] for k in _RUN_FIELDS}
        fields.update({k: out.get(k) for k in _RBF_FIELDS + _HARDWARE_FIELDS + _MODE_FIELDS})
        fields["limit_violations"] = _violations(out.get("limit_violations"), list(joint_names))
        fields["reason"] = _named(fields["reason"], list(joint_names))
        return cls(
            **fields,
            dt=dt,
            controller=controller,
            joint_names=list(joint_names),
            meta={} if meta is None else meta,
        )

    def __repr__(self) -> str:
        return f"<SimResult {self.summary()}; {len(self.t)} steps of {self.dt:g} s>"

    def plot(self, kind: str = "tracking", path: Any = None, **kwargs: Any) -> Any:
        """A figure of this run (a matplotlib Figure): ``kind`` is ``"tracking"`` (Fig. 4),
        ``"torque"`` (Fig. 5), ``"disturbance"`` (Fig. 6) or ``"stability"`` (the terms of V2);
        with ``path`` (a stem) also written as ``path.png`` and ``path.svg``. See :mod:`exo.plots`."""
        from . import plots  # at call time: keeps this module a leaf that exo.plots can rely on

        return plots.plot(self, kind, path, **kwargs)
