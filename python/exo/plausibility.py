"""Physical ceilings of an arm's parameters: the one table, and the one place that checks them.

A description may carry numbers no device has: a placeholder ``effort="1e6"``, a velocity
limit of 10⁶ rad/s, a range of ±10⁶ rad for a joint meant to be unlimited, a link of 10⁵ kg,
or every link massless. exo derives much from these numbers (torque saturation, the safety
layer's defaults, the references' amplitudes, fitted gains), so they are checked once, when an
:class:`exo.ArmModel` is built by :meth:`~exo.ArmModel.from_params` or
:meth:`~exo.ArmModel.from_urdf` (and so by ``exo info`` / ``exo run --urdf``):

- above :attr:`Ceiling.warn_above` a real device may still have the value (a heavy industrial
  joint, a direct-drive motor, a multi-turn joint): an :class:`exo.ModelWarning` naming the
  joint, the value and the ceiling;
- above :attr:`Ceiling.refuse_above` no arm exo models has it: an :class:`exo.ModelError`
  (:class:`exo.UrdfError` from a URDF) naming the joint, the value and the ceiling.

A chain whose links are all massless (total mass 0 kg) is refused.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import ModelError, ModelWarning, UrdfError

__all__ = ["Ceiling", "CEILINGS", "check_plausible"]


@dataclass(frozen=True)
class Ceiling:
    """The plausible values of one parameter of a joint."""

    #: What is checked: a key of :meth:`exo.ArmModel.params` ("effort", "velocity", "mass") or
    #: "range" (upper − lower).
    quantity: str
    #: Its unit.
    unit: str
    #: Above this a warning (:class:`exo.ModelWarning`): possible on a real device, but unusual.
    warn_above: float
    #: Above this an error: no arm exo models has it.
    refuse_above: float
    #: Where the ceilings come from, for the messages.
    why: str
    #: The URDF element the value comes from, for the messages.
    element: str


#: The ceilings, per joint. Effort: the largest industrial arms' base joints need of order
#: 10⁴ N·m (a 1,000 kg payload at 3 m is 3·10⁴ N·m); exoskeleton joints need < 200 N·m.
#: Velocity: arm joints turn at < 10 rad/s, fast direct-drive joints at tens of rad/s.
#: Range: multi-turn joints of ±2π exist (4π in all); ±10³ rad is a placeholder for "unlimited".
#: Mass: a moving link of the heaviest industrial arms weighs about a tonne.
CEILINGS: tuple[Ceiling, ...] = (
    Ceiling(
        "effort",
        "N·m",
        1e4,
        1e5,
        "the base joints of the largest industrial arms need ~1e4 N·m",
        "<limit effort>",
    ),
    Ceiling(
        "velocity",
        "rad/s",
        100.0,
        1e4,
        "arm joints turn at < 10 rad/s, direct drives at tens",
        "<limit velocity>",
    ),
    Ceiling("range", "rad", 4 * math.pi, 1e3, "multi-turn joints span up to 4π (±2π)", "<limit lower upper>"),
    Ceiling(
        "mass",
        "kg",
        1e3,
        1e5,
        "a moving link of the heaviest industrial arms weighs ~1 t",
        "<inertial> <mass>",
    ),
)


def check_plausible(joint_names: list[str], params: dict[str, Any], source: str | None = None) -> None:
    """Checks ``params`` (the arrays of :meth:`exo.ArmModel.params`) against :data:`CEILINGS`:
    warns (:class:`exo.ModelWarning`) or raises (:class:`exo.ModelError`; :class:`exo.UrdfError`
    when ``source``, the URDF file or "URDF string", is given) naming the joint and the value."""
    error = ModelError if source is None else UrdfError
    origin = "params" if source is None else source
    values = {
        "effort": np.asarray(params["effort"], dtype=float),
        "velocity": np.asarray(params["velocity"], dtype=float),
        "range": np.asarray(params["upper"], dtype=float) - np.asarray(params["lower"], dtype=float),
        "mass": np.asarray(params["mass"], dtype=float),
    }
    for ceiling in CEILINGS:
        for name, value in zip(joint_names, values[ceiling.quantity]):
            where = (
                f"{origin}: joint {name!r} {ceiling.element}"
                if source is not None
                else f"{origin}: joint {name!r} {ceiling.quantity}"
            )
            if ceiling.quantity == "mass":
                where = f"{origin}: the link moved by joint {name!r} (mass, merged links included)"
            if value > ceiling.refuse_above:
                raise error(
                    f"{where}: {ceiling.quantity} {value:g} {ceiling.unit} is above {ceiling.refuse_above:g} "
                    f"{ceiling.unit}, more than any arm exo models ({ceiling.why}): expected a real value, "
                    f"not a placeholder"
                )
            if value > ceiling.warn_above:
                warnings.warn(
                    f"{where}: {ceiling.quantity} {value:g} {ceiling.unit} is above {ceiling.warn_above:g} "
                    f"{ceiling.unit} ({ceiling.why}); check it is the device's value: exo derives torque "
                    f"saturation, safety limits and references from it",
                    ModelWarning,
                    stacklevel=4,
                )
    total = float(np.sum(values["mass"]))
    if not total > 0:
        raise error(
            f"{origin}: expected an arm with mass, got a total link mass of {total:g} kg (every link massless): "
            f"give the links their <inertial> (params['mass'])"
        )
