"""The exception tree of exo. Every exception exo raises on purpose is an :class:`ExoError`.

The classes are defined in the compiled core (``exo._core``) so that the binding raises them
without importing Python code; this module re-exports them:

- :class:`ExoError`: base class of every error exo raises.
- :class:`ValidationError` (an ``ExoError`` and a ``ValueError``): a bad argument; the message
  names the argument, what was expected and what was given.
- :class:`ModelError` (a ``ValidationError``): an invalid arm model.
- :class:`UrdfError` (a ``ModelError``): a URDF that exo cannot import.
- :class:`SimulationError` (an ``ExoError`` and a ``RuntimeError``): a failure while running.
"""

from __future__ import annotations

from exo._core import ExoError, ModelError, SimulationError, UrdfError, ValidationError

__all__ = ["ExoError", "ValidationError", "ModelError", "UrdfError", "SimulationError"]
