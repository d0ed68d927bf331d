"""The exception tree of exo. Every exception exo raises on purpose is an :class:`ExoError`.

The classes are defined in the compiled core (``exo._core``) so that the binding raises them
without importing Python code; this module re-exports them:

- :class:`ExoError`: base class of every error exo raises.
- :class:`ValidationError` (an ``ExoError`` and a ``ValueError``): a bad argument; the message
  names the argument, what was expected and what was given.
- :class:`ModelError` (a ``ValidationError``): an invalid arm model.
- :class:`UrdfError` (a ``ModelError``): a URDF that exo cannot import.
- :class:`SimulationError` (an ``ExoError`` and a ``RuntimeError``): a failure while running.
- :class:`RecordingError` (an ``ExoError`` and an ``OSError``): an MCAP recording that cannot be
  written; the message names the file and the cause ("no space left on device" for a full disk).

And five warnings, defined here: :class:`ModelWarning` (a ``UserWarning``), issued when an
arm model is built from a description that loads but holds something unusual (a value above a
plausibility ceiling of :mod:`exo.plausibility`, a continuous joint given the default range);
:class:`StabilityWarning` (a ``UserWarning``), issued by
:func:`exo.simulate` when a controller's gains are past the discrete-time stability limit of the
plant at the run's dt (:func:`exo.check_stability`); :class:`RecordingWarning` (a ``UserWarning``):
:func:`exo.simulate` kept its result but its recording stopped; :class:`TuningWarning` (a
``UserWarning``): :func:`exo.tune` met infeasible candidates, counted by reason;
:class:`SafetyWarning` (a ``UserWarning``): a :class:`exo.SafetyLayer` is stepped without a
sequence counter.
"""

from __future__ import annotations

import re
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from exo._core import ExoError, ModelError, RecordingError, SimulationError, UrdfError, ValidationError

__all__ = [
    "ExoError",
    "ValidationError",
    "ModelError",
    "UrdfError",
    "SimulationError",
    "RecordingError",
    "StabilityWarning",
    "RecordingWarning",
    "TuningWarning",
    "ModelWarning",
    "SafetyWarning",
    "name_joints",
    "joints_named",
]


class StabilityWarning(UserWarning):
    """A controller's gains are past the discrete-time stability limit of a joint of the plant at
    the control period (margin < 1, :func:`exo.check_stability`): the joint is expected to
    chatter or diverge. The message names the joints and their margins. Fit the gains to the arm
    (``Controller.for_arm(arm, dt)``), lower dt, or, for an intentional run with the paper's gains
    (Table 2), filter it: ``warnings.simplefilter("ignore", exo.StabilityWarning)``."""


class ModelWarning(UserWarning):
    """An arm model was built, but its description holds something exo had to assume or that
    is unusual for a real device: a ``continuous`` joint given the range (−π, π) (pass
    ``limits=`` / ``--limits``), or a value above a plausibility ceiling
    (:data:`exo.plausibility.CEILINGS`). The message names the joint, the value and what to
    check."""


class RecordingWarning(UserWarning):
    """A recording stopped (a write error such as a full disk) while the run went on: the run's
    result is complete, the file ends where the error happened."""


class TuningWarning(UserWarning):
    """:func:`exo.tune` met infeasible candidates (the message counts them by reason: a
    stability margin below the fit's, a run that diverged, left its joint range or sat at the
    effort limit), or found no feasible gains at all; :class:`exo.TuneResult` has the same counts
    (``infeasible_reasons``) and says whether its gains are feasible (``feasible``)."""


class SafetyWarning(UserWarning):
    """A :class:`exo.SafetyLayer` is stepped without a sequence counter (``sequence=None``),
    issued once per layer. Without the counter the layer cannot tell a frozen bus frame from an
    arm at rest: it then treats a whole frame repeating exactly for ``stale_frame_limit``
    readings as stale, and a device whose coarse encoders repeat a frame at rest trips there.
    Pass the reading's counter (``sequence=``, with ``sequence_bits`` for a wrapping 8/16/32-bit
    counter); see docs/safety.md."""


def name_joints(message: str, joint_names: Sequence[str]) -> str:
    """``message`` with the core's joint indices ("joint 2", 0-based) replaced by the model's
    joint names ("joint EP"), so that every message names joints as the model does."""

    def name(m: re.Match[str]) -> str:
        i = int(m.group(1))
        return f"joint {joint_names[i]}" if i < len(joint_names) else m.group(0)

    return re.sub(r"\bjoint (\d+)\b", name, message)


@contextmanager
def joints_named(joint_names: Sequence[str]) -> Iterator[None]:
    """Re-raises an :class:`ExoError` of the block with its joints named (:func:`name_joints`):
    for the binding's messages about one joint of a model (a gain, a safety limit, a fault)."""
    try:
        yield
    except ExoError as e:
        message = str(e)
        named = name_joints(message, joint_names)
        if named == message:
            raise
        raise type(e)(named) from None
