"""Rehabilitation scenarios: each is data — a reference trajectory, a human-torque model, an
external disturbance, a duration and its rehabilitation meaning — that can be overridden field by
field (``dataclasses.replace`` or :meth:`Scenario.replace`). See ``docs/scenarios.md``.

``SCENARIOS`` maps a name to a scenario: ``periodic`` (the paper's Table 2 experiment) and the
four rehabilitation modes ``passive``, ``active_assisted``, ``resistive``, ``task_specific``.

Every scenario runs on any arm of 1–8 joints. On the default arm (joints SR, SP, EP, WY with the
default ranges, at any height and mass: :func:`is_default_arm`) the references and patients are
the numbers below. On another arm (also a 4-joint arm of those names with other ranges) each
joint moves through the same pattern in *fractions of its own range* (``ARM_*`` below; slowed
where a joint's velocity limit needs it, :data:`ARM_SPEED_SHARE`), and the patient is the default one scaled to the arm by its
joints' effective inertia (:func:`exo.disturbance.passive_for_arm`, ``resistive_for_arm``,
``external_for_arm``); the paper's τ_h (eq. (73)) is written for the paper's four joints and is
left out there. ``docs/scenarios.md`` gives the reasons.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core, coupled, modes, rehab_metrics
from . import disturbance as dist
from ._validate import positive
from .controllers import Controller, RbfnnDobController
from .coupled import CoupledPlant, on_human_joints
from .errors import ValidationError
from .metrics import rms
from .model import ArmModel
from .result import SimResult
from .simulation import REFERENCE_CHECK_DT, simulate
from .trajectory import (
    SPEED_SHARE,
    check_limits,
    min_jerk,
    multisine,
    periodic,
    range_middle,
    tones_about,
    via_points,
    within_limits,
)

__all__ = [
    "Scenario",
    "SCENARIOS",
    "SCENARIO_RUNS",
    "WITHIN_LIMITS_DURATION",
    "get",
    "is_default_arm",
    "TRANSPARENCY_REACH",
    "PERIODIC_PERIOD",
    "AAN_SESSION_MODE",
    "TransparencyAssessment",
    "transparency_assessment",
    "AanSession",
    "aan_session",
    "EFFORT_SETTLE_TIME",
    "EffortEstimate",
    "effort_estimate",
]


@dataclass(frozen=True)
class Scenario:
    """One rehabilitation scenario.

    Attributes:
        name: short name (a key of :data:`SCENARIOS`).
        title: a human title for figures and reports.
        meaning: what the scenario means in rehabilitation, one or two sentences.
        reference: builds the reference trajectory from the nominal model (limits, …);
            :meth:`replace` also takes a trajectory.
        disturbance: builds the disturbance handed to :func:`exo.simulate` from the nominal model
            and the reference: ``"paper"``, ``"none"``, a callable ``f(t, q, qd)`` or a built-in
            disturbance object.
        duration: simulated seconds.
    """

    name: str
    title: str
    meaning: str
    reference: Callable[[ArmModel], Any]
    disturbance: Callable[[ArmModel, Any], Any]
    duration: float

    def __post_init__(self) -> None:
        for f in ("name", "title", "meaning"):
            if not isinstance(getattr(self, f), str):
                raise ValidationError(f"Scenario.{f}: expected a str, got {getattr(self, f)!r}")
        for f in ("reference", "disturbance"):
            if not callable(getattr(self, f)):
                raise ValidationError(
                    f"Scenario.{f}: expected a callable, got {type(getattr(self, f)).__name__}"
                )
        object.__setattr__(self, "duration", positive("Scenario.duration", self.duration, unit="s"))

    def replace(self, **changes: Any) -> Scenario:
        """A copy with some fields changed. ``reference`` may be a trajectory (used as is, whatever
        the nominal model) or, as the field holds, a factory ``nominal -> trajectory``."""
        ref = changes.get("reference")
        if isinstance(ref, _core.Trajectory):
            changes["reference"] = lambda nominal, _ref=ref: _ref
        try:
            return dataclasses.replace(self, **changes)
        except TypeError as e:
            fields = ", ".join(f.name for f in dataclasses.fields(self))
            raise ValidationError(f"Scenario.replace: {e}; the fields are {fields}") from None

    def run(
        self,
        controller: Controller,
        nominal: ArmModel | None = None,
        plant: ArmModel | CoupledPlant | None = None,
        dt: float = 1e-3,
        duration: float | None = None,
        **kwargs: Any,
    ) -> SimResult:
        """Simulate ``controller`` on this scenario: ``plant`` (default ``nominal``, default the
        default arm) under the scenario's reference and disturbance; other keywords go to
        :func:`exo.simulate`. On an :class:`exo.CoupledPlant` (``nominal`` default its
        ``lumped`` arm) the scenario's patient acts on the human joints the device drives
        (:func:`exo.coupled.on_human_joints`).

        A built-in reference is first checked against ``nominal``'s position and velocity limits
        over the run (:func:`exo.trajectory.check_limits`, every 10 ms; the check
        :func:`exo.simulate` makes, under the scenario's name): leaving them raises
        :class:`exo.ValidationError` naming the joint, the time and the value
        (``check_reference=False`` runs it anyway)."""
        # dt, duration and plant are checked by exo.simulate; nominal only here.
        if nominal is not None and not isinstance(nominal, ArmModel):
            raise ValidationError(f"nominal: expected an exo.ArmModel or None, got {type(nominal).__name__}")
        coupled = isinstance(plant, CoupledPlant)
        if nominal is None:
            nominal = plant.lumped if isinstance(plant, CoupledPlant) else ArmModel()
        plant = plant if plant is not None else nominal
        reference = self.reference(nominal)
        run_duration = self.duration if duration is None else duration
        check = kwargs.pop("check_reference", True)
        if check and isinstance(reference, _core.Trajectory):
            check_limits(
                reference,
                nominal,
                run_duration,
                dt=REFERENCE_CHECK_DT,
                what=f"scenario {self.name!r} reference",
            )
        d = self.disturbance(nominal, reference)
        res = simulate(
            plant,
            controller,
            reference,
            duration=run_duration,
            dt=dt,
            # On a coupled plant the scenario's patient acts on the human joints.
            disturbance=on_human_joints(d) if coupled else d,
            check_reference=check and not isinstance(reference, _core.Trajectory),
            **kwargs,
        )
        res.meta["scenario"] = self.name
        return res


# ---------------------------------------------------------------------------------------------
# The four rehabilitation modes (docs/scenarios.md gives the numbers and their reasons).
# ---------------------------------------------------------------------------------------------

#: Passive range-of-motion cycle: offsets, amplitudes (SR, SP, EP, WY), rad; 0.125 Hz (period 8 s).
PASSIVE_OFFSET = (0.35, 0.80, 1.10, -0.10)
PASSIVE_AMPLITUDE = (0.25, 0.60, 0.80, 0.25)
PASSIVE_FREQUENCY = 0.125

#: Resistive flexion–extension: offsets, amplitudes (SR, SP, EP, WY), rad; 0.25 Hz (period 4 s).
RESISTIVE_OFFSET = (0.30, 0.80, 1.20, -0.10)
RESISTIVE_AMPLITUDE = (0.15, 0.50, 0.60, 0.15)
RESISTIVE_FREQUENCY = 0.25

#: Active-assisted reaching: the hand near the body (A) and the arm reaching forward (B), rad.
REACH_NEAR = (0.15, 0.30, 1.40, -0.10)
REACH_FAR = (0.30, 1.10, 0.50, 0.05)
#: Via-point times (s) and which posture: A → B, pause, B → A, pause, twice.
REACH_TIMES = (0.0, 2.5, 3.5, 6.0, 7.0, 9.5, 10.5, 13.0)
REACH_SEQUENCE = "ABBAABBA"

#: Drinking from a cup (SR, SP, EP, WY), rad: rest, cup on the table in front, cup at the mouth.
CUP_REST = (0.10, 0.10, 0.30, -0.10)
CUP_TABLE = (0.20, 0.70, 0.50, -0.20)
CUP_MOUTH = (0.35, 1.00, 2.20, 0.10)
#: Via points of the drinking task: (time s, posture).
CUP_VIA_POINTS = (
    (0.0, CUP_REST),
    (2.0, CUP_TABLE),  # reach to the cup
    (2.5, CUP_TABLE),  # grasp
    (4.5, CUP_MOUTH),  # bring it to the mouth
    (5.5, CUP_MOUTH),  # drink
    (7.5, CUP_TABLE),  # put it back
    (8.0, CUP_TABLE),  # release
    (10.0, CUP_REST),  # back to rest
)

#: Active-assisted patient: fraction β of the needed torque and reaction delay δ (s).
ASSIST_FRACTION = 0.3
ASSIST_DELAY = 0.2
#: Task-specific patient: a weaker contribution, a slower reaction.
TASK_FRACTION = 0.2
TASK_DELAY = 0.25


# ---------------------------------------------------------------------------------------------
# The same scenarios on another arm: positions as fractions of each joint's range, 0 at the
# lower limit and 1 at the upper (docs/scenarios.md, "On your arm").
# ---------------------------------------------------------------------------------------------

#: Passive cycle on another arm: from 20 % to 80 % of each range (middle 0.5, swing 0.3).
ARM_PASSIVE_SWING = 0.3
#: Resistive cycle on another arm: from 30 % to 70 % of each range.
ARM_RESISTIVE_SWING = 0.2
#: Reaching on another arm: posture A (near) and B (far) as fractions of each range.
ARM_REACH = {"A": 0.3, "B": 0.7}
#: The drinking task on another arm: rest, cup on the table, cup at the mouth, fractions of each range.
ARM_CUP = {"rest": 0.25, "table": 0.5, "mouth": 0.75}
#: The periodic experiment on another arm: q = 0.5 − a₁ cos(2π·0.2 t) − a₂ cos(2π·0.4 t) in
#: fractions of each range (the shape of :func:`exo.trajectory.periodic`).
ARM_PERIODIC_TONES = ((0.2, 0.22), (0.4, 0.06))
#: Share of each joint's velocity limit a scenario may use on another arm: a joint whose limit
#: is lower than its pattern needs moves through a smaller part of its range about its middle
#: (:data:`exo.trajectory.SPEED_SHARE`, the one value).
ARM_SPEED_SHARE = SPEED_SHARE


def is_default_arm(nominal: ArmModel) -> bool:
    """Whether ``nominal`` is the default arm's kind — its joints SR, SP, EP, WY with the default
    ranges (any height and mass): the scenarios use their own numbers there, and fractions of the
    joint ranges on any other arm (also a 4-joint arm of those names with other ranges)."""
    if tuple(nominal.joint_names) != tuple(_core.ARM_JOINT_NAMES):
        return False
    p, default = nominal.params(), _default_params()
    return all(np.allclose(p[k], default[k], rtol=0.0, atol=1e-9) for k in ("lower", "upper"))


@functools.cache
def _default_params() -> dict[str, Any]:
    return ArmModel().params()


def _range_map(nominal: ArmModel, peak_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """(middle, half width used) per joint, rad, with the joint's speed kept within
    :data:`ARM_SPEED_SHARE` of its velocity limit (:func:`exo.trajectory.range_middle`)."""
    return range_middle(nominal, peak_rate, ARM_SPEED_SHARE)


def _arm_multisine(nominal: ArmModel, tones: tuple[tuple[float, float], ...]) -> Any:
    """q_d,i = middle_i − Σ_k 2 a_k half_i cos(2π f_k t) for tones (f_k Hz, a_k fraction of the range)."""
    middle, half = _range_map(nominal, sum(2 * math.pi * f * a for f, a in tones))
    return tones_about(middle, half, tuple((f, 2 * a) for f, a in tones))


def _arm_via_points(nominal: ArmModel, times: tuple[float, ...], fractions: list[float]) -> Any:
    """A via-point spline through the same fraction of every joint's range at each time."""
    unit = via_points(times, [[u] for u in fractions])
    grid = np.linspace(times[0], times[-1], 4001)
    # Sampled every ≤ 4 ms of a ≥ 0.5 s segment the peak is found to well within 0.1 %.
    peak = 1.001 * max(abs(float(unit.sample(float(t))[1][0])) for t in grid)
    middle, half = _range_map(nominal, peak)
    u = np.asarray(fractions)[:, None]
    return via_points(times, middle[None, :] + 2 * (u - 0.5) * half[None, :])


def _cosine_cycle(offset: tuple[float, ...], amplitude: tuple[float, ...], frequency: float) -> Any:
    """q_d,i = o_i − a_i cos(2π f t): starts at its lowest point at rest."""
    return multisine(offset, amplitude, [frequency] * 4, [-math.pi / 2] * 4)


def _periodic_reference(nominal: ArmModel) -> Any:
    return periodic() if is_default_arm(nominal) else _arm_multisine(nominal, ARM_PERIODIC_TONES)


def _passive_reference(nominal: ArmModel) -> Any:
    if is_default_arm(nominal):
        return _cosine_cycle(PASSIVE_OFFSET, PASSIVE_AMPLITUDE, PASSIVE_FREQUENCY)
    return _arm_multisine(nominal, ((PASSIVE_FREQUENCY, ARM_PASSIVE_SWING),))


def _resistive_reference(nominal: ArmModel) -> Any:
    if is_default_arm(nominal):
        return _cosine_cycle(RESISTIVE_OFFSET, RESISTIVE_AMPLITUDE, RESISTIVE_FREQUENCY)
    return _arm_multisine(nominal, ((RESISTIVE_FREQUENCY, ARM_RESISTIVE_SWING),))


def _reach_reference(nominal: ArmModel) -> Any:
    if is_default_arm(nominal):
        postures = {"A": REACH_NEAR, "B": REACH_FAR}
        return via_points(REACH_TIMES, [postures[c] for c in REACH_SEQUENCE])
    return _arm_via_points(nominal, REACH_TIMES, [ARM_REACH[c] for c in REACH_SEQUENCE])


#: The postures of CUP_VIA_POINTS by name, for the drinking task on another arm.
_CUP_NAMES = {CUP_REST: "rest", CUP_TABLE: "table", CUP_MOUTH: "mouth"}


def _cup_reference(nominal: ArmModel) -> Any:
    times = tuple(t for t, _ in CUP_VIA_POINTS)
    if is_default_arm(nominal):
        return via_points(times, [p for _, p in CUP_VIA_POINTS])
    return _arm_via_points(nominal, times, [ARM_CUP[_CUP_NAMES[p]] for _, p in CUP_VIA_POINTS])


def _passive(nominal: ArmModel) -> Any:
    """The relaxed patient's passive joints: the default ones, or scaled to another arm."""
    return dist.passive() if is_default_arm(nominal) else dist.passive_for_arm(nominal)


def _external(nominal: ArmModel) -> Any:
    """The paper's −F_ext (eq. (74)), or scaled to another arm."""
    return dist.paper_external() if is_default_arm(nominal) else dist.external_for_arm(nominal)


def _periodic_disturbance(nominal: ArmModel, reference: Any) -> Any:
    """The paper's τ_h − F_ext (eqs. (73)–(74)); on another arm its F_ext alone, scaled."""
    return "paper" if is_default_arm(nominal) else _external(nominal)


def _passive_disturbance(nominal: ArmModel, reference: Any) -> Any:
    if is_default_arm(nominal):
        return dist.sum(dist.passive(), dist.paper())
    return dist.sum(_passive(nominal), _external(nominal))


def _patient_helps(fraction: float, delay: float) -> Callable[[ArmModel, Any], Any]:
    """A patient who supplies ``fraction`` of the needed torque ``delay`` s late, with passive
    joint properties and the paper's F_ext (eq. 74): the active-assisted and task-specific modes."""

    def disturbance(nominal: ArmModel, reference: Any) -> Any:
        return dist.sum(
            dist.active_assisted(nominal, reference, fraction, delay), _passive(nominal), _external(nominal)
        )

    return disturbance


def _resistive_disturbance(nominal: ArmModel, reference: Any) -> Any:
    resist = dist.resistive() if is_default_arm(nominal) else dist.resistive_for_arm(nominal)
    return dist.sum(resist, _external(nominal))


SCENARIOS: dict[str, Scenario] = {
    "periodic": Scenario(
        name="periodic",
        title="Periodic experiment (paper Fig. 7, Table 2)",
        meaning="A slow, repeated raise-and-lower of the whole arm with the paper's interaction torque "
        "τ_h (eq. 73) and external disturbance F_ext (eq. 74): the experiment of the paper's Table 2.",
        reference=_periodic_reference,
        disturbance=_periodic_disturbance,
        duration=20.0,
    ),
    "passive": Scenario(
        name="passive",
        title="Passive range of motion (relaxed patient)",
        meaning="The device moves a relaxed arm slowly through its range (shoulder and elbow flexion, "
        "abduction, wrist deviation; period 8 s), as in early post-stroke mobilisation. The patient adds "
        "passive joint stiffness and damping about a rest posture plus the paper's τ_h and F_ext (eqs. 73–74).",
        reference=_passive_reference,
        disturbance=_passive_disturbance,
        duration=16.0,
    ),
    "active_assisted": Scenario(
        name="active_assisted",
        title="Active-assisted reaching (patient supplies 30 %, 0.2 s late)",
        meaning="Reach forward and back twice (minimum-jerk-like via-point spline). The patient supplies "
        "30 % of the torque the motion needs, 0.2 s late; the device supplies the rest and corrects the "
        "delay. Passive joint properties and the paper's F_ext (eq. 74) act too.",
        reference=_reach_reference,
        disturbance=_patient_helps(ASSIST_FRACTION, ASSIST_DELAY),
        duration=14.0,
    ),
    "resistive": Scenario(
        name="resistive",
        title="Resistive flexion–extension (patient opposes the motion)",
        meaning="Strength training: the device must hold a shoulder/elbow flexion–extension cycle "
        "(period 4 s) while the patient pushes against the motion (viscous and constant resistance), "
        "with the paper's F_ext (eq. 74).",
        reference=_resistive_reference,
        disturbance=_resistive_disturbance,
        duration=12.0,
    ),
    "task_specific": Scenario(
        name="task_specific",
        title="Task-specific training: drinking from a cup",
        meaning="An activity of daily living built from via points: reach to a cup on the table, grasp, "
        "bring it to the mouth, drink, put it back, return to rest (10 s). The patient supplies 20 % of "
        "the needed torque, 0.25 s late; passive joint properties and the paper's F_ext act too.",
        reference=_cup_reference,
        disturbance=_patient_helps(TASK_FRACTION, TASK_DELAY),
        duration=11.0,
    ),
}


def _batch_run(sc: Scenario) -> Callable[[ArmModel], tuple[Any, Any, float]]:
    def run(nominal: ArmModel) -> tuple[Any, Any, float]:
        reference = sc.reference(nominal)
        return reference, sc.disturbance(nominal, reference), sc.duration

    return run


#: Length of the ``"within_limits"`` run of :data:`SCENARIO_RUNS` (the multisine inside the
#: joint ranges of :func:`exo.trajectory.within_limits`, no disturbance: any arm), s.
WITHIN_LIMITS_DURATION = 10.0


def _within_limits_run(arm: ArmModel) -> tuple[Any, Any, float]:
    return within_limits(arm), "none", WITHIN_LIMITS_DURATION


#: The named runs a batch config's ``scenario`` key (and :func:`exo.tune`'s ``scenarios``,
#: :func:`exo.assess`'s confirmation runs) can take: name → ``f(nominal)`` returning the run's
#: (reference, disturbance, duration s): every scenario of :data:`SCENARIOS`, then
#: ``"within_limits"``. :func:`exo.batch.register_scenario` adds one of your own.
SCENARIO_RUNS: dict[str, Callable[[ArmModel], tuple[Any, Any, float]]] = {
    **{name: _batch_run(sc) for name, sc in SCENARIOS.items()},
    "within_limits": _within_limits_run,
}


def get(name: str) -> Scenario:
    """The scenario called ``name``; an unknown name raises :class:`exo.ValidationError` listing them."""
    try:
        return SCENARIOS[name]
    except KeyError:
        raise ValidationError(
            f"scenario: unknown name {name!r}; expected one of {', '.join(SCENARIOS)}"
        ) from None


# --- Rehabilitation-mode scenarios (issue 33, docs/modes.md) ------------------------------------

#: The transparency assessment's voluntary reach on the default arm: from, to (rad), start (s),
#: duration (s) of a minimum-jerk intention.
TRANSPARENCY_REACH: tuple[tuple[float, ...], tuple[float, ...], float, float] = (
    (0.2, 0.3, 0.6, -0.1),
    (0.9, 1.2, 1.4, 0.15),
    0.3,
    1.2,
)
#: The period of :func:`exo.trajectory.periodic`, s: one repetition of the assist-as-needed session.
PERIODIC_PERIOD = 5.0
#: The assist-as-needed session's mode on the default arm (docs/modes.md): σ_a, w rad, b N·m.
AAN_SESSION_MODE = modes.AssistAsNeeded(forgetting=0.3, tunnel=0.05, bound=(30.0, 30.0, 15.0, 5.0))


class _Unpowered:
    """The device switched off (τ = 0)."""

    name = "unpowered"

    def reset(self) -> None:
        pass

    def step(self, t: float, q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any, dt: float) -> Any:
        return np.zeros(len(q))


class _GravityOnly:
    """The device's own gravity compensated, nothing else."""

    name = "gravity_only"

    def __init__(self, device: ArmModel) -> None:
        self.device = device

    def reset(self) -> None:
        pass

    def step(self, t: float, q: Any, qd: Any, q_ref: Any, qd_ref: Any, qdd_ref: Any, dt: float) -> Any:
        return self.device.gravity(q)


@dataclass(frozen=True)
class TransparencyAssessment:
    """RMS and peak interaction torque τ_cuff per joint (N·m) of a voluntary reach with the
    device unpowered, compensating its gravity only, and in :class:`exo.Transparent`
    (:func:`exo.rehab_metrics.interaction_torque`); ``ratio`` = unpowered / transparent RMS; the
    patient-effort estimate's RMS error and the patient's RMS torque τ_h in Transparent."""

    joint_names: list[str]
    unpowered: np.ndarray
    gravity_only: np.ndarray
    transparent: np.ndarray
    transparent_peak: np.ndarray
    effort_rms_error: np.ndarray
    patient_rms: np.ndarray

    @property
    def ratio(self) -> np.ndarray:
        return self.unpowered / self.transparent


def transparency_assessment(
    arm: ArmModel | CoupledPlant | None = None,
    *,
    device: ArmModel | None = None,
    inertia_compensation: float = 0.0,
    duration: float = 3.0,
    dt: float = 1e-3,
) -> TransparencyAssessment:
    """The baseline of every assessment: a voluntary patient (:func:`exo.modes.voluntary_patient`,
    full capacity) reaches along :data:`TRANSPARENCY_REACH` on ``arm`` (default: the default arm)
    for ``duration`` s, with the device unpowered, with gravity compensation only, and in
    Transparent (``inertia_compensation`` c_I); also the RMS error of the patient-effort
    estimate against the true τ_h in Transparent and the RMS of τ_h itself (N·m per joint).

    ``arm`` may be an :class:`exo.CoupledPlant`: the patient is then
    :func:`exo.coupled.voluntary_patient` on the human joints (the reach mapped by
    :func:`exo.coupled.human_posture`, the three joints the device lacks held at 0), the
    interaction torque is what the cuffs put on the device's joints (``disturbance_true``), and
    τ_h the patient's torque on the human joint each device joint drives."""
    if isinstance(arm, CoupledPlant):
        return _coupled_transparency(arm, device, inertia_compensation, duration, dt)
    arm = ArmModel() if arm is None else arm
    dev = modes.device_of(arm, device)
    q_from, q_to, t0, length = TRANSPARENCY_REACH
    reach = min_jerk(q_from, q_to, t0=t0, duration=length)
    patient = modes.voluntary_patient(arm, reach, device=dev)
    runs = _transparency_runs(arm, arm, dev, inertia_compensation, reach, patient, duration, dt, "")
    cuff = {k: rehab_metrics.interaction_torque(r, arm, dev) for k, r in runs.items()}
    return _assessment(arm, cuff, runs["transparent"], np.asarray(runs["transparent"].disturbance_true))


def _assessment(
    arm: ArmModel, cuff: dict[str, np.ndarray], transparent: Any, tau_h: np.ndarray
) -> TransparencyAssessment:
    """The :class:`TransparencyAssessment` of the interaction torques ``cuff`` of the three runs
    (steps, n) and the patient's true torque ``tau_h`` (steps, n) in the ``transparent`` run."""
    cuff_rms = {k: rms(c) for k, c in cuff.items()}
    return TransparencyAssessment(
        joint_names=list(arm.joint_names),
        unpowered=cuff_rms["unpowered"],
        gravity_only=cuff_rms["gravity_only"],
        transparent=cuff_rms["transparent"],
        transparent_peak=np.max(np.abs(cuff["transparent"]), axis=0),
        effort_rms_error=rms(np.asarray(transparent.effort) - tau_h),
        patient_rms=rms(tau_h),
    )


def _transparency_runs(
    plant: Any,
    arm: ArmModel,
    dev: ArmModel,
    inertia_compensation: float,
    reach: Any,
    patient: Any,
    duration: float,
    dt: float,
    where: str,
) -> dict[str, Any]:
    """The three runs of :func:`transparency_assessment` on ``plant`` (an arm or a coupled
    plant; ``arm`` the controllers' model): unpowered, gravity only, Transparent."""
    runs = {}
    for name, ctrl in (
        ("unpowered", _Unpowered()),
        ("gravity_only", _GravityOnly(dev)),
        ("transparent", RbfnnDobController(arm, mode=modes.Transparent(inertia_compensation), device=dev)),
    ):
        res = simulate(
            plant, ctrl, reach, duration=duration, dt=dt, disturbance=patient, qd0=np.zeros(arm.n_joints)
        )
        if not res.ok:
            raise ValidationError(
                f"transparency_assessment: the {name} run{where} did not complete: {res.summary()}"
            )
        runs[name] = res
    return runs


def _coupled_transparency(
    plant: CoupledPlant, device: ArmModel | None, inertia_compensation: float, duration: float, dt: float
) -> TransparencyAssessment:
    """:func:`transparency_assessment` on a coupled plant."""
    arm = plant.lumped
    dev = modes.device_of(arm, device)
    q_from, q_to, t0, length = TRANSPARENCY_REACH
    reach = min_jerk(q_from, q_to, t0=t0, duration=length)
    intention = min_jerk(coupled.human_posture(q_from), coupled.human_posture(q_to), t0=t0, duration=length)
    patient = coupled.voluntary_patient(plant, intention)
    runs = _transparency_runs(
        plant, arm, dev, inertia_compensation, reach, patient, duration, dt, " on the coupled plant"
    )
    cuff = {k: np.asarray(r.disturbance_true) for k, r in runs.items()}
    t = runs["transparent"]
    return _assessment(arm, cuff, t, np.asarray(t.patient_torque)[:, list(coupled.HUMAN_OF_DEVICE)])


@dataclass(frozen=True)
class AanSession:
    """Per repetition of an assist-as-needed session: the patient's ``capacity``, the device's
    and the patient's absolute mechanical work (J) and the device's ``share``, the fraction of
    steps inside the tunnel, the largest |e_j| (rad), and the range of motion (reps, n) rad."""

    capacity: np.ndarray
    device_work: np.ndarray
    patient_work: np.ndarray
    share: np.ndarray
    time_in_tunnel: np.ndarray
    max_error: np.ndarray
    range_of_motion: np.ndarray
    result: SimResult


def aan_session(
    arm: ArmModel | None = None,
    *,
    start: float = 0.2,
    end: float = 0.8,
    repetitions: int = 7,
    mode: modes.AssistAsNeeded = AAN_SESSION_MODE,
    device: ArmModel | None = None,
    dt: float = 1e-3,
) -> AanSession:
    """A session of ``repetitions`` cycles of the periodic reference (5 s each) with a
    voluntary patient (no reaction delay: the periodic path is anticipated) whose capacity goes
    linearly from ``start`` to ``end`` (:class:`exo.CapacitySchedule`: recovery when it rises,
    fatigue when it falls), the device in :class:`exo.AssistAsNeeded` (default
    :data:`AAN_SESSION_MODE`). On the default arm the device's share falls from 0.78 to 0.04 as
    the capacity rises 0.2 → 0.8 (docs/modes.md)."""
    arm = ArmModel() if arm is None else arm
    if not isinstance(mode, modes.AssistAsNeeded):
        raise ValidationError(f"mode: expected an exo.AssistAsNeeded, got {mode!r}")
    dev = modes.device_of(arm, device)
    period = PERIODIC_PERIOD
    traj = periodic()
    schedule = modes.CapacitySchedule(start, end, repetitions, period)
    patient = modes.voluntary_patient(arm, traj, device=dev, reaction=0.0, capacity=schedule)
    ctrl = RbfnnDobController(arm, mode=mode, device=dev)
    res = simulate(
        arm, ctrl, traj, duration=period * repetitions, dt=dt, disturbance=patient, qd0=np.zeros(arm.n_joints)
    )
    if not res.ok:
        raise ValidationError(f"aan_session: the run did not complete: {res.summary()}")
    work = rehab_metrics.work_per_repetition(res, dev, period, repetitions)
    rep = schedule.repetition(np.asarray(res.t))
    err = np.abs(np.asarray(res.q) - np.asarray(res.q_ref)).max(axis=1)
    tunnel = np.asarray(mode.tunnel, dtype=float)
    inside = np.all(np.abs(np.asarray(res.q) - np.asarray(res.q_ref)) <= tunnel, axis=1)
    return AanSession(
        capacity=np.array([schedule.at(k * period) for k in range(repetitions)], dtype=float),
        device_work=work["device"],
        patient_work=work["patient"],
        share=work["share"],
        time_in_tunnel=np.bincount(rep, inside.astype(float), minlength=repetitions)
        / np.bincount(rep, minlength=repetitions),
        max_error=np.array([err[rep == k].max() for k in range(repetitions)]),
        range_of_motion=rehab_metrics.range_of_motion(res, period),
        result=res,
    )


#: The start-up the effort estimate's "settled" error leaves out, s: the first second, while
#: the observer's Q̂ (time constant M_k/K ≈ 0.1 s at the shoulder with the paper's K) and the
#: network's weights are still moving from zero.
EFFORT_SETTLE_TIME = 1.0


@dataclass(frozen=True)
class EffortEstimate:
    """The patient-effort estimate (``effort``, docs/modes.md "The patient's effort") against
    the true external torque on each scenario of :data:`SCENARIOS`, in Tracking: per scenario
    name the RMS error over the whole run and after :data:`EFFORT_SETTLE_TIME`, and the RMS of
    the true torque over the same spans, N·m per joint. The true torque is the plant's
    ``disturbance_true``, the patient's τ_h together with the scenario's F_ext (eq. 74): both act
    on the joints, and the estimate cannot tell them apart."""

    joint_names: list[str]
    gains: str
    dt: float
    rms_error: dict[str, np.ndarray]
    true_rms: dict[str, np.ndarray]
    settled_error: dict[str, np.ndarray]
    settled_true_rms: dict[str, np.ndarray]

    @property
    def ratio(self) -> dict[str, np.ndarray]:
        """RMS error / RMS true torque per scenario and joint, the whole run."""
        return {k: self.rms_error[k] / self.true_rms[k] for k in self.rms_error}

    @property
    def settled_ratio(self) -> dict[str, np.ndarray]:
        """The same after :data:`EFFORT_SETTLE_TIME`."""
        return {k: self.settled_error[k] / self.settled_true_rms[k] for k in self.settled_error}


def effort_estimate(
    arm: ArmModel | None = None,
    *,
    device: ArmModel | None = None,
    gains: str = "tuned",
    dt: float = 1e-3,
) -> EffortEstimate:
    """Runs every scenario of :data:`SCENARIOS` on ``arm`` (default: the default arm, whose
    device-alone model is the default ``device``) with :class:`exo.RbfnnDobController` in
    :class:`exo.Tracking` (``gains``: a preset name, ``"tuned"`` by default: the paper's gains
    are past the discrete-time stability limit at 1 ms on this arm's EP and WY, the arm
    chatters and the estimate, which differentiates the measured velocity, is then useless —
    run them at ``dt = 5e-4``) and measures the estimate against the true torque
    (:class:`EffortEstimate`). A run that does not complete raises :class:`exo.ValidationError`."""
    arm = ArmModel() if arm is None else arm
    dev = modes.device_of(arm, device)
    e = EffortEstimate(list(arm.joint_names), gains, dt, {}, {}, {}, {})
    for name, sc in SCENARIOS.items():
        reference = sc.reference(arm)
        ctrl = RbfnnDobController(arm, gains=gains, mode=modes.Tracking(), device=dev)
        res = simulate(
            arm, ctrl, reference, duration=sc.duration, dt=dt, disturbance=sc.disturbance(arm, reference)
        )
        if not res.ok:
            raise ValidationError(f"effort_estimate: the {name!r} run did not complete: {res.summary()}")
        true = np.asarray(res.disturbance_true)
        err = np.asarray(res.effort) - true
        late = np.asarray(res.t) >= EFFORT_SETTLE_TIME
        e.rms_error[name], e.true_rms[name] = rms(err), rms(true)
        e.settled_error[name], e.settled_true_rms[name] = rms(err[late]), rms(true[late])
    return e
