"""The patient inside the device (``docs/coupled.md``, issue 32): the subject's own arm
(:class:`HumanArm`), cuffs (:class:`Cuff`) and the coupled plant (:class:`CoupledPlant`) that
:func:`exo.simulate` runs in place of an :class:`exo.ArmModel`, and its result
(:class:`CoupledResult`) with the human joints, the cuff wrenches and their metrics.

The model and the run are Rust (exo-core ``coupled_arm``, exo-sim ``run_coupled``); every value
is checked here, once, where it enters, each error naming the argument.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _core
from ._validate import finite_array, number, positive
from .controllers import Controller, make_controller
from .errors import ValidationError, name_joints
from .metrics import rms
from .model import HEIGHT_RANGE_M, MASS_RANGE_KG, ArmModel, _plausible
from .result import UNFINISHED, SimResult
from .trajectory import check_limits, periodic_for

__all__ = [
    "HumanArm",
    "Cuff",
    "CoupledPlant",
    "CoupledResult",
    "HUMAN_JOINT_NAMES",
    "HUMAN_OF_DEVICE",
    "CUFF_NAMES",
    "CENTRES",
    "PATIENTS",
    "HUMAN_PATIENT_STIFFNESS",
    "HUMAN_PATIENT_DAMPING",
    "HUMAN_PATIENT_STRENGTH",
    "human_posture",
    "on_human_joints",
    "voluntary_patient",
    "record_coupled",
    "COUPLED_CHANNELS",
]

Array = np.ndarray

#: The human arm's joints, in chain order (exo-core ``HUMAN_ARM_JOINT_NAMES``).
HUMAN_JOINT_NAMES: tuple[str, ...] = tuple(_core.HUMAN_ARM_JOINT_NAMES)
#: Each device joint's human joint (SR → SH_ABD, SP → SH_FLEX, EP → EL_FLEX, WY → WR_DEV; exo-sim
#: ``HUMAN_OF_DEVICE``): where the human arm's tracking is compared with the reference.
HUMAN_OF_DEVICE: tuple[int, ...] = tuple(_core.HUMAN_OF_DEVICE)
#: The cuffs, in order: upper arm, forearm, hand (on the device's SP, EP and WY links).
CUFF_NAMES: tuple[str, ...] = tuple(_core.CUFF_NAMES)
#: The anatomical centres a misalignment moves, in order.
CENTRES: tuple[str, ...] = ("shoulder", "elbow", "wrist")
#: The patients :func:`exo.simulate` puts on the human joints of a coupled plant, by name:
#: ``"paper"`` (τ_h − F_ext of eqs. (73)–(74) on the joints the device drives), ``"passive"`` (a
#: relaxed patient's joint stiffness and damping, exo-core ``PassiveJoint::for_arm`` of the human
#: arm), ``"none"``.
PATIENTS: tuple[str, ...] = ("passive", "paper", "none")
#: The patient of a coupled run when :func:`exo.simulate` is not given one: the relaxed patient.
#: (The paper's τ_h of eq. (73) has negative damping, docs/paper-notes.md reading 9; on the
#: human wrist alone — the hand, ≈ 3.5e-3 kg·m², held by the soft hand cuff — it drives the hand
#: unstable within 15 ms, so ``"paper"`` is there only when asked for.)
DEFAULT_PATIENT: str = "passive"


#: A voluntary patient's feedback stiffness K_h on the human joints, N·m/rad
#: (:data:`HUMAN_JOINT_NAMES` order): the default arm's :data:`exo.modes.PATIENT_STIFFNESS` on the
#: joints the device drives (SH_ABD, SH_FLEX, EL_FLEX, WR_DEV = SR, SP, EP, WY) and, **assumed**,
#: 20 on humeral rotation (it carries the forearm and hand), 3 on pronation and wrist flexion (as
#: the wrist's deviation).
HUMAN_PATIENT_STIFFNESS: tuple[float, ...] = (30.0, 30.0, 20.0, 20.0, 3.0, 3.0, 3.0)
#: B_h on the human joints, N·m·s/rad (as above: 0.1 × K_h).
HUMAN_PATIENT_DAMPING: tuple[float, ...] = (3.0, 3.0, 2.0, 2.0, 0.3, 0.3, 0.3)
#: τ_max on the human joints, N·m: the default arm's :data:`exo.modes.PATIENT_STRENGTH` on the
#: driven joints; humeral rotation 40, pronation 8, wrist flexion 10 (adult isometric maxima are
#: ≈ 30–50, 5–10 and 8–12 N·m).
HUMAN_PATIENT_STRENGTH: tuple[float, ...] = (60.0, 60.0, 40.0, 30.0, 8.0, 8.0, 10.0)


class _Default(str):
    """:func:`exo.simulate`'s default ``disturbance``: the string ``"paper"`` for an ArmModel,
    told apart (by identity) from a ``"paper"`` passed by hand, so that a coupled run without a
    patient given gets :data:`DEFAULT_PATIENT`."""

    __slots__ = ()


#: The default ``disturbance`` of :func:`exo.simulate` (equal to ``"paper"``).
PAPER_DEFAULT: str = _Default("paper")
#: Largest misalignment offset accepted, m: 10 cm (published offsets are 0–3 cm; beyond 10 cm the
#: cuffs' linear springs are far outside the range they were measured in).
MAX_OFFSET_M: float = 0.10
#: Largest misalignment tilt accepted, rad (45°; published tilts are 0–10°).
MAX_TILT_RAD: float = math.pi / 4


class HumanArm:
    """The subject's own arm: 7 joints (:data:`HUMAN_JOINT_NAMES`, ``docs/coupled.md``) with
    de Leva's segments for ``height`` (m, :data:`exo.model.HEIGHT_RANGE_M`) and ``mass`` (kg,
    :data:`exo.model.MASS_RANGE_KG`), scaled as in :class:`exo.ArmModel`. ``side``: ``"right"``
    (the only arm modelled: the default device is a right arm)."""

    __slots__ = ("height", "mass", "side")

    def __init__(self, height: float = 1.75, mass: float = 75.0, side: str = "right") -> None:
        self.height = _plausible("height", height, HEIGHT_RANGE_M, "m")
        self.mass = _plausible("mass", mass, MASS_RANGE_KG, "kg")
        if side != "right":
            raise ValidationError(
                f"side: expected 'right' (the default device is a right arm; a left arm is not modelled), "
                f"got {side!r}"
            )
        self.side = side

    @property
    def joint_names(self) -> list[str]:
        return list(HUMAN_JOINT_NAMES)

    @property
    def ranges(self) -> dict[str, tuple[float, float]]:
        """Each joint's range of motion (lower, upper), rad (not enforced; ``docs/coupled.md``)."""
        return {n: (float(lo), float(hi)) for n, (lo, hi) in zip(HUMAN_JOINT_NAMES, _core.HUMAN_ARM_RANGES)}

    def __repr__(self) -> str:
        return f"HumanArm(height={self.height:g}, mass={self.mass:g}, side={self.side!r})"


