"""Would this controller run on my device? :func:`assess` answers for an arm (a lab's description
file), its hardware and a control rate, with a verdict that the simulation it summarises
confirms (docs/own-arm.md).

For each controller assessed, gains are fitted to the arm through the hardware
(``for_arm(arm, dt, hardware)``), or the controller given is used as it is; then:

* **margins** — each joint's discrete-time stability margin through the hardware
  (:func:`exo.check_stability`: delays, velocity estimator, current loop, friction) and the torque
  ripple the encoder causes;
* **the arm** — gravity torque over the joint ranges against each effort limit, the reference's
  peak speed against each velocity limit (headroom), the worst conditioning of the mass matrix
  over the ranges (near-singular postures named);
* **confirmation runs** — the controller on the nominal arm, on plants 20 % lighter and heavier,
  through the hardware with three noise seeds (when it has noise: through deterministic hardware
  a seed repeats the nominal run), and on the scenarios sized to the arm
  (:data:`exo.batch.SCENARIO_RUNS`); each checked for divergence, leaving a joint range, speeds
  past the velocity limits, saturated torque and tracking error.

The verdict is ``"runs"``, ``"marginal"`` or ``"fails"``, with the reasons in words:

* ``fails`` — a confirmation run diverged, stopped on a controller error, left a joint range or
  drove a joint past :data:`OVERSPEED` × its velocity limit; or a margin through the hardware is
  below 1 (the loop model says it oscillates);
* ``marginal`` — every run completed inside the ranges, but a margin is below 1 /
  :data:`exo.stability.FIT_SAFETY` = 2, a joint's torque sat at its effort limit in more than
  :data:`SATURATION_SHARE` of a run, a run's RMS tracking error passed ``rms_target``, gravity
  needs more than :data:`GRAVITY_SHARE` of an effort limit, the torque ripple passes
  :data:`RIPPLE_SHARE` of an effort limit, a near-singular posture lies inside the ranges, a speed
  passed its velocity limit, or a scenario could not be sized to the arm;
* ``runs`` — none of these. **A verdict of ``runs`` is a promise**: every confirmation run it lists
  completed inside the joint ranges and effort limits (torques are saturated at the effort limits
  by the controller and the actuator, and saturated in at most :data:`SATURATION_SHARE` of a run).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from . import batch, trajectory
from ._validate import positive
from .controllers import CONTROLLER_ALIASES, Controller, fitted_controller
from .errors import ValidationError
from .hardware import Hardware, as_hardware
from .model import ArmModel
from .simulation import simulate_many
from .stability import FIT_SAFETY, check_stability

__all__ = [
    "Assessment",
    "ControllerAssessment",
    "ConfirmationRun",
    "VERDICTS",
    "VERDICT_EXIT_CODES",
    "assess",
]

#: The verdicts, best first.
VERDICTS: tuple[str, ...] = ("runs", "marginal", "fails")
#: The exit status of ``exo check`` for each verdict (2 is a refused argument, as for every
#: ``exo`` command).
VERDICT_EXIT_CODES: dict[str, int] = {"runs": 0, "marginal": 5, "fails": 6}
#: The controllers :func:`assess` takes by default: the paper's (whose verdict it gives) and the
#: strongest baseline exo can fit, the PID of ``PidController.for_arm``.
DEFAULT_CONTROLLERS: tuple[str, ...] = ("rbfnn_dob", "pid")
#: ``controller="all"``: every controller with gains fitted to the arm.
ALL_CONTROLLERS: tuple[str, ...] = ("rbfnn_dob", "pid", "computed_torque")
#: Largest share of a run's steps a joint may spend at its effort limit (|τ| ≥ 99 % of it)
#: before the verdict is ``marginal``: a drive saturated for longer leaves the linear loop.
SATURATION_SHARE: float = 0.01
#: Share of an effort limit that gravity may need somewhere in the joint ranges before the
#: verdict is ``marginal`` (the rest is the controller's headroom for motion and disturbance).
GRAVITY_SHARE: float = 0.8
#: Share of an effort limit the encoder's torque ripple may reach before the verdict is
#: ``marginal``.
RIPPLE_SHARE: float = 0.1
#: A confirmation run whose peak speed exceeds this multiple of a joint's velocity limit fails
#: (a drive would trip on over-speed); above 1× it is ``marginal``.
OVERSPEED: float = 1.2
#: The default RMS tracking error past which a run makes the verdict ``marginal``, rad (≈ 2.9°).
RMS_TARGET: float = 0.05
#: A posture is near-singular where the smallest eigenvalue of M(q) falls below this share of
#: its median over the joint ranges (the mass matrix loses a direction: gimbal lock).
SINGULAR_SHARE: float = 1e-3
#: Postures sampled (uniform in the joint ranges, seed 0) for gravity and conditioning.
POSTURES: int = 1024
#: Duration of the nominal, mass and seed runs, s (the reference of
#: :func:`exo.trajectory.within_limits`).
RUN_DURATION: float = 10.0
#: Plant mass scales of the confirmation runs besides the nominal one.
MASS_SCALES: tuple[float, ...] = (0.8, 1.2)


@dataclass(frozen=True)
class ConfirmationRun:
    """One confirmation run: its ``name``, ``status`` (:attr:`exo.SimResult.status`, or
    ``"not_run"``), whether it ``passed`` (completed inside the ranges, no over-speed), per joint
    ``rms`` tracking error (rad), ``peak_speed_share`` (peak |q̇| / velocity limit) and
    ``saturated_share`` (share of steps at the effort limit), and the ``problems`` found, in
    words (empty when nothing needs saying)."""

    name: str
    status: str
    passed: bool
    rms: dict[str, float | None]
    peak_speed_share: dict[str, float]
    saturated_share: dict[str, float]
    problems: list[str] = field(default_factory=list)
    severity: str = "runs"


@dataclass(frozen=True)
class ControllerAssessment:
    """One controller on the arm: its ``name``, ``gains``, per joint ``margins`` through the
    hardware (and ``ideal_margins`` without it), ``torque_ripple`` (N·m RMS, None without
    hardware), the confirmation ``runs``, the ``verdict`` and its ``reasons``."""

    name: str
    gains: dict[str, Any]
    margins: dict[str, float]
    ideal_margins: dict[str, float]
    coupled_margin: float
    torque_ripple: dict[str, float | None]
    runs: list[ConfirmationRun]
    verdict: str
    reasons: list[str]

    def nominal_rms(self) -> dict[str, float | None]:
        """The nominal run's RMS tracking error per joint, rad."""
        return self.runs[0].rms if self.runs else {}


