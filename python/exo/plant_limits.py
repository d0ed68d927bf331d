"""Hard stops in the simulated plant (exo-core ``plant_limits``, docs/own-arm.md §5): the
``hard_stops`` option of :func:`exo.simulate` (:class:`HardStops`). The range violations of a
run are in the result (:class:`exo.result.LimitViolation`, :attr:`exo.SimResult.limit_violations`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from . import _core
from ._validate import number
from .errors import ValidationError

__all__ = ["HardStops", "as_hard_stops"]


@dataclass(frozen=True)
class HardStops:
    """Mechanical end stops at each joint's URDF position limits: a stiff one-sided
    spring-damper τ = −M_ii(q)(ω_s² δ + 2ζ ω_s q̇) while the joint is out of range, pushing only,
    with ω_s = ``step_fraction`` / h (h = dt / substeps, the RK4 step).

    Attributes:
        step_fraction: ρ = ω_s·h, dimensionless, in (0, 1] (default 0.5: well inside RK4's
            stability region for any arm; at 1 kHz a joint rests τ / (M_ii · 250 000 s⁻²) deep
            in the stop).
        damping_ratio: ζ, dimensionless, ≥ 0 (default 1: critical, no bounce).
    """

    step_fraction: float = float(_core.HARD_STOP_STEP_FRACTION)
    damping_ratio: float = float(_core.HARD_STOP_DAMPING_RATIO)


def as_hard_stops(value: Any) -> tuple[float, float] | None:
    """``hard_stops`` of :func:`exo.simulate` as the binding takes it: False/None (no stops, the
    plant of eq. (1) bit for bit), True (:class:`HardStops` defaults), a :class:`HardStops`, or a
    dict with its fields. The binding checks the ranges."""
    if value is None or value is False:
        return None
    if value is True:
        value = HardStops()
    elif isinstance(value, dict):
        unknown = sorted(set(value) - {"step_fraction", "damping_ratio"})
        if unknown:
            raise ValidationError(
                f"hard_stops: unknown key(s) {', '.join(unknown)}; expected step_fraction, damping_ratio"
            )
        value = HardStops(**value)
    if not isinstance(value, HardStops):
        raise ValidationError(
            "hard_stops: expected False, True, an exo.HardStops or a dict "
            f"{{'step_fraction': ..., 'damping_ratio': ...}}, got {type(value).__name__} {value!r:.60}"
        )
    return (
        number("hard_stops.step_fraction", value.step_fraction),
        number("hard_stops.damping_ratio", value.damping_ratio),
    )