def _per_axis(name: str, value: Any, unit: str) -> tuple[float, float, float]:
    """A number ≥ 0 for every axis of the cuff frame, or three of them (x, y, z)."""
    arr = finite_array(name, value, unit=unit)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise ValidationError(
            f"{name}: expected a number or three (x, y, z) in {unit}, got shape {arr.shape}"
        )
    if np.any(arr < 0):
        raise ValidationError(f"{name}: expected values >= 0 {unit}, got {arr.tolist()}")
    x, y, z = (float(v) for v in arr)
    return x, y, z


@dataclass(frozen=True, init=False)
class Cuff:
    """A cuff: a 6-DOF spring-damper between a device link and the human segment inside it
    (``docs/coupled.md``). Each value is a number (every axis) or three (x, y, z of the cuff
    frame: the device link's axes; z along the segment).

    Attributes:
        stiffness: translational stiffness, N/m (default 3700, 3150, 2250: Schiebl et al., Sensors
            25(15):4605, 2025; usual range 1000–10000).
        damping: translational damping, N·s/m (default 30, assumed; usual range 10–200).
        rotational_stiffness: N·m/rad (default 10.6, 12.0, 2.0, the same source; usual 1–30).
        rotational_damping: N·m·s/rad (default 0.05, assumed; usual 0.01–0.5).
        force_limit: the spring force's largest magnitude (the strap slips), N, or None (default:
            none; usual 50–300).
    """

    stiffness: tuple[float, float, float]
    damping: tuple[float, float, float]
    rotational_stiffness: tuple[float, float, float]
    rotational_damping: tuple[float, float, float]
    force_limit: float | None

    def __init__(
        self,
        stiffness: Any = None,
        damping: Any = None,
        rotational_stiffness: Any = None,
        rotational_damping: Any = None,
        force_limit: Any = None,
    ) -> None:
        def given(value: Any, default: Any) -> Any:
            return default if value is None else value

        put = object.__setattr__
        put(self, "stiffness", _per_axis("stiffness", given(stiffness, _core.CUFF_STIFFNESS), "N/m"))
        put(self, "damping", _per_axis("damping", given(damping, _core.CUFF_DAMPING), "N·s/m"))
        rot_k = given(rotational_stiffness, _core.CUFF_ROTATIONAL_STIFFNESS)
        put(self, "rotational_stiffness", _per_axis("rotational_stiffness", rot_k, "N·m/rad"))
        rot_c = given(rotational_damping, _core.CUFF_ROTATIONAL_DAMPING)
        put(self, "rotational_damping", _per_axis("rotational_damping", rot_c, "N·m·s/rad"))
        put(
            self,
            "force_limit",
            None if force_limit is None else positive("force_limit", force_limit, unit="N"),
        )

    def scaled(self, stiffness: float = 1.0, damping: float = 1.0) -> Cuff:
        """This cuff with every stiffness × ``stiffness`` and every damping × ``damping`` (≥ 0)."""
        k = number("stiffness", stiffness)
        c = number("damping", damping)
        if k < 0 or c < 0:
            raise ValidationError(
                f"stiffness, damping: expected factors >= 0, got {stiffness!r}, {damping!r}"
            )
        return Cuff(
            np.multiply(self.stiffness, k),
            np.multiply(self.damping, c),
            np.multiply(self.rotational_stiffness, k),
            np.multiply(self.rotational_damping, c),
            self.force_limit,
        )

    def _args(self) -> tuple[Any, ...]:
        return (
            self.stiffness,
            self.damping,
            self.rotational_stiffness,
            self.rotational_damping,
            self.force_limit,
        )