@dataclass(frozen=True)
class Assessment:
    """The result of :func:`assess`.

    Attributes:
        joints: the arm's joint names, in chain order.
        dt: the control period, s.
        hardware: the hardware's parameters (None: ideal).
        gravity_share: per joint, the largest |gravity torque| over the ranges / effort limit.
        speed_share: per joint, the nominal reference's peak |q̇_d| / velocity limit.
        min_eigenvalue: the smallest eigenvalue of M(q) over the sampled postures, kg·m².
        max_condition: the largest condition number of M(q) there.
        singular_postures: near-singular postures found (at most five, rad).
        controllers: per controller name, its :class:`ControllerAssessment`.
        verdict: the verdict of the first controller (the one asked about; the others are
            comparisons) — ``"runs"``, ``"marginal"`` or ``"fails"``.
        reasons: its reasons, in words, and the arm's.
    """

    joints: list[str]
    dt: float
    hardware: dict[str, Any] | None
    gravity_share: dict[str, float]
    speed_share: dict[str, float]
    min_eigenvalue: float
    max_condition: float
    singular_postures: list[list[float]]
    controllers: dict[str, ControllerAssessment]
    verdict: str
    reasons: list[str]
    arm_reasons: list[str] = field(default_factory=list)

    @property
    def exit_code(self) -> int:
        """The exit status of ``exo check`` for :attr:`verdict` (:data:`VERDICT_EXIT_CODES`)."""
        return VERDICT_EXIT_CODES[self.verdict]

    def to_dict(self) -> dict[str, Any]:
        """Plain data (report.json)."""
        return _plain(asdict(self))

    def summary(self) -> str:
        """A few lines: the verdict per controller and why."""
        lines = []
        for name, c in self.controllers.items():
            lines.append(f"{name}: {c.verdict}" + (f" — {'; '.join(c.reasons)}" if c.reasons else ""))
        for r in self.arm_reasons:
            lines.append(f"arm: {r}")
        return "\n".join(lines)

    def write(self, out: Any) -> list[Path]:
        """Writes ``report.md``, ``report.json`` and ``assessment.png`` / ``.svg`` under the
        directory ``out``; returns the paths."""
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        md = out / "report.md"
        md.write_text(_markdown(self), encoding="utf-8")
        js = out / "report.json"
        js.write_text(json.dumps(self.to_dict(), indent=2, allow_nan=False), encoding="utf-8")
        figs = _figure(self, out / "assessment")
        return [md, js, *figs]


