"""The arm model: a serial chain of revolute joints and its rigid-body dynamics."""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from . import _core
from ._validate import positive
from .errors import ValidationError
from .plausibility import check_plausible
from .urdf import MergedLink, _import

__all__ = ["ArmModel"]

Array = np.ndarray

#: Subject heights :class:`ArmModel` accepts, m. A bound of plausibility, not of accuracy: de Leva's
#: (1996) segment proportions come from young adults, and the range takes in children from about
#: 1.0 m up to beyond the tallest adults of anthropometric surveys (adult stature rarely leaves
#: 1.4–2.1 m; see e.g. NCD-RisC, "A century of trends in adult human height", eLife 2016).
HEIGHT_RANGE_M: tuple[float, float] = (1.0, 2.3)
#: Subject body masses :class:`ArmModel` accepts, kg: from a child of about 25 kg to beyond the
#: heaviest adults of anthropometric surveys; segment masses scale with it (de Leva 1996).
MASS_RANGE_KG: tuple[float, float] = (25.0, 250.0)


def _plausible(name: str, value: Any, bounds: tuple[float, float], unit: str) -> float:
    x = positive(name, value, unit=unit)
    lo, hi = bounds
    if not lo <= x <= hi:
        raise ValidationError(
            f"{name}: expected a subject {name} of {lo:g}–{hi:g} {unit} (anthropometric range), got {value!r}"
        )
    return x


def _description_text(path_or_xml: Any) -> str:
    """The URDF text of an import that succeeded (so of a bounded size): the string or bytes
    given, or the file's contents."""
    if isinstance(path_or_xml, bytes):
        return path_or_xml.decode("utf-8", errors="replace")
    if _source_label(path_or_xml) == "URDF string":
        return str(path_or_xml)
    with open(path_or_xml, encoding="utf-8", errors="replace") as f:
        return f.read()


def _source_label(path_or_xml: Any) -> str:
    """The file path, or "URDF string", as the import's messages name a source."""
    if isinstance(path_or_xml, bytes) or (
        isinstance(path_or_xml, str) and path_or_xml.lstrip("\ufeff").lstrip().startswith("<")
    ):
        return "URDF string"
    try:
        return os.fsdecode(path_or_xml)
    except TypeError:
        return "URDF string"