def _centres(name: str, value: Any, bound: float, unit: str) -> list[list[float]]:
    """``value`` as the (3, 3) shoulder/elbow/wrist vectors: None (zeros), a dict by centre name of
    3-vectors, or a (3, 3) array; every entry finite and within ±``bound``."""
    out = np.zeros((3, 3))
    if value is None:
        return out.tolist()
    if isinstance(value, Mapping):
        for key, v in value.items():
            if key not in CENTRES:
                raise ValidationError(f"{name}: expected keys among {', '.join(CENTRES)}, got {key!r}")
            arr = finite_array(f"{name}[{key!r}]", v, unit=unit)
            if arr.shape != (3,):
                raise ValidationError(
                    f"{name}[{key!r}]: expected three values (x, y, z) in {unit}, got shape {arr.shape}"
                )
            out[CENTRES.index(key)] = arr
    else:
        arr = finite_array(name, value, unit=unit)
        if arr.shape != (3, 3):
            raise ValidationError(
                f"{name}: expected a dict {{'shoulder': (x, y, z), ...}} or a (3, 3) array (rows: "
                f"{', '.join(CENTRES)}) in {unit}, got shape {arr.shape}"
            )
        out[:] = arr
    if np.any(np.abs(out) > bound):
        raise ValidationError(
            f"{name}: expected every component within ±{bound:g} {unit}, got {out.tolist()}"
        )
    return out.tolist()


class CoupledPlant:
    """The device alone, the subject's arm inside it and three cuffs between them
    (``docs/coupled.md``): pass it to :func:`exo.simulate` as the plant.

    Args:
        device: the exoskeleton: None, or the default arm ``exo.ArmModel(height, mass)`` of the
            human's height and mass (the coupled plant keeps its device links only; no other device
            is modelled).
        human: the subject's arm (default ``HumanArm()``).
        cuffs: None (the three default cuffs), one :class:`Cuff` (the same on the upper arm, the
            forearm and the hand), three of them in the order of :data:`CUFF_NAMES`, or a dict by
            cuff name (the others default).
        misalignment: offsets of the human shoulder, elbow and wrist centres from the device's axes,
            m (in the proximal segment's frame: x anterior, y left, z up at q = 0): a dict by
            :data:`CENTRES` name of (x, y, z), or a (3, 3) array; default none.
        tilt: tilts of the human axes at those centres (rotation vectors, rad), as ``misalignment``.

    ``lumped`` is the rigid equivalent ``exo.ArmModel(height, mass)``: the controllers' nominal
    model and the model the reference is checked against.
    """

    __slots__ = ("human", "cuffs", "offsets", "tilts", "lumped")

    def __init__(
        self,
        device: Any = None,
        human: HumanArm | None = None,
        cuffs: Any = None,
        misalignment: Any = None,
        tilt: Any = None,
    ) -> None:
        if human is None:
            human = HumanArm()
        if not isinstance(human, HumanArm):
            raise ValidationError(f"human: expected an exo.HumanArm, got {type(human).__name__}")
        self.human = human
        self.lumped = ArmModel(human.height, human.mass)
        if device is not None:
            same = isinstance(device, ArmModel) and all(
                np.array_equal(np.asarray(a), np.asarray(b))
                for a, b in zip(device.params().values(), self.lumped.params().values())
            )
            if not same:
                raise ValidationError(
                    f"device: expected None or the default arm exo.ArmModel({human.height:g}, {human.mass:g}) of "
                    f"the human's height and mass (only the default device is modelled), got {device!r}"
                )
        self.cuffs = self._cuffs(cuffs)
        self.offsets = _centres("misalignment", misalignment, MAX_OFFSET_M, "m")
        self.tilts = _centres("tilt", tilt, MAX_TILT_RAD, "rad")

    @staticmethod
    def _cuffs(cuffs: Any) -> tuple[Cuff, ...]:
        n = len(CUFF_NAMES)
        if cuffs is None:
            return (Cuff(),) * n
        if isinstance(cuffs, Cuff):
            return (cuffs,) * n
        if isinstance(cuffs, Mapping):
            out = dict.fromkeys(CUFF_NAMES, Cuff())
            for key, c in cuffs.items():
                if key not in CUFF_NAMES or not isinstance(c, Cuff):
                    raise ValidationError(
                        f"cuffs: expected a dict of exo.Cuff by {', '.join(CUFF_NAMES)}, got {key!r}: {c!r}"
                    )
                out[key] = c
            return tuple(out.values())
        if isinstance(cuffs, Sequence) and not isinstance(cuffs, str):
            if len(cuffs) != n or not all(isinstance(c, Cuff) for c in cuffs):
                raise ValidationError(
                    f"cuffs: expected {n} exo.Cuff ({', '.join(CUFF_NAMES)}), got {cuffs!r:.120}"
                )
            return tuple(cuffs)
        raise ValidationError(
            f"cuffs: expected None, an exo.Cuff, {n} of them or a dict by cuff name, got {type(cuffs).__name__}"
        )

    @property
    def joint_names(self) -> list[str]:
        """The device's joints (those of :attr:`lumped`)."""
        return self.lumped.joint_names

    @property
    def n_joints(self) -> int:
        return self.lumped.n_joints

    @property
    def human_model(self) -> ArmModel:
        """The human arm alone (exo-core ``human_arm`` with this plant's misalignment: 7 joints,
        :data:`HUMAN_JOINT_NAMES`, no friction) as an :class:`exo.ArmModel`: its dynamics, and the
        limb of :func:`voluntary_patient`."""
        h = self.human
        return ArmModel._wrap(
            _core.human_arm_model(height=h.height, mass=h.mass, offsets=self.offsets, tilts=self.tilts)
        )

    @property
    def misalignment(self) -> dict[str, list[float]]:
        """The offsets by centre, m."""
        return dict(zip(CENTRES, self.offsets))

    def __repr__(self) -> str:
        moved = {k: v for k, v in self.misalignment.items() if any(v)}
        return f"CoupledPlant(human={self.human!r}, misalignment={moved})"