def _plain(x: Any) -> Any:
    """JSON-safe: non-finite floats become None."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, (float, np.floating)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    return x


def _hardware_dict(hw: Hardware) -> dict[str, Any]:
    """The hardware's parameters as plain data (the dict form :func:`exo.hardware.as_hardware` reads)."""
    est = None if hw.estimator is None else {"name": hw.estimator.name, "param": hw.estimator.param}
    brake = None if hw.brake is None else asdict(hw.brake)
    return {"sensor": asdict(hw.sensor), "estimator": est, "actuator": asdict(hw.actuator), "brake": brake}


def _worst(verdicts: Sequence[str]) -> str:
    return max(verdicts, key=VERDICTS.index, default="runs")


def _arm_survey(arm: ArmModel) -> tuple[np.ndarray, float, float, list[list[float]]]:
    """(largest |G| per joint, smallest eigenvalue of M, largest condition number, near-singular
    postures) over :data:`POSTURES` postures uniform in the ranges."""
    lower, upper = (np.asarray(x, dtype=float) for x in arm.position_limits)
    q = np.random.default_rng(0).uniform(lower, upper, size=(POSTURES, arm.n_joints))
    gravity = np.max(np.abs([arm.gravity(x) for x in q]), axis=0)
    eig = np.array([np.linalg.eigvalsh(arm.mass_matrix(x)) for x in q])
    low, high = eig[:, 0], eig[:, -1]
    cond = high / np.maximum(low, 1e-300)
    singular = np.flatnonzero(low < SINGULAR_SHARE * np.median(low))
    order = singular[np.argsort(low[singular])][:5]
    return gravity, float(low.min()), float(cond.max()), [np.round(q[k], 4).tolist() for k in order]


def _speed_share(reference: Any, arm: ArmModel, duration: float) -> np.ndarray:
    """Peak |q̇_d| over ``duration`` (every 5 ms) / velocity limit, per joint."""
    t = np.arange(0.0, duration + 1e-12, 5e-3)
    qd = np.array([reference.sample(float(x))[1] for x in t])
    return np.max(np.abs(qd), axis=0) / np.asarray(arm.params()["velocity"], dtype=float)


