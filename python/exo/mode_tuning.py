"""Tuning a rehabilitation mode's parameters (issue 33, ``docs/modes.md`` "Tuning a mode"):
:func:`exo.tune` with ``mode=`` lands here. Each mode is scored on what it is for, with a
voluntary patient (:func:`exo.modes.voluntary_patient`):

* :class:`exo.Transparent`: the interaction torque the patient feels while reaching
  (:data:`exo.scenarios.TRANSPARENCY_REACH`), searched over c_I;
* :class:`exo.Impedance`: how far the interaction torque is from the virtual spring-damper the
  mode was asked to render, K*(q_d − q) + D*(q̇_d − q̇), with a patient of half capacity reaching
  late along the reference; searched over the *commanded* damping, one factor per joint on D*
  (the commanded K stays K*: the spring term is commanded as it is, and any other K adds
  (K − K*)(q_d − q) to the error; what the damping can offset is the device's uncompensated
  inertia, −M_d q̈ along the motion), the target staying the given mode's;
* :class:`exo.AssistAsNeeded`: the device's share of the work plus the share of steps outside
  the tunnel, over repetitions of the periodic path with a patient of fixed capacity; searched
  over the forgetting factor σ_a and the assistance bound b (the tunnel w is the therapist's
  choice and stays).

The search is CMA-ES (``cma``, the ``tune`` extra) over normalised coordinates, as
:func:`exo.tune`'s (for Transparent's one parameter, which cma does not search, a
golden-section search over [0, :data:`C_I_MAX`]); each candidate is one run (or one session)
through :func:`exo.simulate`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import coupled, modes, rehab_metrics
from ._extras import require
from ._validate import number, positive
from .controllers import RbfnnDobController
from .coupled import CoupledPlant
from .errors import ValidationError
from .metrics import rms
from .model import ArmModel
from .simulation import simulate
from .trajectory import min_jerk, periodic

__all__ = [
    "MODE_OBJECTIVES",
    "C_I_MAX",
    "FACTOR_SPAN",
    "FORGETTING_RANGE",
    "OUTSIDE_WEIGHT",
    "IMPEDANCE_CAPACITY",
    "AAN_CAPACITY",
    "AAN_REPETITIONS",
    "ModeTuneResult",
    "tune_mode",
    "mode_objective",
]

#: What each mode's objective measures (smaller is better; each is relative to the start's run,
#: so the start scores 1 for transparent and impedance).
MODE_OBJECTIVES: dict[str, str] = {
    "transparent": "mean over joints of RMS interaction torque / the start's",
    "impedance": "mean over joints of RMS(interaction torque − K*(q_d − q) − D*(q̇_d − q̇)) / the start's",
    "assist_as_needed": "mean device share of the work + OUTSIDE_WEIGHT · share of steps outside the tunnel",
}
#: Largest c_I searched (docs/modes.md: 0.5 oscillates on the default arm; 1 is the valid bound).
C_I_MAX = 0.45
#: The commanded impedance damping is searched within [D*/FACTOR_SPAN, D*·FACTOR_SPAN] per joint.
FACTOR_SPAN = 4.0
#: Range of σ_a searched (log), 1/s per unit Ξ (docs/modes.md: usual 0.1–2).
FORGETTING_RANGE = (0.03, 3.0)
#: Bound b searched as a factor of the start's b within [1/4, 1] (never beyond the start's, which
#: defaults to half the effort limit).
BOUND_FACTORS = (0.25, 1.0)
#: Weight of the share of steps outside the tunnel in the assist-as-needed objective.
OUTSIDE_WEIGHT = 1.0
#: The impedance objective's patient: capacity (their own strength is half of what the reach
#: needs, so the spring has work to do).
IMPEDANCE_CAPACITY = 0.5
#: The assist-as-needed objective's patient capacity and number of periodic repetitions (5 s each).
AAN_CAPACITY = 0.5
AAN_REPETITIONS = 3
_PERIOD = 5.0
_SPAN = 10.0
#: An infeasible candidate's objective (a run that did not complete): large and finite.
INFEASIBLE = 1.0e3


@dataclass
class ModeTuneResult:
    """What :func:`exo.tune` with a ``mode`` found.

    Attributes:
        mode_name: the mode's name; ``start`` the mode given, ``mode`` the best found.
        arm: the plant scored on (an :class:`exo.ArmModel` or an :class:`exo.CoupledPlant`).
        objective, initial_objective: the best and the start's objective (:data:`MODE_OBJECTIVES`).
        history: one dict per candidate: ``evaluation``, ``generation``, the searched parameters,
            ``objective``, ``ok`` (the run completed).
        settings: the arguments of the search.
    """

    mode_name: str
    arm: Any
    start: modes.Mode
    mode: modes.Mode
    objective: float
    initial_objective: float
    history: list[dict[str, Any]] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def controller(self) -> RbfnnDobController:
        """An :class:`exo.RbfnnDobController` in the best mode."""
        nominal = self.arm.lumped if isinstance(self.arm, CoupledPlant) else self.arm
        return RbfnnDobController(nominal, mode=self.mode, device=self.settings.get("device"))


def _nominal(plant: Any) -> ArmModel:
    return plant.lumped if isinstance(plant, CoupledPlant) else plant


def _reach_run(plant: Any, device: ArmModel, mode: modes.Mode, capacity: float, dt: float) -> Any:
    """The voluntary reach of :data:`exo.scenarios.TRANSPARENCY_REACH` (the reference too) with
    the device in ``mode``; on a coupled plant the patient acts on the human joints."""
    from .scenarios import TRANSPARENCY_REACH

    q_from, q_to, t0, length = TRANSPARENCY_REACH
    reach = min_jerk(q_from, q_to, t0=t0, duration=length)
    nominal = _nominal(plant)
    if isinstance(plant, CoupledPlant):
        intention = min_jerk(
            coupled.human_posture(q_from), coupled.human_posture(q_to), t0=t0, duration=length
        )
        patient = coupled.voluntary_patient(plant, intention, capacity=capacity)
    else:
        patient = modes.voluntary_patient(nominal, reach, device=device, capacity=capacity)
    ctrl = RbfnnDobController(nominal, mode=mode, device=device)
    return simulate(
        plant, ctrl, reach, duration=3.0, dt=dt, disturbance=patient, qd0=np.zeros(nominal.n_joints)
    )


def _interaction(res: Any, plant: Any, device: ArmModel) -> np.ndarray:
    """The torque the device exerts on the patient per step (steps, n), N·m: on a coupled plant
    minus what the cuffs put on the device's joints, else :func:`exo.rehab_metrics.interaction_torque`."""
    if isinstance(plant, CoupledPlant):
        return -np.asarray(res.disturbance_true)
    return rehab_metrics.interaction_torque(res, plant, device)