def _stats(v: Array) -> tuple[Array, Array]:
    """Per cuff, the peak and the RMS of the magnitude of ``v`` (steps, cuffs, 3)."""
    if v.shape[0] == 0:
        z = np.zeros(v.shape[1])
        return z, z
    mag = np.linalg.norm(v, axis=2)
    return mag.max(axis=0), rms(mag)


@dataclass(frozen=True)
class CoupledResult(SimResult):
    """The result of :func:`exo.simulate` on a :class:`CoupledPlant`: the device's per-step
    arrays (every :class:`exo.SimResult` field; ``disturbance_true`` is the torque the cuffs put on
    the device's joints) and, beside them, per step:

    ``human_q``, ``human_qd`` (steps, 7) rad, rad/s (:data:`HUMAN_JOINT_NAMES`);
    ``patient_torque`` (steps, 7) N·m, the patient's torque on the human joints;
    ``cuff_force``, ``cuff_torque`` (steps, 3, 3) N, N·m, each cuff's wrench on the human (base
    frame; cuffs in the order of :data:`CUFF_NAMES`); ``cuff_deflection`` (steps, 3, 3) m, p_H − p_D
    of each cuff; ``substeps`` (steps,) the RK4 sub-steps of each control period. The
    misalignment is fixed over a run: ``misalignment`` and ``tilt`` (by centre, m and rad).
    """

    human_q: Array = field(default_factory=lambda: np.zeros((0, 7)))
    human_qd: Array = field(default_factory=lambda: np.zeros((0, 7)))
    patient_torque: Array = field(default_factory=lambda: np.zeros((0, 7)))
    cuff_force: Array = field(default_factory=lambda: np.zeros((0, 3, 3)))
    cuff_torque: Array = field(default_factory=lambda: np.zeros((0, 3, 3)))
    cuff_deflection: Array = field(default_factory=lambda: np.zeros((0, 3, 3)))
    substeps: Array = field(default_factory=lambda: np.zeros(0, dtype=np.uint64))
    misalignment: dict[str, list[float]] = field(default_factory=dict)
    tilt: dict[str, list[float]] = field(default_factory=dict)

    @property
    def human_joint_names(self) -> list[str]:
        return list(HUMAN_JOINT_NAMES)

    @property
    def human_of_device(self) -> tuple[int, ...]:
        """:data:`HUMAN_OF_DEVICE`: each device joint's human joint."""
        return HUMAN_OF_DEVICE

    @property
    def cuff_names(self) -> list[str]:
        return list(CUFF_NAMES)

    @property
    def human_error(self) -> Array:
        """The human joints the device drives (:data:`HUMAN_OF_DEVICE`) minus the device's
        reference, (steps, 4) rad: how well the *patient* follows the therapy."""
        return self.human_q[:, list(HUMAN_OF_DEVICE)] - self.q_ref

    def human_rms_error(self, t_from: float = 0.0) -> Array:
        """RMS of :attr:`human_error` per device joint (4,), rad, over t ≥ ``t_from``: beside
        :meth:`rms_error` (the device's). NaN for a run that did not finish."""
        t_from = number("t_from", t_from, unit="s")
        mask = self.t >= t_from
        if self.status in UNFINISHED or not mask.any():
            return np.full(len(HUMAN_OF_DEVICE), math.nan)
        return rms(self.human_error[mask])

    def human_range_of_motion(self) -> Array:
        """Per human joint, the range of motion achieved, max − min of ``human_q`` (7,), rad."""
        if len(self.t) == 0:
            return np.zeros(len(HUMAN_JOINT_NAMES))
        return self.human_q.max(axis=0) - self.human_q.min(axis=0)

    def reference_range_of_motion(self) -> Array:
        """Per device joint, the range of motion of the reference, max − min (4,), rad: what
        :meth:`human_range_of_motion` at :data:`HUMAN_OF_DEVICE` is to be compared with."""
        if len(self.t) == 0:
            return np.zeros(self.q_ref.shape[1])
        return self.q_ref.max(axis=0) - self.q_ref.min(axis=0)

    def cuff_force_stats(self) -> dict[str, tuple[float, float]]:
        """Per cuff (:data:`CUFF_NAMES`), the peak and the RMS of the interaction force's
        magnitude over the run, N."""
        peak, rms = _stats(self.cuff_force)
        return {n: (float(p), float(r)) for n, p, r in zip(CUFF_NAMES, peak, rms)}

    def cuff_torque_stats(self) -> dict[str, tuple[float, float]]:
        """Per cuff, the peak and the RMS of the interaction torque's magnitude, N·m."""
        peak, rms = _stats(self.cuff_torque)
        return {n: (float(p), float(r)) for n, p, r in zip(CUFF_NAMES, peak, rms)}

    def patient_torque_recovered(self) -> Array:
        """Per device joint (4,), the share of the patient's torque that the observer's Q̂
        recovers: 1 − RMS(τ_h − Q̂) / RMS(τ_h), τ_h the patient's torque on the human joint the
        device joint drives (:data:`HUMAN_OF_DEVICE`). 1: all of it; 0: no better than Q̂ = 0;
        negative: Q̂ carries more than the patient (the observer also absorbs the difference
        between the controller's lumped model and the device with a compliant patient inside).
        NaN without an observer (not the RBFNN controller) or for a joint with no patient torque."""
        n = len(HUMAN_OF_DEVICE)
        if self.disturbance_estimate is None or len(self.t) == 0:
            return np.full(n, math.nan)
        tau_h = self.patient_torque[:, list(HUMAN_OF_DEVICE)]
        size = rms(tau_h)
        miss = rms(tau_h - self.disturbance_estimate)
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(size > 0, 1.0 - miss / size, math.nan)

    def coupled_metrics(self) -> dict[str, Any]:
        """The metrics of issue 32, JSON-ready (NaN as None): device and human tracking RMS per
        device joint, the human range of motion against the reference's, peak/RMS force and
        torque per cuff, the share of the patient's torque Q̂ recovers, and the sub-steps."""

        def js(a: Any) -> list[float | None]:
            return [float(x) if math.isfinite(x) else None for x in np.ravel(a)]

        stats_f, stats_t = self.cuff_force_stats(), self.cuff_torque_stats()
        return {
            "device_rms_error_rad": dict(zip(self.joint_names, js(self.rms_error()))),
            "human_rms_error_rad": dict(
                zip((HUMAN_JOINT_NAMES[h] for h in HUMAN_OF_DEVICE), js(self.human_rms_error()))
            ),
            "human_range_of_motion_rad": dict(zip(HUMAN_JOINT_NAMES, js(self.human_range_of_motion()))),
            "reference_range_of_motion_rad": dict(
                zip(self.joint_names, js(self.reference_range_of_motion()))
            ),
            "cuff_force_n": {n: {"peak": p, "rms": r} for n, (p, r) in stats_f.items()},
            "cuff_torque_nm": {n: {"peak": p, "rms": r} for n, (p, r) in stats_t.items()},
            "patient_torque_recovered": dict(zip(self.joint_names, js(self.patient_torque_recovered()))),
            "max_substeps": int(self.substeps.max()) if len(self.substeps) else 0,
            "misalignment_m": self.misalignment,
            "tilt_rad": self.tilt,
        }

    def coupled_summary(self) -> str:
        """Lines for a terminal: device and human tracking, range of motion, cuff forces and
        torques, the share of the patient's torque Q̂ recovers."""
        dev, hum = self.rms_error(), self.human_rms_error()
        pairs = zip(self.joint_names, (HUMAN_JOINT_NAMES[h] for h in HUMAN_OF_DEVICE), dev, hum)
        lines = [
            "RMS error (rad), device / human: "
            + ", ".join(f"{d} {a:.4f} / {h} {b:.4f}" for d, h, a, b in pairs)
        ]
        rom, ref = self.human_range_of_motion(), self.reference_range_of_motion()
        lines.append(
            "range of motion (rad), human / reference: "
            + ", ".join(
                f"{HUMAN_JOINT_NAMES[h]} {rom[h]:.3f} / {ref[j]:.3f}" for j, h in enumerate(HUMAN_OF_DEVICE)
            )
            + "; "
            + ", ".join(
                f"{HUMAN_JOINT_NAMES[h]} {rom[h]:.3f}" for h in range(len(rom)) if h not in HUMAN_OF_DEVICE
            )
        )
        f, t = self.cuff_force_stats(), self.cuff_torque_stats()
        lines.append(
            "cuff force peak / RMS (N): " + ", ".join(f"{n} {p:.1f} / {r:.1f}" for n, (p, r) in f.items())
        )
        lines.append(
            "cuff torque peak / RMS (N·m): " + ", ".join(f"{n} {p:.2f} / {r:.2f}" for n, (p, r) in t.items())
        )
        share = self.patient_torque_recovered()
        lines.append(
            "patient torque recovered by Q̂: "
            + ", ".join(f"{n} {s:.2f}" for n, s in zip(self.joint_names, share))
        )
        return "\n".join(lines)