def _check_run(name: str, res: Any, arm: ArmModel, rms_target: float, joints: list[str]) -> ConfirmationRun:
    """Reads one run: what went wrong, and how badly."""
    p = arm.params()
    velocity, effort = np.asarray(p["velocity"], float), np.asarray(p["effort"], float)
    problems: list[str] = []
    severity = "runs"
    status = str(res.status)
    if status != "ok":
        when = f" at t = {res.diverged_at:.3g} s" if getattr(res, "diverged_at", None) is not None else ""
        problems.append(f"{name}: the run {status.replace('_', ' ')}{when}")
        severity = "fails"
    if res.left_range:
        for v in res.limit_violations.values():
            problems.append(f"{name}: {v}")
        severity = "fails"
    n = len(res.t)
    qd = np.asarray(res.qd)[:n]
    tau = np.asarray(res.tau)[:n]
    peak = np.max(np.abs(qd), axis=0) / velocity if n else np.zeros(len(joints))
    saturated = np.mean(np.abs(tau) >= 0.99 * effort, axis=0) if n else np.zeros(len(joints))
    rms = res.rms_error()
    for j, name_j in enumerate(joints):
        if peak[j] > OVERSPEED:
            problems.append(
                f"{name}: {name_j} reached {peak[j] * velocity[j]:.3g} rad/s, {peak[j]:.2f}× its velocity limit"
            )
            severity = "fails"
        elif peak[j] > 1.0:
            problems.append(f"{name}: {name_j} passed its velocity limit ({peak[j]:.2f}×)")
            severity = _worst([severity, "marginal"])
        if saturated[j] > SATURATION_SHARE:
            problems.append(
                f"{name}: {name_j}'s torque sat at its effort limit {saturated[j]:.0%} of the run"
            )
            severity = _worst([severity, "marginal"])
        if math.isfinite(rms[j]) and rms[j] > rms_target:
            problems.append(f"{name}: {name_j} tracked to {rms[j]:.3g} rad RMS (target {rms_target:g})")
            severity = _worst([severity, "marginal"])
    return ConfirmationRun(
        name=name,
        status=status,
        passed=severity != "fails",
        rms={j: (float(r) if math.isfinite(r) else None) for j, r in zip(joints, rms)},
        peak_speed_share={j: float(x) for j, x in zip(joints, peak)},
        saturated_share={j: float(x) for j, x in zip(joints, saturated)},
        problems=problems,
        severity=severity,
    )


def _controllers(controller: Any) -> list[Any]:
    if controller is None:
        return list(DEFAULT_CONTROLLERS)
    if isinstance(controller, str):
        if controller == "all":
            return list(ALL_CONTROLLERS)
        key = CONTROLLER_ALIASES.get(controller, controller)
        names = [n for n in ALL_CONTROLLERS if n == key or CONTROLLER_ALIASES.get(n) == key]
        if key == "pid_tuned":
            names = ["pid"]
        if not names:
            raise ValidationError(
                f"controller: expected one of {', '.join(ALL_CONTROLLERS)}, 'all', None or an exo "
                f"controller, got {controller!r}"
            )
        return names
    if isinstance(controller, Controller):
        return [controller]
    if isinstance(controller, (list, tuple)) and controller:
        return [c for x in controller for c in _controllers(x)]
    raise ValidationError(
        f"controller: expected a name, 'all', None, an exo controller or a list of them, got "
        f"{type(controller).__name__}"
    )


@dataclass(frozen=True)
class _Plan:
    """What every controller of one :func:`assess` is checked on."""

    arm: ArmModel
    hw: Hardware | None
    dt: float
    seeds: int
    reference: Any
    rms_target: float
    #: Whether ``reference`` is the default :func:`exo.trajectory.within_limits` (the
    #: ``within_limits`` scenario then is the nominal run).
    default_reference: bool


