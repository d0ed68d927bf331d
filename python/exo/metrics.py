"""Scores of one run used by :func:`exo.tune` and :func:`exo.sweep`: tracking error, torque effort,
chatter at the torque limit and whether the run stayed inside the joint ranges.

One definition of each, so that a sweep's table and a tuning's objective mean the same thing.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .result import SimResult

__all__ = [
    "LIMIT_FRACTION",
    "RANGE_MARGIN",
    "Scorer",
    "chatter_fraction",
    "effort",
    "in_range",
    "rms",
    "scores",
]


def rms(x: Any) -> np.ndarray:
    """Root mean square over time (axis 0) of each column of ``x`` (steps, n): one number per
    joint, in ``x``'s unit."""
    return np.sqrt(np.mean(np.asarray(x, dtype=float) ** 2, axis=0))


#: A torque counts as "at the limit" when |τ| ≥ LIMIT_FRACTION · effort limit (dimensionless).
LIMIT_FRACTION = 0.99
#: A run leaves the joint range when q leaves [lower − RANGE_MARGIN, upper + RANGE_MARGIN], rad.
RANGE_MARGIN = 0.05


def chatter_fraction(res: SimResult, effort_limits: Any) -> np.ndarray:
    """Per joint, the fraction of steps whose applied torque reverses sign at the effort limit:
    steps k with sign(τ_k) ≠ sign(τ_{k−1}), both non-zero, and max(|τ_k|, |τ_{k−1}|) ≥
    :data:`LIMIT_FRACTION` · limit (the ±limit switching of the paper gains' wrist at 1 kHz).
    (N,), in [0, 1]; zeros for a run of fewer than two steps."""
    tau = np.asarray(res.tau)
    if tau.shape[0] < 2:
        return np.zeros(tau.shape[1])
    lim = np.asarray(effort_limits, dtype=float)
    prev, cur = tau[:-1], tau[1:]
    reverses = (np.sign(prev) * np.sign(cur)) < 0
    at_limit = np.maximum(np.abs(prev), np.abs(cur)) >= LIMIT_FRACTION * lim
    return np.count_nonzero(reverses & at_limit, axis=0) / tau.shape[0]


def effort(res: SimResult, effort_limits: Any) -> np.ndarray:
    """Per joint, the RMS of the applied torque relative to the effort limit, RMS(τ_j)/τ_max,j
    (N,), dimensionless (1 = always at the limit)."""
    tau = np.asarray(res.tau)
    if tau.shape[0] == 0:
        return np.zeros(tau.shape[1])
    return np.sqrt(np.mean(tau**2, axis=0)) / np.asarray(effort_limits, dtype=float)


def in_range(res: SimResult, lower: Any, upper: Any) -> bool:
    """True when every joint stayed within its range, widened by :data:`RANGE_MARGIN` rad."""
    q = np.asarray(res.q)
    if q.shape[0] == 0:
        return True
    lo = np.asarray(lower, dtype=float) - RANGE_MARGIN
    hi = np.asarray(upper, dtype=float) + RANGE_MARGIN
    return bool(np.all(np.isfinite(q)) and np.all(q >= lo) and np.all(q <= hi))


def scores(res: SimResult, effort_limits: Any, lower: Any, upper: Any) -> dict[str, Any]:
    """The scores of one run: ``rms`` (N,) rad, ``effort`` (N,), ``chatter`` (N,) and ``status``:
    the run's status (``"ok"``, ``"diverged"``, …) or ``"out_of_range"`` for a completed run that
    left a joint range."""
    status = res.status
    if status == "ok" and not in_range(res, lower, upper):
        status = "out_of_range"
    return {
        "rms": res.rms_error(),
        "effort": effort(res, effort_limits),
        "chatter": chatter_fraction(res, effort_limits),
        "status": status,
    }


@dataclass(frozen=True)
class Scorer:
    """:func:`scores` with the arm's limits bound: ``Scorer(effort_limits, lower, upper)(res)``.
    Plain data (tuples of floats), so it pickles to a Dask worker, where
    :func:`exo.batch.score_batch` runs it beside the simulation and only the scores come back."""

    effort_limits: tuple[float, ...]
    lower: tuple[float, ...]
    upper: tuple[float, ...]

    def __init__(self, effort_limits: Any, lower: Any, upper: Any) -> None:
        for name, v in (("effort_limits", effort_limits), ("lower", lower), ("upper", upper)):
            object.__setattr__(self, name, tuple(float(x) for x in np.asarray(v, dtype=float).ravel()))

    def __call__(self, res: SimResult) -> dict[str, Any]:
        """:func:`scores` of ``res`` and ``diverged_at`` (s, None for a finished run)."""
        return {**scores(res, self.effort_limits, self.lower, self.upper), "diverged_at": res.diverged_at}