def human_posture(q_device: Any) -> Array:
    """The human posture (7,) the device's posture ``q_device`` (4,) implies: each driven human
    joint (:data:`HUMAN_OF_DEVICE`) at its device joint, the three the device lacks at 0 (exo-core
    ``human_posture``)."""
    q = finite_array("q_device", q_device, unit="rad")
    if q.shape != (len(HUMAN_OF_DEVICE),):
        raise ValidationError(
            f"q_device: expected the device's {len(HUMAN_OF_DEVICE)} joint angles, got shape {q.shape}"
        )
    out = np.zeros(len(HUMAN_JOINT_NAMES))
    out[list(HUMAN_OF_DEVICE)] = q
    return out


def voluntary_patient(
    plant: CoupledPlant,
    intention: Any,
    *,
    reaction: float = 0.15,
    stiffness: Any = HUMAN_PATIENT_STIFFNESS,
    damping: Any = HUMAN_PATIENT_DAMPING,
    strength: Any = HUMAN_PATIENT_STRENGTH,
    capacity: Any = 1.0,
) -> _core.Disturbance:
    """A voluntary patient (:func:`exo.modes.voluntary_patient`, docs/modes.md) on the *human*
    joints of ``plant``: τ_h = sat_{c τ_max}(c [ID_h(q_i, q̇_i, q̈_i) + K_h (q_i − q_h) + B_h
    (q̇_i − q̇_h)]), ID_h the human arm's own inverse dynamics (:attr:`CoupledPlant.human_model`,
    misalignment included), ``intention`` an :mod:`exo.trajectory` trajectory of the 7 human
    joints (e.g. ``min_jerk(human_posture(a), human_posture(b), …)``), the gains per human joint
    (:data:`HUMAN_PATIENT_STIFFNESS`, …) or one number. Pass it as ``disturbance=`` to
    :func:`exo.simulate` with the plant; a built-in disturbance (runs without the GIL)."""
    from .modes import voluntary_patient as on_arm

    if not isinstance(plant, CoupledPlant):
        raise ValidationError(f"plant: expected an exo.CoupledPlant, got {type(plant).__name__}")
    n = len(HUMAN_JOINT_NAMES)
    if isinstance(intention, _core.Trajectory) and intention.n_joints != n:
        raise ValidationError(
            f"intention: expected a trajectory of the human arm's {n} joints (exo.coupled.human_posture "
            f"maps a device posture), got {intention.n_joints} joints"
        )
    human = plant.human_model
    # exo-core's VoluntaryPatient takes the limb as (limb + device) − device; the human arm has
    # no device and no friction, and inverse dynamics is linear in the masses and inertias, so
    # ID(2·human) − ID(human) = ID(human) (a massless "device" chain is refused by exo-core).
    return on_arm(
        human.with_mass_scale(2.0),
        intention,
        device=human,
        reaction=reaction,
        stiffness=stiffness,
        damping=damping,
        strength=strength,
        capacity=capacity,
    )


