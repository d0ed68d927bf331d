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

And two warnings, defined here: :class:`StabilityWarning` (a ``UserWarning``), issued by
:func:`exo.simulate` when a controller's gains are past the discrete-time stability limit of the
plant at the run's dt (:func:`exo.check_stability`); :class:`RecordingWarning` (a ``UserWarning``):
:func:`exo.simulate` kept its result but its recording stopped.
"""

from __future__ import annotations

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
]


class StabilityWarning(UserWarning):
    """A controller's gains are past the discrete-time stability limit of a joint of the plant at
    the control period (margin < 1, :func:`exo.check_stability`): the joint is expected to
    chatter or diverge. The message names the joints and their margins. Fit the gains to the arm
    (``Controller.for_arm(arm, dt)``), lower dt, or, for an intentional run with the paper's gains
    (Table 2), filter it: ``warnings.simplefilter("ignore", exo.StabilityWarning)``."""


class RecordingWarning(UserWarning):
    """A recording stopped (a write error such as a full disk) while the run went on: the run's
    result is complete, the file ends where the error happened."""