class ArmModel:
    """A serial chain of revolute joints (the paper's plant, eq. (1)) with its dynamics.

    ``ArmModel()`` is the default 4-DOF exoskeleton arm (joints SR, SP, EP, WY) for a subject of
    ``height`` (m, :data:`HEIGHT_RANGE_M`) and ``mass`` (kg, :data:`MASS_RANGE_KG`): human segments from de Leva (1996) plus exoskeleton links;
    see ``docs/model.md``. Other arms come from :meth:`from_urdf` or :meth:`from_params`.

    Models are immutable. Every function takes and returns float64 numpy arrays: ``q`` (n,) rad,
    ``qd`` (n,) rad/s, ``qdd`` (n,) rad/s², ``tau`` (n,) N·m.
    """

    __slots__ = ("_inner", "_merged", "_description", "_subject")

    def __init__(self, height: float = 1.75, mass: float = 75.0) -> None:
        h, m = (
            _plausible("height", height, HEIGHT_RANGE_M, "m"),
            _plausible("mass", mass, MASS_RANGE_KG, "kg"),
        )
        self._inner = _core.ArmModel.default_arm(h, m)
        self._merged: tuple[MergedLink, ...] = ()
        self._description: str | None = None
        # (height m, mass kg) of the default arm, for its device-alone model (exo.modes.device_arm).
        self._subject: tuple[float, float] | None = (h, m)

    @classmethod
    def _wrap(
        cls, inner: _core.ArmModel, merged: tuple[MergedLink, ...] = (), description: str | None = None
    ) -> ArmModel:
        obj = cls.__new__(cls)
        obj._inner = inner
        obj._merged = merged
        obj._description = description
        obj._subject = None
        return obj

    @classmethod
    def from_params(cls, joint_names: list[str], params: dict[str, Any]) -> ArmModel:
        """A chain from joint names and parameter arrays (the keys of :meth:`params`)."""
        if not isinstance(joint_names, (list, tuple)) or not all(isinstance(n, str) for n in joint_names):
            raise ValidationError(f"joint_names: expected a list of str, got {joint_names!r}")
        if not isinstance(params, dict):
            raise ValidationError(f"params: expected a dict of parameter arrays, got {type(params).__name__}")
        arm = cls._wrap(_core.ArmModel.from_params(list(joint_names), dict(params)))
        check_plausible(arm.joint_names, arm.params())
        return arm

    @classmethod
    def from_urdf(
        cls,
        path_or_xml: str | os.PathLike[str] | bytes,
        base_link: str | None = None,
        tip_link: str | None = None,
        locked: dict[str, float] | None = None,
        limits: dict[str, tuple[float, float]] | None = None,
    ) -> ArmModel:
        """Import the serial chain from ``base_link`` to ``tip_link`` of a URDF file path or XML string.

        ``base_link`` defaults to the root link, ``tip_link`` to the end of a chain that does not
        branch; joints branching off the chain before the tip are ignored. Fixed joints, and
        joints named in ``locked={"joint": position}``, are merged into their parent link, and
        everything beyond ``tip_link`` is merged into it (movable joints there at their
        ``locked`` value or 0): :attr:`merged_links` lists what was merged.
        ``limits={"joint": (lower, upper)}`` gives a ``continuous`` joint its range (default
        (−π, π), with an :class:`exo.ModelWarning`) or overrides a revolute joint's. A link
        without ``<inertial>`` is massless. A branch without ``tip_link``, a prismatic or mimic
        joint in the chain, a joint that moves no mass, a xacro file, a DTD declaring entities
        or a value above a ceiling of :mod:`exo.plausibility` raises :class:`exo.UrdfError`
        naming the element; see ``docs/model.md``.
        """
        names, params, merged = _import(path_or_xml, base_link, tip_link, locked, limits, stacklevel=2)
        arm = cls._wrap(_core.ArmModel.from_params(names, params), merged, _description_text(path_or_xml))
        check_plausible(arm.joint_names, arm.params(), source=_source_label(path_or_xml))
        return arm

    @property
    def description(self) -> str | None:
        """The URDF text this arm was read from, exactly as given (``package://`` mesh paths
        untouched; None for an arm not read from a file): :func:`exo.simulate` keeps it in a
        recording, on ``/robot_description``, for Foxglove's URDF layer (``docs/mcap.md``)."""
        return self._description

    @property
    def merged_links(self) -> tuple[MergedLink, ...]:
        """The URDF links merged into this arm's moving links by :meth:`from_urdf`
        (:class:`exo.urdf.MergedLink`: link name, mass kg, the joint it was merged into, and whether
        it lies beyond ``tip_link``), base to tip then beyond the tip; empty for other arms."""
        return self._merged

    def to_urdf(self, name: str = "exo_arm") -> str:
        """The chain as a URDF string (one link per joint, plus ``base_link``)."""
        if not isinstance(name, str) or not name:
            raise ValidationError(f"name: expected a non-empty str, got {name!r}")
        return _core.to_urdf(self.joint_names, self.params(), name)

    def params(self) -> dict[str, Array]:
        """Every parameter as float64 arrays: origin_xyz (n,3), origin_rpy (n,3), axis (n,3), mass (n,),
        com (n,3), inertia (n,3,3), lower/upper/velocity/effort (n,), viscous/coulomb/coulomb_velocity (n,),
        gravity (3,)."""
        return self._inner.params()

    @property
    def joint_names(self) -> list[str]:
        """Joint names in chain order, e.g. ``['SR', 'SP', 'EP', 'WY']``."""
        return self._inner.joint_names

    @property
    def n_joints(self) -> int:
        """Number of joints n."""
        return self._inner.n_joints

    @property
    def effort_limits(self) -> Array:
        """Actuator torque limits (n,), N·m."""
        return self.params()["effort"]

    @property
    def position_limits(self) -> tuple[Array, Array]:
        """Lower and upper joint limits, each (n,), rad."""
        p = self.params()
        return p["lower"], p["upper"]

    def mass_matrix(self, q: Any) -> Array:
        """M(q), (n, n), kg·m² — eq. (2), composite-rigid-body algorithm."""
        return self._inner.mass_matrix(q)

    def gravity(self, q: Any) -> Array:
        """G(q), (n,), N·m — eq. (5)."""
        return self._inner.gravity(q)

    def coriolis(self, q: Any, qd: Any) -> Array:
        """C(q, qd) qd, (n,), N·m — the Coriolis and centrifugal torque of eq. (1)."""
        return self._inner.coriolis(q, qd)

    def coriolis_matrix(self, q: Any, qd: Any) -> Array:
        """C(q, qd), (n, n) — eq. (4) (Christoffel symbols; Ṁ − 2C is skew-symmetric)."""
        return self._inner.coriolis_matrix(q, qd)

    def friction(self, qd: Any) -> Array:
        """Joint friction τ_f(qd) = viscous·qd + coulomb·tanh(qd / coulomb_velocity), (n,), N·m."""
        return self._inner.friction(qd)

    def inverse_dynamics(self, q: Any, qd: Any, qdd: Any) -> Array:
        """τ = M qdd + C qd + G + τ_f, (n,), N·m (recursive Newton–Euler)."""
        return self._inner.inverse_dynamics(q, qd, qdd)

    def forward_dynamics(self, q: Any, qd: Any, tau: Any) -> Array:
        """qdd = M⁻¹(τ − C qd − G − τ_f), (n,), rad/s² — eq. (7)."""
        return self._inner.forward_dynamics(q, qd, tau)

    def kinetic_energy(self, q: Any, qd: Any) -> float:
        """½ qdᵀ M(q) qd, J."""
        return self._inner.kinetic_energy(q, qd)

    def potential_energy(self, q: Any) -> float:
        """V(q) = −Σ m_i gᵀ c_i, J (G = ∂V/∂q)."""
        return self._inner.potential_energy(q)

    def link_poses(self, q: Any) -> Array:
        """Homogeneous transform of every joint frame in the base frame, (n, 4, 4)."""
        return self._inner.link_poses(q)

    def with_mass_scale(self, scale: float) -> ArmModel:
        """A copy with every link mass and inertia scaled by ``scale`` (> 0): a mismatched plant
        (the same robot to draw: its :attr:`description` is kept)."""
        return ArmModel._wrap(self._inner.with_mass_scale(positive("scale", scale)), (), self._description)

    def __repr__(self) -> str:
        mass = float(np.sum(self.params()["mass"]))
        return f"ArmModel(joints={self.joint_names}, total link mass={mass:.3f} kg)"