def on_human_joints(disturbance: Any) -> Any:
    """A patient written for the device's joints (a scenario's disturbance: a name, None, an
    exo disturbance or a callable ``f(t, q, qd) -> (4,)``) as a patient on the human arm: a name
    or None as it is (``"paper"`` is already eqs. (73)–(74) on the human joints the device
    drives); otherwise a callable evaluated at the human joints the device drives
    (:data:`HUMAN_OF_DEVICE`: their positions and velocities) whose torque acts on them, 0 on
    the three the device lacks. Runs with the GIL (a Python call per step)."""
    if disturbance is None or isinstance(disturbance, str):
        return disturbance
    torque = getattr(disturbance, "torque", None)
    f = torque if callable(torque) else disturbance
    if not callable(f):
        raise ValidationError(
            f"disturbance: expected a name, None, an exo disturbance or a callable, got {type(disturbance).__name__}"
        )
    pick = list(HUMAN_OF_DEVICE)

    def patient(t: float, q: Array, qd: Array) -> Array:
        tau = np.asarray(f(t, q[pick], qd[pick]), dtype=float)
        if tau.shape != (len(pick),):
            raise ValidationError(
                f"disturbance: a patient for the device's joints must return ({len(pick)},), got shape {tau.shape}"
            )
        out = np.zeros(len(HUMAN_JOINT_NAMES))
        out[pick] = tau
        return out

    return patient