def mode_objective(
    plant: Any,
    mode: modes.Mode,
    *,
    target: modes.Mode | None = None,
    device: ArmModel | None = None,
    dt: float = 1e-3,
) -> tuple[float, np.ndarray]:
    """One candidate's raw score: (scalar, per-joint or per-part values) before normalisation —
    transparent: RMS interaction torque per joint; impedance: RMS rendering error against
    ``target``'s spring-damper per joint; assist-as-needed: (mean device share, share of steps
    outside the tunnel). A run that does not complete scores (inf, NaN)."""
    nominal = _nominal(plant)
    dev = modes.device_of(nominal, device)
    if isinstance(mode, modes.Transparent):
        res = _reach_run(plant, dev, mode, 1.0, dt)
        if not res.ok:
            return math.inf, np.full(nominal.n_joints, math.nan)
        per = rms(_interaction(res, plant, dev))
        return float(np.mean(per)), per
    if isinstance(mode, modes.Impedance):
        goal = mode if target is None else target
        if not isinstance(goal, modes.Impedance):
            raise ValidationError(f"target: expected an exo.Impedance, got {goal!r}")
        res = _reach_run(plant, dev, mode, IMPEDANCE_CAPACITY, dt)
        if not res.ok:
            return math.inf, np.full(nominal.n_joints, math.nan)
        k = np.broadcast_to(np.asarray(goal.stiffness, dtype=float), (nominal.n_joints,))
        d = np.broadcast_to(np.asarray(goal.damping, dtype=float), (nominal.n_joints,))
        spring = k * (np.asarray(res.q_ref) - np.asarray(res.q)) + d * (
            np.asarray(res.qd_ref) - np.asarray(res.qd)
        )
        per = rms(_interaction(res, plant, dev) - spring)
        return float(np.mean(per)), per
    if isinstance(mode, modes.AssistAsNeeded):
        if isinstance(plant, CoupledPlant):
            raise ValidationError(
                "arm: tuning exo.AssistAsNeeded on an exo.CoupledPlant is not available (its session "
                "patient is written for the lumped arm); give an exo.ArmModel"
            )
        traj = periodic()
        patient = modes.voluntary_patient(nominal, traj, device=dev, reaction=0.0, capacity=AAN_CAPACITY)
        ctrl = RbfnnDobController(nominal, mode=mode, device=dev)
        res = simulate(
            nominal,
            ctrl,
            traj,
            duration=_PERIOD * AAN_REPETITIONS,
            dt=dt,
            disturbance=patient,
            qd0=np.zeros(nominal.n_joints),
        )
        if not res.ok:
            return math.inf, np.array([math.nan, math.nan])
        share = float(
            np.nanmean(rehab_metrics.work_per_repetition(res, dev, _PERIOD, AAN_REPETITIONS)["share"])
        )
        outside = 1.0 - float(rehab_metrics.time_in_tunnel(res, mode.tunnel))
        return share + OUTSIDE_WEIGHT * outside, np.array([share, outside])
    raise ValidationError(
        f"mode: expected exo.Transparent(), exo.Impedance(...) or exo.AssistAsNeeded(...) to tune, got {mode!r}"
    )