def _runs_for(ctrl: Any, plan: _Plan) -> list[ConfirmationRun]:
    """Every confirmation run of ``ctrl``, in the order of the report; the simulations go in one
    :func:`exo.simulation.simulate_many` (both cores, no GIL)."""
    arm, hw, dt, reference = plan.arm, plan.hw, plan.dt, plan.reference
    joints = list(arm.joint_names)
    # In order: (name, simulate's arguments) for a run, (name, ConfirmationRun) for one that is
    # not simulated, (name, None) for the within_limits scenario that is the nominal run.
    planned: list[tuple[str, Any]] = []

    def one(name: str, plant: ArmModel, ref: Any, duration: float, disturbance: Any, seed: int) -> None:
        planned.append(
            (
                name,
                {
                    "plant": plant,
                    "controller": ctrl,
                    "reference": ref,
                    "duration": duration,
                    "dt": dt,
                    "disturbance": disturbance,
                    "hardware": hw,
                    "seed": seed,
                },
            )
        )

    one("nominal", arm, reference, RUN_DURATION, "none", 0)
    for s in MASS_SCALES:
        one(f"mass ×{s:g}", arm.with_mass_scale(s), reference, RUN_DURATION, "none", 0)
    if hw is not None and hw.is_random:
        for seed in range(1, plan.seeds):
            one(f"hardware seed {seed}", arm, reference, RUN_DURATION, "none", seed)
    for name, make in batch.SCENARIO_RUNS.items():
        if name == "within_limits" and plan.default_reference:
            planned.append((f"scenario {name}", None))
            continue
        try:
            ref, disturbance, duration = make(arm)
        except ValidationError as e:
            planned.append(
                (
                    f"scenario {name}",
                    ConfirmationRun(
                        name=f"scenario {name}",
                        status="not_run",
                        passed=True,
                        rms={},
                        peak_speed_share={},
                        saturated_share={},
                        problems=[f"scenario {name}: not sized to this arm ({e})"],
                        severity="marginal",
                    ),
                )
            )
            continue
        one(f"scenario {name}", arm, ref, duration, disturbance, 0)
    results = iter(simulate_many([kw for _, kw in planned if isinstance(kw, dict)]))
    out: list[ConfirmationRun] = []
    for name, kw in planned:
        if isinstance(kw, dict):
            out.append(_check_run(name, next(results), arm, plan.rms_target, joints))
        elif isinstance(kw, ConfirmationRun):
            out.append(kw)
        else:
            # The same reference, no disturbance, RUN_DURATION: the nominal run, bit for bit.
            nominal = out[0]
            same = [f"{name}: the nominal run (its reasons above)"] if nominal.problems else []
            out.append(replace(nominal, name=name, problems=same))
    return out


def _assess_one(item: Any, plan: _Plan) -> ControllerAssessment:
    arm, hw, dt = plan.arm, plan.hw, plan.dt
    if isinstance(item, str):
        ctrl = fitted_controller(item, arm, dt, hardware=hw)
        name = item
    else:
        ctrl = item
        name = getattr(item, "name", type(item).__name__)
    through = check_stability(ctrl, arm, dt, hardware=hw)
    plain = check_stability(ctrl, arm, dt)
    reasons: list[str] = []
    verdict = "runs"
    for m in through.joints.values():
        if m.margin < 1.0:
            reasons.append(
                f"{m.joint}: stability margin {m.margin:.3g} < 1 through the hardware (the loop oscillates)"
            )
            verdict = "fails"
        elif m.margin < 1.0 / FIT_SAFETY * (1 - 1e-3):
            reasons.append(
                f"{m.joint}: stability margin {m.margin:.3g} < {1 / FIT_SAFETY:g} through the hardware"
            )
            verdict = _worst([verdict, "marginal"])
    effort = np.asarray(arm.params()["effort"], float)
    for (j, m), e in zip(through.joints.items(), effort):
        if (
            m.torque_ripple is not None
            and math.isfinite(m.torque_ripple)
            and m.torque_ripple > RIPPLE_SHARE * e
        ):
            reasons.append(
                f"{j}: the encoder's torque ripple is {m.torque_ripple:.3g} N·m RMS, "
                f"{m.torque_ripple / e:.0%} of its effort limit"
            )
            verdict = _worst([verdict, "marginal"])
    runs = _runs_for(ctrl, plan)
    for r in runs:
        reasons.extend(r.problems)
        verdict = _worst([verdict, r.severity])
    return ControllerAssessment(
        name=name,
        gains={k: (np.asarray(v).tolist() if not np.isscalar(v) else v) for k, v in ctrl.gains.items()},
        margins=through.margins,
        ideal_margins=plain.margins,
        coupled_margin=through.coupled_margin,
        torque_ripple={j: m.torque_ripple for j, m in through.joints.items()},
        runs=runs,
        verdict=verdict,
        reasons=reasons,
    )


