"""URDF import and export of a serial chain of revolute joints (the rules live in ``crates/exo-urdf``).

:func:`parse_urdf` reads a URDF file or XML string into ``(joint_names, params)`` for
:meth:`exo.ArmModel.from_params` (:meth:`exo.ArmModel.from_urdf` does both); :func:`to_urdf`
writes an :class:`exo.ArmModel`'s parameters as a URDF. ``docs/model.md`` ("URDF import")
states the import rules and the options.

Conventions (URDF, and ``crates/exo-core/src/model.rs``): joint i's frame sits in its parent link's
frame at ``<origin xyz rpy>`` with R = Rz(yaw)·Ry(pitch)·Rx(roll), then turns by q_i about the unit
``<axis>``. exo stores each link's centre of mass and its inertia about the centre of mass in the
joint frame. What URDF cannot say is written in the ``exo`` XML namespace (:data:`EXO_NAMESPACE`),
which URDF parsers (urdfdom, pinocchio) ignore: ``<exo:friction coulomb_velocity="..."/>`` in a
``<joint>`` (rad/s, default :data:`DEFAULT_COULOMB_VELOCITY`) and ``<exo:gravity xyz="..."/>`` in
``<robot>`` (m/s², default :data:`DEFAULT_GRAVITY`). ``<dynamics damping friction>`` are exo's viscous
and Coulomb coefficients.

Every problem raises :class:`exo.UrdfError`, whose message names the file (or "URDF string"), the
element and its line.
"""

from __future__ import annotations

import os
import warnings
from typing import Any, NamedTuple, Union

import numpy as np

from . import _core
from .errors import ModelWarning

__all__ = [
    "MergedLink",
    "parse_urdf",
    "to_urdf",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "EXO_NAMESPACE",
    "DEFAULT_COULOMB_VELOCITY",
    "DEFAULT_GRAVITY",
]

#: XML namespace of the exo-specific elements (not a fetched URL; only an identifier).
EXO_NAMESPACE: str = _core.EXO_NAMESPACE

#: Coulomb smoothing velocity when a joint has no ``<exo:friction>``, rad/s.
DEFAULT_COULOMB_VELOCITY: float = _core.DEFAULT_COULOMB_VELOCITY

#: Gravity when the robot has no ``<exo:gravity>``, m/s², in the base frame.
DEFAULT_GRAVITY: tuple[float, float, float] = _core.DEFAULT_GRAVITY

PathOrXml = Union[str, "os.PathLike[str]", bytes]


class MergedLink(NamedTuple):
    """A link of the URDF whose mass was merged into a moving link of the chain
    (:attr:`exo.ArmModel.merged_links`): one after a ``fixed`` (or locked) joint of the chain, or
    one beyond ``tip_link`` (fixed joints as they are, movable joints at their ``locked`` value
    or 0), combined exactly as a reduced model with those joints locked."""

    #: The URDF link's name.
    link: str
    #: Its mass, kg (0 for a link without ``<inertial>``).
    mass: float
    #: The joint of the chain whose link it was merged into.
    into: str
    #: Whether it lies beyond ``tip_link``.
    beyond_tip: bool


def _import(
    path_or_xml: PathOrXml,
    base_link: str | None,
    tip_link: str | None,
    locked: dict[str, float] | None,
    limits: dict[str, tuple[float, float]] | None,
    stacklevel: int,
) -> tuple[list[str], dict[str, np.ndarray], tuple[MergedLink, ...]]:
    """The import, its warnings issued as :class:`exo.ModelWarning`."""
    names, params, merged, notes = _core.parse_urdf(path_or_xml, base_link, tip_link, locked, limits)
    for note in notes:
        warnings.warn(note, ModelWarning, stacklevel=stacklevel + 1)
    return names, params, tuple(MergedLink(*m) for m in merged)


def parse_urdf(
    path_or_xml: PathOrXml,
    base_link: str | None = None,
    tip_link: str | None = None,
    locked: dict[str, float] | None = None,
    limits: dict[str, tuple[float, float]] | None = None,
) -> tuple[list[str], dict[str, np.ndarray]]:
    """Read the chain from ``base_link`` to ``tip_link`` of a URDF file path or XML string.

    ``locked={"joint": position}`` freezes joints of the chain, or movable joints beyond
    ``tip_link`` (rad, or m for a prismatic joint; those beyond the tip are merged at 0 unless
    locked); ``limits={"joint": (lower, upper)}`` gives a ``continuous`` joint its range (default
    (−π, π), with an :class:`exo.ModelWarning`) or overrides a revolute joint's. Returns
    ``(joint_names, params)`` with the keys of :meth:`exo.ArmModel.params`; raises
    :class:`exo.UrdfError` naming the file and the element.
    """
    names, params, _ = _import(path_or_xml, base_link, tip_link, locked, limits, stacklevel=2)
    return names, params


def to_urdf(names: list[str], params: dict[str, Any], name: str = "exo_arm") -> str:
    """The chain ``(names, params)`` (the keys of :meth:`exo.ArmModel.params`) as a URDF string.

    The URDF has a ``base_link`` and one link ``<joint name>_link`` per joint; every number is
    written with full float64 precision, so :func:`parse_urdf` gives the parameters back exactly.
    The output loads unchanged in urdfdom-based parsers (pinocchio's ``buildModelFromXML``).
    """
    return _core.to_urdf([str(n) for n in names], dict(params), name)


def rpy_to_matrix(rpy: Any) -> np.ndarray:
    """R = Rz(yaw)·Ry(pitch)·Rx(roll) for rpy = (roll, pitch, yaw), rad (URDF fixed axes)."""
    return _core.rpy_to_matrix(rpy)


def matrix_to_rpy(rot: Any) -> np.ndarray:
    """(roll, pitch, yaw) with R = Rz(yaw)·Ry(pitch)·Rx(roll), pitch in [−π/2, π/2] (robust at gimbal lock)."""
    return _core.matrix_to_rpy(rot)