def _space(mode: modes.Mode, n: int) -> tuple[list[str], Callable[[np.ndarray], modes.Mode], np.ndarray]:
    """The searched parameters' names, the map from normalised coordinates ([0, 10] each) to a
    mode, and the start's coordinates."""

    def log_map(lo: float, hi: float, x: float) -> float:
        return float(math.exp(math.log(lo) + (math.log(hi) - math.log(lo)) * x / _SPAN))

    def log_inv(lo: float, hi: float, v: float) -> float:
        return _SPAN * (math.log(v) - math.log(lo)) / (math.log(hi) - math.log(lo))

    if isinstance(mode, modes.Transparent):
        c0 = float(np.max(mode.inertia_compensation))
        if c0 > C_I_MAX:
            raise ValidationError(
                f"inertia_compensation: expected a start from 0 to {C_I_MAX} to tune, got {c0}"
            )

        def transparent(x: np.ndarray) -> modes.Mode:
            return modes.Transparent(inertia_compensation=float(np.clip(x[0], 0, _SPAN)) * C_I_MAX / _SPAN)

        return ["inertia_compensation"], transparent, np.array([c0 * _SPAN / C_I_MAX])
    if isinstance(mode, modes.Impedance):
        k0 = np.broadcast_to(np.asarray(mode.stiffness, dtype=float), (n,)).copy()
        d0 = np.broadcast_to(np.asarray(mode.damping, dtype=float), (n,)).copy()
        if np.any(d0 <= 0):
            raise ValidationError(
                f"damping: expected a start > 0 on every joint to tune (a factor on it), got {d0.tolist()}"
            )
        lo, hi = 1.0 / FACTOR_SPAN, FACTOR_SPAN

        def impedance(x: np.ndarray) -> modes.Mode:
            f = np.array([log_map(lo, hi, v) for v in x])
            return modes.Impedance(k0, d0 * f, inertia_feedforward=mode.inertia_feedforward)

        return [f"damping_factor[{j}]" for j in range(n)], impedance, np.full(n, log_inv(lo, hi, 1.0))
    if isinstance(mode, modes.AssistAsNeeded):
        b0 = np.asarray(mode.bound, dtype=float)
        f_lo, f_hi = FORGETTING_RANGE
        s0 = float(mode.forgetting)
        if not f_lo <= s0 <= f_hi:
            raise ValidationError(f"forgetting: expected a start from {f_lo} to {f_hi} to tune, got {s0}")
        b_lo, b_hi = BOUND_FACTORS

        def aan(x: np.ndarray) -> modes.Mode:
            return modes.AssistAsNeeded(
                forgetting=log_map(f_lo, f_hi, x[0]),
                tunnel=mode.tunnel,
                bound=b0 * log_map(b_lo, b_hi, x[1]),
                wall=mode.wall,
            )

        return (
            ["forgetting", "bound_factor"],
            aan,
            np.array([log_inv(f_lo, f_hi, s0), log_inv(b_lo, b_hi, 1.0)]),
        )
    raise ValidationError(
        f"mode: expected exo.Transparent(), exo.Impedance(...) or exo.AssistAsNeeded(...) to tune, got {mode!r}"
    )