def assess(
    arm: ArmModel,
    controller: Any = None,
    hardware: Any = None,
    dt: float = 1e-3,
    *,
    seeds: int = 3,
    rms_target: float = RMS_TARGET,
    reference: Any = None,
) -> Assessment:
    """Would the controller run on this arm and hardware at control period ``dt`` (s)? (module
    docs.)

    Args:
        arm: the device's model (:class:`exo.ArmModel`, e.g. ``ArmModel.from_urdf(...)``).
        controller: None (the paper's RBFNN-DOB and the fitted PID, :data:`DEFAULT_CONTROLLERS`),
            ``"all"``, a name (``"rbfnn_dob"``, ``"pid"``, ``"computed_torque"``), an exo
            controller (assessed with its own gains, e.g. tuned ones) or a list of these. Named
            controllers get gains fitted to ``arm`` through ``hardware``.
        hardware: None (ideal), a preset name (``"typical"``), an :class:`exo.Hardware` or its
            dict form.
        seeds: noise seeds of the hardware runs (≥ 1; the nominal run is seed 0). Through
            hardware without a random part (``"typical"``: no encoder or torque noise, no
            dropout) every seed repeats the nominal run, and none is run.
        rms_target: RMS tracking error past which a run makes the verdict ``marginal``, rad.
        reference: the nominal runs' reference (default :func:`exo.trajectory.within_limits`).

    The verdict (:attr:`Assessment.verdict`) is the first controller's.
    """
    if not isinstance(arm, ArmModel):
        raise ValidationError(f"arm: expected an exo.ArmModel, got {type(arm).__name__}")
    dt = positive("dt", dt, unit="s")
    rms_target = positive("rms_target", rms_target, unit="rad")
    if isinstance(seeds, bool) or not isinstance(seeds, (int, np.integer)) or seeds < 1:
        raise ValidationError(f"seeds: expected a whole number ≥ 1, got {seeds!r}")
    hw = as_hardware(hardware)
    items = _controllers(controller)
    joints = list(arm.joint_names)
    ref = trajectory.within_limits(arm) if reference is None else reference
    gravity, min_eig, max_cond, singular = _arm_survey(arm)
    effort = np.asarray(arm.params()["effort"], float)
    gravity_share = gravity / effort
    speed = _speed_share(ref, arm, RUN_DURATION)
    arm_reasons: list[str] = []
    arm_verdict = "runs"
    for j, g, e in zip(joints, gravity, effort):
        if g > GRAVITY_SHARE * e:
            arm_reasons.append(
                f"{j}: gravity alone needs up to {g:.3g} N·m, {g / e:.0%} of its effort limit {e:.3g} N·m"
            )
            arm_verdict = "marginal"
    if singular:
        arm_reasons.append(
            f"the mass matrix is near-singular inside the joint ranges (smallest eigenvalue {min_eig:.2g} "
            f"kg·m², condition {max_cond:.2g}) at e.g. q = {singular[0]} rad: two joint axes align there"
        )
        arm_verdict = "marginal"
    results: dict[str, ControllerAssessment] = {}
    plan = _Plan(
        arm=arm,
        hw=hw,
        dt=dt,
        seeds=int(seeds),
        reference=ref,
        rms_target=rms_target,
        default_reference=reference is None,
    )
    for item in items:
        c = _assess_one(item, plan)
        key = c.name if c.name not in results else f"{c.name}#{len(results)}"
        results[key] = c
    first = next(iter(results.values()))
    verdict = _worst([first.verdict, arm_verdict])
    return Assessment(
        joints=joints,
        dt=dt,
        hardware=None if hw is None else _hardware_dict(hw),
        gravity_share={j: float(x) for j, x in zip(joints, gravity_share)},
        speed_share={j: float(x) for j, x in zip(joints, speed)},
        min_eigenvalue=min_eig,
        max_condition=max_cond,
        singular_postures=singular,
        controllers=results,
        verdict=verdict,
        reasons=[*first.reasons, *arm_reasons],
        arm_reasons=arm_reasons,
    )


def _fmt(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.3g}"