#: The coupled run's own channels in an MCAP recording (:func:`record_coupled`, on ``/exo/extra``
#: beside the device's ``STEP_FIELDS`` topics): per step the human arm's ``human_q`` (rad) and
#: ``human_qd`` (rad/s), 7 values each in :data:`HUMAN_JOINT_NAMES` order, the patient's torque
#: ``patient_torque`` (N·m, 7), and per cuff (:data:`CUFF_NAMES`) its force ``cuff_force_<name>``
#: (N), torque ``cuff_torque_<name>`` (N·m) and deflection ``cuff_deflection_<name>`` (m), each
#: (x, y, z) in the base frame, on the human; and ``substeps``.
COUPLED_CHANNELS: tuple[str, ...] = (
    "human_q",
    "human_qd",
    "patient_torque",
    *(f"cuff_{what}_{c}" for what in ("force", "torque", "deflection") for c in CUFF_NAMES),
    "substeps",
)


def record_coupled(
    result: CoupledResult, path: Any, plant: CoupledPlant, *, encoding: str = "protobuf"
) -> str:
    """Writes the coupled run ``result`` of ``plant`` to the MCAP file ``path``: the device's
    per-step fields as any run's (the device drawn in Foxglove's 3D panel from ``plant.lumped``)
    and the human arm and the cuffs as :data:`COUPLED_CHANNELS` on ``/exo/extra``
    (:func:`exo.read_mcap` gives them back in ``meta["extra"]``), the misalignment and the cuffs
    in the run's metadata, and the run's status. Written after the run (a Python loop, ≈ 10 µs a
    step). Returns the path."""
    from .recording import STEP_FIELDS, McapRecorder

    if not isinstance(result, CoupledResult):
        raise ValidationError(f"result: expected an exo.CoupledResult, got {type(result).__name__}")
    if not isinstance(plant, CoupledPlant):
        raise ValidationError(f"plant: expected an exo.CoupledPlant, got {type(plant).__name__}")
    meta = {
        "plant": repr(plant),
        "human_joint_names": list(HUMAN_JOINT_NAMES),
        "cuff_names": list(CUFF_NAMES),
        "misalignment_m": result.misalignment,
        "tilt_rad": result.tilt,
        "cuffs": [
            dict(
                zip(
                    ("stiffness", "damping", "rotational_stiffness", "rotational_damping", "force_limit"),
                    c._args(),
                )
            )
            for c in plant.cuffs
        ],
        "controller": result.controller,
    }
    columns = {k: np.asarray(getattr(result, k)) for k in STEP_FIELDS if getattr(result, k, None) is not None}
    steps = len(result.t)
    columns = {k: v for k, v in columns.items() if len(v) == steps and np.all(np.isfinite(v))}
    extra: dict[str, Array] = {
        "human_q": np.asarray(result.human_q),
        "human_qd": np.asarray(result.human_qd),
        "patient_torque": np.asarray(result.patient_torque),
    }
    for what in ("force", "torque", "deflection"):
        arr = np.asarray(getattr(result, f"cuff_{what}"))
        for i, c in enumerate(CUFF_NAMES):
            extra[f"cuff_{what}_{c}"] = arr[:, i, :]
    extra["substeps"] = np.asarray(result.substeps, dtype=float)
    rec = McapRecorder(path, metadata=meta, arm=plant.lumped, encoding=encoding)
    try:
        for k in range(steps):
            rec.log(
                float(result.t[k]),
                **{name: v[k] for name, v in columns.items()},
                **{name: v[k] for name, v in extra.items() if np.all(np.isfinite(v[k]))},
            )
    except BaseException as exc:
        rec.close("error", f"{type(exc).__name__}: {exc}")
        raise
    rec.close(result.status, result.reason or None)
    return str(path)