def _params(mode: modes.Mode, start: modes.Mode) -> dict[str, float]:
    if isinstance(mode, modes.Transparent):
        return {"inertia_compensation": float(np.max(mode.inertia_compensation))}
    if isinstance(mode, modes.Impedance) and isinstance(start, modes.Impedance):
        d = np.ravel(np.asarray(mode.damping, dtype=float))
        d0 = np.ravel(np.asarray(start.damping, dtype=float))
        f = d / d0 if d.shape == d0.shape else d / d0[0]
        return {f"damping_factor[{j}]": float(x) for j, x in enumerate(f)}
    if isinstance(mode, modes.AssistAsNeeded) and isinstance(start, modes.AssistAsNeeded):
        b = np.asarray(mode.bound, dtype=float).ravel()
        b0 = np.asarray(start.bound, dtype=float).ravel()
        return {"forgetting": float(mode.forgetting), "bound_factor": float(b[0] / b0[0])}
    return {}


def tune_mode(
    arm: Any,
    mode: modes.Mode,
    *,
    device: ArmModel | None = None,
    dt: float = 1e-3,
    budget: int = 16,
    popsize: int | None = None,
    sigma0: float = 2.0,
    seed: int = 1,
    progress: Callable[[int, int, float], None] | None = None,
) -> ModeTuneResult:
    """Tunes ``mode``'s parameters on ``arm`` (an :class:`exo.ArmModel`, default the default arm,
    or an :class:`exo.CoupledPlant` for Transparent and Impedance) for its objective
    (:data:`MODE_OBJECTIVES`; module docs). ``budget`` candidates (rounded up to whole
    generations), the start being evaluation 0; ``seed`` ≥ 1 makes the search repeatable."""
    cma = require("cma", "tune", "exo.tune")
    arm = ArmModel() if arm is None else arm
    if not isinstance(arm, (ArmModel, CoupledPlant)):
        raise ValidationError(
            f"arm: expected an exo.ArmModel, an exo.CoupledPlant or None, got {type(arm).__name__}"
        )
    if isinstance(mode, modes.Tracking) or not isinstance(mode, modes.Mode):
        raise ValidationError(
            f"mode: expected exo.Transparent(), exo.Impedance(...) or exo.AssistAsNeeded(...) (Tracking is "
            f"tuned without mode=), got {mode!r}"
        )
    nominal = _nominal(arm)
    dev = modes.device_of(nominal, device)
    if isinstance(mode, modes.AssistAsNeeded):
        mode = mode.on(nominal.effort_limits)
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise ValidationError(f"budget: expected an integer >= 1, got {budget!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 1:
        raise ValidationError(
            f"seed: expected an integer >= 1 (cma reads 0 as 'from the clock'), got {seed!r}"
        )
    dt = positive("dt", dt, unit="s")
    sigma0 = positive("sigma0", sigma0)
    names, to_mode, x0 = _space(mode, nominal.n_joints)
    start = mode
    rows: list[dict[str, Any]] = []
    scale: list[np.ndarray] = []

    def score(candidate: modes.Mode, generation: int) -> float:
        raw, per = mode_objective(arm, candidate, target=start, device=dev, dt=dt)
        if not math.isfinite(raw):
            objective = INFEASIBLE
        elif isinstance(start, modes.AssistAsNeeded):
            objective = raw
        else:
            if not scale:  # the start's per-joint values normalise every candidate
                scale.append(np.where(per > 0, per, 1.0))
            objective = float(np.mean(per / scale[0]))
        rows.append(
            {
                "evaluation": len(rows),
                "generation": generation,
                **_params(candidate, start),
                "objective": objective,
                "ok": math.isfinite(raw),
            }
        )
        return objective

    f0 = score(start, 0)
    best_mode, best_f = start, f0
    if progress is not None:
        progress(len(rows), int(budget), best_f)
    if len(x0) == 1:
        # One parameter (c_I): cma does not run in one dimension; a golden-section search over
        # its range instead, each probe one evaluation (a generation of one).
        lo, hi = 0.0, _SPAN
        g = (math.sqrt(5.0) - 1.0) / 2.0
        a, b = hi - g * (hi - lo), lo + g * (hi - lo)
        fa, fb = math.nan, math.nan
        generation = 0
        while len(rows) < budget:
            generation += 1
            if math.isnan(fa):
                cand, which = a, "a"
            elif math.isnan(fb):
                cand, which = b, "b"
            elif fa <= fb:
                hi, b, fb = b, a, fa
                a, fa = hi - g * (hi - lo), math.nan
                continue
            else:
                lo, a, fa = a, b, fb
                b, fb = lo + g * (hi - lo), math.nan
                continue
            m = to_mode(np.array([cand]))
            f = score(m, generation)
            if which == "a":
                fa = f
            else:
                fb = f
            if f < best_f:
                best_mode, best_f = m, f
            if progress is not None:
                progress(len(rows), int(budget), best_f)
        return _result(start, best_mode, best_f, f0, arm, rows, names, dt, budget, seed, sigma0, device)
    opts: dict[str, Any] = {"bounds": [0.0, _SPAN], "seed": int(seed), "verbose": -9}
    if popsize is not None:
        opts["popsize"] = int(number("popsize", popsize))
    es = cma.CMAEvolutionStrategy(np.clip(x0, 0.0, _SPAN).tolist(), sigma0, opts)
    generation = 0
    while len(rows) < budget and not es.stop():
        generation += 1
        xs = es.ask()
        cands = [to_mode(np.asarray(x)) for x in xs]
        fs = [score(c, generation) for c in cands]
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best_mode, best_f = cands[i], fs[i]
        if progress is not None:
            progress(len(rows), int(budget), best_f)
    return _result(start, best_mode, best_f, f0, arm, rows, names, dt, budget, seed, sigma0, device)


def _result(
    start: modes.Mode,
    best_mode: modes.Mode,
    best_f: float,
    f0: float,
    arm: Any,
    rows: list[dict[str, Any]],
    names: list[str],
    dt: float,
    budget: int,
    seed: int,
    sigma0: float,
    device: ArmModel | None,
) -> ModeTuneResult:
    return ModeTuneResult(
        mode_name=start.name,
        arm=arm,
        start=start,
        mode=best_mode,
        objective=best_f,
        initial_objective=f0,
        history=rows,
        settings={
            "objective": MODE_OBJECTIVES[start.name],
            "parameters": names,
            "search": "golden section" if len(names) == 1 else "cma-es",
            "dt": dt,
            "budget": int(budget),
            "evaluations": len(rows),
            "seed": int(seed),
            "sigma0": sigma0,
            "device": device,
        },
    )