def _markdown(a: Assessment) -> str:
    hw = (
        "ideal (the exact state, the torque at once)"
        if a.hardware is None
        else json.dumps(_plain(a.hardware))
    )
    lines = [
        "# exo check",
        "",
        f"**Verdict: {a.verdict}** (of {next(iter(a.controllers))}; exit status {a.exit_code}).",
        "",
        f"Control period {a.dt:g} s; hardware: {hw}.",
        "",
    ]
    if a.reasons:
        lines += ["## Why", "", *[f"- {r}" for r in a.reasons], ""]
    lines += [
        "## The arm",
        "",
        "| joint | gravity / effort | reference speed / velocity limit |",
        "|---|---|---|",
    ]
    for j in a.joints:
        lines.append(f"| {j} | {a.gravity_share[j]:.2f} | {a.speed_share[j]:.2f} |")
    lines += [
        "",
        f"Mass matrix over the ranges: smallest eigenvalue {a.min_eigenvalue:.3g} kg·m², largest condition "
        f"number {a.max_condition:.3g}"
        + (f"; near-singular at {a.singular_postures}." if a.singular_postures else "."),
        "",
        "## Controllers",
        "",
    ]
    head = "| controller | verdict | " + " | ".join(a.joints) + " |"
    lines += [
        "Stability margin through the hardware (without it), per joint:",
        "",
        head,
        "|---|---|" + "---|" * len(a.joints),
    ]
    for name, c in a.controllers.items():
        cells = [f"{_fmt(c.margins[j])} ({_fmt(c.ideal_margins[j])})" for j in a.joints]
        lines.append(f"| {name} | {c.verdict} | " + " | ".join(cells) + " |")
    lines += [
        "",
        "RMS tracking error of the nominal run, rad:",
        "",
        head,
        "|---|---|" + "---|" * len(a.joints),
    ]
    for name, c in a.controllers.items():
        rms = c.nominal_rms()
        lines.append(f"| {name} | {c.verdict} | " + " | ".join(_fmt(rms.get(j)) for j in a.joints) + " |")
    names = list(a.controllers)
    if len(names) > 1:
        lines += ["", _winners(a), ""]
    for name, c in a.controllers.items():
        lines += [
            "",
            f"### {name}",
            "",
            "| run | status | worst RMS, rad | peak speed / limit | saturated |",
            "|---|---|---|---|---|",
        ]
        for r in c.runs:
            rms = [x for x in r.rms.values() if x is not None]
            lines.append(
                f"| {r.name} | {r.status} | {_fmt(max(rms) if rms else None)} | "
                f"{_fmt(max(r.peak_speed_share.values(), default=None))} | "
                f"{max(r.saturated_share.values(), default=0.0):.1%} |"
            )
    lines.append("")
    return "\n".join(lines)


def _winners(a: Assessment) -> str:
    """Per joint, which controller tracked best in the nominal run."""
    parts = []
    for j in a.joints:
        best = None
        for name, c in a.controllers.items():
            r = c.nominal_rms().get(j)
            if r is not None and (best is None or r < best[1]):
                best = (name, r)
        if best is not None:
            parts.append(f"{j}: {best[0]} ({best[1]:.3g} rad)")
    return "Best nominal tracking per joint — " + ", ".join(parts) + "."


def _figure(a: Assessment, path: Path) -> list[Path]:
    from .plots import _figure, save

    fig, axes = _figure(2, 1)
    ax1, ax2 = axes[0, 0], axes[1, 0]
    x = np.arange(len(a.joints))
    width = 0.8 / max(1, len(a.controllers))
    for k, (name, c) in enumerate(a.controllers.items()):
        m = [min(c.margins[j], 1e3) for j in a.joints]
        ax1.bar(x + k * width, m, width, label=f"{name} ({c.verdict})")
        rms = [c.nominal_rms().get(j) or np.nan for j in a.joints]
        ax2.bar(x + k * width, rms, width, label=name)
    ax1.axhline(1.0, color="k", lw=1)
    ax1.axhline(1 / FIT_SAFETY, color="k", lw=1, ls="--")
    ax1.set_yscale("log")
    ax1.set_ylabel("stability margin\nthrough the hardware")
    ax1.legend(fontsize=8)
    ax2.set_yscale("log")
    ax2.set_ylabel("nominal RMS error, rad")
    ax2.set_xticks(x + width * (len(a.controllers) - 1) / 2, a.joints)
    fig.suptitle(f"exo check: {a.verdict}")
    return save(fig, path)