def simulate_coupled(
    plant: CoupledPlant,
    controller: Any,
    reference: Any,
    settings: tuple[float, float, int, float, float],
    patient: Any,
    q0: Any,
    qd0: Any,
    *,
    check_reference: bool,
    unsupported: Mapping[str, Any],
    prepare_only: bool = False,
) -> CoupledResult:
    """:func:`exo.simulate` on a :class:`CoupledPlant` (its arguments, ``settings`` checked by
    :func:`exo.simulation.check_settings`). ``patient`` is ``simulate``'s ``disturbance``: the
    torque on the *human* joints (a name of :data:`PATIENTS`, None, or a callable
    ``f(t, q_h, qd_h) -> (7,)``), times ``disturbance_scale``. ``unsupported``: the options of
    ``simulate`` a coupled run does not take yet, refused unless at their defaults. With
    ``prepare_only`` it returns (the binding's keyword arguments, the controller) instead of
    running (:func:`exo.simulate_batch`)."""
    for name, value in unsupported.items():
        if value not in (None, False):
            raise ValidationError(
                f"{name}: not available for an exo.CoupledPlant yet (docs/coupled.md); got {value!r}"
            )
    duration, dt, substeps, speed_bound, scale = settings
    nominal = plant.lumped
    if isinstance(controller, str):
        controller = make_controller(controller, nominal)
    if reference is None:
        reference = periodic_for(nominal, named="reference", instead="pass an exo.trajectory trajectory")
    if not isinstance(reference, _core.Trajectory):
        raise ValidationError(
            f"reference: expected an exo.trajectory trajectory for a CoupledPlant, got {type(reference).__name__}"
        )
    if not isinstance(check_reference, bool):
        raise ValidationError(f"check_reference: expected True or False, got {check_reference!r}")
    if check_reference and reference.n_joints == nominal.n_joints:
        check_limits(reference, nominal, duration, dt=0.01, what="reference")
    if isinstance(patient, str) and patient not in PATIENTS:
        raise ValidationError(
            f"disturbance: expected one of {', '.join(PATIENTS)}, None or a callable, got {patient!r}"
        )
    if callable(patient) and scale != 1.0:
        f: Callable[..., Any] = patient

        def patient(t: float, q: Array, qd: Array) -> Array:
            return scale * np.asarray(f(t, q, qd), dtype=float)

    if patient is PAPER_DEFAULT:
        patient = DEFAULT_PATIENT
    h = plant.human
    kwargs = dict(
        height=h.height,
        mass=h.mass,
        offsets=plant.offsets,
        tilts=plant.tilts,
        cuffs=[c._args() for c in plant.cuffs],
        controller=controller._inner if isinstance(controller, Controller) else controller,
        reference=reference,
        patient=patient,
        patient_scale=scale,
        duration=duration,
        dt=dt,
        substeps=substeps,
        speed_bound=speed_bound,
        q0=None if q0 is None else finite_array("q0", q0, ndim=1, unit="rad"),
        qd0=None if qd0 is None else finite_array("qd0", qd0, ndim=1, unit="rad/s"),
    )
    if prepare_only:
        return kwargs, controller  # type: ignore[return-value]
    return coupled_result(_core.simulate_coupled(**kwargs), plant, controller, kwargs)


def coupled_result(
    out: dict[str, Any], plant: CoupledPlant, controller: Any, kwargs: Mapping[str, Any]
) -> CoupledResult:
    """The :class:`CoupledResult` of the binding's result dict ``out`` of the run ``kwargs``
    (``simulate_coupled``'s arguments) of ``controller`` on ``plant``."""
    nominal = plant.lumped
    dt, patient, scale = kwargs["dt"], kwargs["patient"], kwargs["patient_scale"]
    duration, substeps, speed_bound = kwargs["duration"], kwargs["substeps"], kwargs["speed_bound"]
    if out["reason"]:
        # The core counts the device's joints, then the human's.
        out["reason"] = name_joints(
            out["reason"], [*nominal.joint_names, *(f"human {n}" for n in HUMAN_JOINT_NAMES)]
        )
    base = SimResult.from_arrays(
        out,
        dt=dt,
        controller=getattr(controller, "name", type(controller).__name__),
        joint_names=nominal.joint_names,
        meta={
            "duration": duration,
            "substeps": substeps,
            "disturbance": patient
            if isinstance(patient, str) or patient is None
            else str(getattr(patient, "name", "callable")),
            "disturbance_scale": scale,
            "speed_bound": speed_bound,
            "effort": [float(x) for x in nominal.params()["effort"]],
            "plant": repr(plant),
        },
    )
    fields = {k: getattr(base, k) for k in SimResult.__dataclass_fields__}
    return CoupledResult(
        **fields,
        human_q=out["human_q"],
        human_qd=out["human_qd"],
        patient_torque=out["patient_torque"],
        cuff_force=out["cuff_force"],
        cuff_torque=out["cuff_torque"],
        cuff_deflection=out["cuff_deflection"],
        substeps=out["substeps"],
        misalignment=dict(zip(CENTRES, plant.offsets)),
        tilt=dict(zip(CENTRES, plant.tilts)),
    )
