"""Gain tuning (the paper's "future research could focus on refining control parameters"):
:func:`tune` searches a built-in controller's gains with CMA-ES (the ``cma`` package) for the
worst case over plants, hardware settings, seeds and scenarios, evaluating each generation with
:func:`exo.batch.score_batch` (the local rayon pool, or a Dask cluster with ``client``, where only
the scores come back). Needs the ``tune`` extra
(``pip install "exo-rehab[tune]"``). See ``docs/sweeps.md``.

The shipped preset (``python/exo/data/tuned_gains.json``, read by :func:`preset` and
``RbfnnDobController(arm, gains="tuned")``) is reproduced by ``python benches/python/tune_preset.py``
(its ``command`` field gives the exact arguments).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import gain_sets, metrics
from ._extras import require
from ._validate import number, positive
from .batch import SCENARIO_RUNS, score_batch
from .controllers import Controller, check_delay_compensation, make_controller
from .errors import ValidationError
from .hardware import actuation_delay, as_hardware, check_seed
from .model import ArmModel

__all__ = [
    "TUNABLE",
    "INFEASIBLE",
    "EFFORT_WEIGHT",
    "CHATTER_WEIGHT",
    "TuneResult",
    "tune",
    "preset",
    "PRESET_SCENARIOS",
]

#: The gains :func:`tune` searches, per controller: name → (lower, upper, initial, per-joint
#: allowed). The search runs over log-gains within [lower, upper]; the initial values are each
#: controller's defaults (the paper's gains for ``rbfnn_dob``).
#:
#: * ``rbfnn_dob`` (eq. (58)): ``lam`` Λ, 1/s; ``k_obs`` K, observer gain, N·m·s/rad (eqs. (50)–(54));
#:   ``k_l`` K_l, N·m·s/rad (α stays 1: K_l α is one product); ``xi`` Ξ, adaptation rate of eq.
#:   (59); ``sigma`` σ-modification (scalar).
#: * ``pid`` (the tuned PID, :meth:`exo.PidController.tuned`): ``omega`` ω, rad/s, the triple pole;
#:   ``extra_damping`` d, N·m·s/rad.
#: * ``computed_torque``: ``omega`` ω, rad/s, the triple pole of the error dynamics; ``damping``
#:   D, N·m·s/rad.
TUNABLE: dict[str, dict[str, tuple[float, float, float, bool]]] = {
    "rbfnn_dob": {
        "lam": (5.0, 500.0, 200.0, True),
        "k_obs": (0.5, 50.0, 4.0, True),
        "k_l": (0.5, 50.0, 3.2, True),
        "xi": (0.1, 100.0, 1.5, True),
        "sigma": (0.01, 1.0, 0.55, False),
    },
    "pid": {
        "omega": (5.0, 100.0, 30.0, False),
        "extra_damping": (0.1, 10.0, 1.5, False),
    },
    "computed_torque": {
        "omega": (5.0, 100.0, 30.0, False),
        "damping": (0.1, 10.0, 1.5, True),
    },
}
#: The config controller name of each tunable controller (``"pid"`` here is the tuned PID).
_BATCH_NAME = {"rbfnn_dob": "rbfnn_dob", "pid": "pid_tuned", "computed_torque": "computed_torque"}

#: Objective of an infeasible candidate (a diverged run, a joint out of range): this times
#: (1 + the mean over its runs of the share of the run not completed); finite, far above any
#: feasible objective, and lower the longer the failing runs last (a slope for CMA-ES).
INFEASIBLE = 1.0e3
#: Default weight of the relative RMS torque (dimensionless) in the objective, rad per unit.
EFFORT_WEIGHT = 1.0e-4
#: Default weight of the chatter fraction (torque sign reversals at the limit) in the objective,
#: rad per unit: 1 % of steps chattering costs as much as 1e-4 rad of RMS error.
CHATTER_WEIGHT = 1.0e-2
#: The scenarios of the shipped preset: the Table 2 periodic run and the rehabilitation modes.
PRESET_SCENARIOS = ("periodic", "passive", "active_assisted", "resistive", "task_specific")
#: The normalised search coordinate: each log-gain is mapped onto [0, _SPAN].
_SPAN = 10.0


@dataclass
class TuneResult:
    """What :func:`tune` found.

    Attributes:
        controller_name: ``"rbfnn_dob"``, ``"pid"`` or ``"computed_torque"``.
        arm: the nominal model the gains are for.
        gains: the best gains (a float, or a list per joint), keyword arguments of the controller
            (of :meth:`exo.PidController.tuned` for ``"pid"``).
        objective: their robust objective (see :func:`tune`); ``initial_objective`` that of the
            initial gains ``initial_gains``.
        history: one row per evaluated candidate (a pandas DataFrame): ``evaluation``,
            ``generation`` (0 is the initial gains), the gains, ``objective``, ``feasible``,
            ``failed_runs``, ``worst_scenario``, ``worst_plant``, ``rms``, ``effort``, ``chatter``
            (of the worst run).
        infeasible: how many candidates were infeasible.
        settings: the arguments of the search (scenarios, plants, dt, budget, …).
    """

    controller_name: str
    arm: ArmModel
    gains: dict[str, Any]
    objective: float
    initial_gains: dict[str, Any]
    initial_objective: float
    history: Any
    infeasible: int
    settings: dict[str, Any] = field(default_factory=dict)

    @property
    def controller(self) -> Controller:
        """A ready controller with the best gains on :attr:`arm`."""
        return make_controller(_BATCH_NAME[self.controller_name], self.arm, **self.gains)

    def plot(self, path: Any = None) -> Any:
        """Convergence figure: every candidate's objective (infeasible ones marked) and the best so
        far, per evaluation, log scale. With ``path`` (a stem) also written as ``.png``. Returns the
        matplotlib Figure."""
        import matplotlib.pyplot as plt

        h = self.history
        fig, ax = plt.subplots(figsize=(7, 4))
        ok = h["feasible"].to_numpy()
        ev = h["evaluation"].to_numpy()
        obj = h["objective"].to_numpy()
        ax.scatter(ev[ok], obj[ok], s=10, label="candidate", color="tab:blue")
        if (~ok).any():
            ax.scatter(ev[~ok], obj[~ok], s=14, marker="x", label="infeasible", color="tab:red")
        ax.step(ev, np.minimum.accumulate(obj), where="post", color="k", label="best so far")
        ax.set_yscale("log")
        ax.set_xlabel("evaluation")
        ax.set_ylabel("robust objective")
        ax.set_title(
            f"exo.tune {self.controller_name}: best {self.objective:.3g} (initial {self.initial_objective:.3g})"
        )
        ax.legend()
        fig.tight_layout()
        if path is not None:
            fig.savefig(f"{path}.png", dpi=120)
        return fig


def _space(
    controller: str,
    per_joint: Any,
    n: int,
    bounds: Mapping[str, Any] | None,
    initial: Mapping[str, Any] | None,
) -> list[tuple[str, int | None, float, float, float]]:
    """The search dimensions: (gain, joint index or None, lower, upper, initial)."""
    spec = {k: list(v) for k, v in TUNABLE[controller].items()}
    for name, value in (bounds or {}).items():
        if name not in spec:
            raise ValidationError(
                f"bounds: {name!r} is not a tunable gain of {controller}; expected some of {', '.join(spec)}"
            )
        if not (isinstance(value, Sequence) and len(value) == 2):
            raise ValidationError(f"bounds: {name}: expected (lower, upper), got {value!r}")
        lo, hi = positive(f"bounds[{name}][0]", value[0]), positive(f"bounds[{name}][1]", value[1])
        if not lo < hi:
            raise ValidationError(f"bounds: {name}: expected lower < upper, got ({lo}, {hi})")
        spec[name][0], spec[name][1] = lo, hi
    if per_joint is True:
        per = {k for k, v in spec.items() if v[3]}
    elif per_joint is False or per_joint is None:
        per = set()
    elif isinstance(per_joint, Sequence) and not isinstance(per_joint, str):
        per = set(per_joint)
        for name in per:
            if name not in spec or not spec[name][3]:
                allowed = [k for k, v in spec.items() if v[3]]
                raise ValidationError(
                    f"per_joint: {name!r} cannot be tuned per joint for {controller}; expected some of {', '.join(allowed)}"
                )
    else:
        raise ValidationError(f"per_joint: expected True, False or a list of gain names, got {per_joint!r}")
    init = dict(initial or {})
    for name in init:
        if name not in spec:
            raise ValidationError(
                f"initial: {name!r} is not a tunable gain of {controller}; expected some of {', '.join(spec)}"
            )
    dims: list[tuple[str, int | None, float, float, float]] = []
    for name, (lo, hi, default, _) in spec.items():
        value = np.asarray(init.get(name, default), dtype=float)
        if value.ndim > 1 or (value.ndim == 1 and value.shape[0] != n):
            raise ValidationError(f"initial: {name}: expected a scalar or {n} values, got {init[name]!r}")
        joints: list[int | None] = list(range(n)) if name in per else [None]
        if joints == [None] and value.ndim == 1 and np.ptp(value) > 0:
            raise ValidationError(
                f"initial: {name}: {n} different values per joint, but {name} is searched as one value; "
                f"give one value, or per_joint=True (or a list naming {name})"
            )
        for j in joints:
            v = float(value) if value.ndim == 0 else float(value[0 if j is None else j])
            if not lo <= v <= hi:
                raise ValidationError(f"initial: {name}: expected a value in [{lo}, {hi}], got {v}")
            dims.append((name, j, lo, hi, v))
    return dims


def _to_x(dims: list[tuple[str, int | None, float, float, float]]) -> np.ndarray:
    return np.array([_SPAN * math.log(v / lo) / math.log(hi / lo) for _, _, lo, hi, v in dims])


def _to_gains(dims: list[tuple[str, int | None, float, float, float]], x: Any, n: int) -> dict[str, Any]:
    gains: dict[str, Any] = {}
    for (name, j, lo, hi, _), u in zip(dims, np.clip(np.asarray(x, dtype=float), 0.0, _SPAN)):
        v = float(lo * math.exp(u / _SPAN * math.log(hi / lo)))
        if j is None:
            gains[name] = v
        else:
            gains.setdefault(name, [0.0] * n)[j] = v
    return gains


def _initial_gains(dims: list[tuple[str, int | None, float, float, float]], n: int) -> dict[str, Any]:
    gains: dict[str, Any] = {}
    for name, j, _, _, v in dims:
        if j is None:
            gains[name] = v
        else:
            gains.setdefault(name, [0.0] * n)[j] = v
    return gains


def _arm_config(arm: ArmModel) -> dict[str, Any]:
    """The arm as plain config data (picklable, for a Dask worker)."""
    return {
        "params": {k: np.asarray(v).tolist() for k, v in arm.params().items()},
        "joint_names": arm.joint_names,
    }


def _hardware_settings(hardware: Any) -> list[Any]:
    """``hardware`` of :func:`tune` as a list of settings (each None or a valid spec, checked)."""
    many = isinstance(hardware, Sequence) and not isinstance(hardware, (str, bytes))
    specs = list(hardware) if many else [hardware]
    if not specs:
        raise ValidationError("hardware: expected None, a hardware spec or a non-empty list of them, got []")
    for i, spec in enumerate(specs):
        as_hardware(spec, f"hardware[{i}]" if many else "hardware")
    return specs


def _hw_label(spec: Any) -> Any:
    """A hardware setting as plain data for the history and the settings (None: ideal)."""
    if spec is None or isinstance(spec, (str, Mapping)):
        return spec
    return repr(spec)


def _delays(delay_compensation: Any, settings_hw: list[Any], controller: str) -> list[int]:
    """The delay compensation of each hardware setting of :func:`tune` (0 without hardware)."""
    if isinstance(delay_compensation, str):
        if delay_compensation != "hardware":
            raise ValidationError(
                f"delay_compensation: expected an integer or 'hardware', got {delay_compensation!r}"
            )
        delays = [actuation_delay(spec) for spec in settings_hw]
    else:
        d = check_delay_compensation("delay_compensation", delay_compensation)
        delays = [0 if spec is None else d for spec in settings_hw]
    if any(delays) and controller != "rbfnn_dob":
        raise ValidationError(
            f"delay_compensation: only the rbfnn_dob controller predicts across a delay, got {controller!r}"
        )
    return delays


def _seeds(seeds: Any) -> list[int]:
    if seeds is None:
        return [0]
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence) or not len(seeds):
        raise ValidationError(f"seeds: expected None or a non-empty list of integers, got {seeds!r}")
    out = []
    for i, k in enumerate(seeds):
        try:
            out.append(check_seed(k))
        except ValidationError as e:
            raise ValidationError(f"seeds[{i}]: {str(e).removeprefix('seed: ')}") from None
    return out


def tune(
    arm: ArmModel | None = None,
    controller: str = "rbfnn_dob",
    scenarios: Sequence[str] = ("periodic",),
    dt: float = 1e-3,
    plants: Sequence[float] = (0.7, 1.0, 1.3),
    seeds: Any = None,
    budget: int = 60,
    client: Any = None,
    hardware: Any = None,
    *,
    hardware_plants: Sequence[float] | None = None,
    initial: Mapping[str, Any] | None = None,
    bounds: Mapping[str, Any] | None = None,
    per_joint: Any = False,
    duration: float | None = None,
    popsize: int | None = None,
    sigma0: float = 2.0,
    effort_weight: float = EFFORT_WEIGHT,
    chatter_weight: float = CHATTER_WEIGHT,
    quantile: float = 1.0,
    seed: int = 1,
    workers: int | None = None,
    delay_compensation: Any = 0,
) -> TuneResult:
    """Tune a built-in controller's gains on ``arm`` (default: the default arm) by CMA-ES.

    **Objective** (smaller is better). One run r (a plant × scenario) scores

        J_r = mean_j RMS(e_j)  +  effort_weight · mean_j RMS(τ_j)/τ_max,j  +  chatter_weight · max_j c_j,

    with e = q − q_d in rad over the whole run (the Table 2 metric), τ the applied torque and c_j
    the fraction of steps whose torque reverses sign at the effort limit
    (:func:`exo.metrics.chatter_fraction`). A candidate is **infeasible** when any of its runs
    diverges or leaves a joint range by more than :data:`exo.metrics.RANGE_MARGIN`; it then
    scores :data:`INFEASIBLE` · (1 + mean_r u_r), u_r the share of run r not completed (1 −
    t_diverged/duration for a diverged run, 1 for one out of range, 0 for a good one) — large,
    finite, lower the longer the failing runs last, and counted in :attr:`TuneResult.infeasible`. A feasible candidate scores the **worst case** max_r J_r over
    the plants (``nominal.with_mass_scale(s)`` for s in ``plants``, the controller keeping the
    nominal model) × the hardware settings × the seeds × the scenarios — or, with ``quantile``
    q < 1, the q-quantile of the J_r (``numpy.quantile(..., method="higher")``: a score one of the
    runs had; q = 1 is the worst case). Infeasibility stays "any run failed" for every q.

    **Hardware**: ``hardware`` is None (ideal: the controller gets the exact state), a hardware
    spec of :func:`exo.hardware.as_hardware` (``"typical"``, a plain-data dict, an
    :class:`exo.Hardware`) or a list of them, each a setting of the objective (``[None,
    "typical"]``: good on ideal and on typical hardware). ``seeds`` (default ``(0,)``) are the
    noise seeds of every run with hardware; a run without hardware has no noise, so it runs once
    (with the first seed). ``hardware_plants`` (default: ``plants``) are the plants of the runs
    with hardware, e.g. ``plants=(0.7, 1.0, 1.3), hardware_plants=(1.0, 1.3)``. With ``client``,
    give hardware as names or dicts (plain data). ``delay_compensation`` (``"rbfnn_dob"`` only)
    is the d of the runs with hardware (:class:`exo.RbfnnDobController`'s): an integer, or
    ``"hardware"`` for each setting's own actuator delay (:func:`exo.hardware.actuation_delay`,
    1 for ``"typical"``); runs without hardware always use 0 (there is no delay to predict
    across). It is not tuned; give the controller the same d on the device.

    **Search**: CMA-ES (``cma``) over the log-gains of :data:`TUNABLE`, each mapped linearly onto
    [0, 10] (``sigma0`` is the initial step in those units), within ``bounds`` ({gain: (lower,
    upper)} overrides); ``per_joint`` (True or a list of gain names) searches one value per joint.
    The initial gains (``initial``, default the controller's defaults) are evaluation 0. Each
    generation (``popsize`` candidates, default cma's 4 + 3 ln n) × plants × scenarios is one
    :func:`exo.simulate_batch` call, on ``client`` (a ``dask.distributed.Client``) when given,
    with ``workers`` threads. ``budget`` is the number of evaluations, rounded up to whole
    generations; ``seed`` (≥ 1) makes the search repeatable.

    Arguments:
        controller: ``"rbfnn_dob"``, ``"pid"`` (the tuned PID's ω and extra damping) or
            ``"computed_torque"``.
        scenarios: names of :data:`exo.scenarios.SCENARIOS`; ``duration`` (s) shortens every run.
        dt: control period, s.
        hardware, seeds: see **Hardware** above.
        quantile: in (0, 1]; 1 (default) is the worst case over the runs.

    Returns a :class:`TuneResult`. Needs the ``tune`` extra (``cma``, ``pandas``).
    """
    cma = require("cma", "tune", "exo.tune")
    pd = require("pandas", "tune", "exo.tune")
    settings_hw = _hardware_settings(hardware)
    seed_list = _seeds(seeds)
    quantile = number("quantile", quantile)
    if not 0.0 < quantile <= 1.0:
        raise ValidationError(f"quantile: expected a number in (0, 1], got {quantile}")
    arm = ArmModel() if arm is None else arm
    if not isinstance(arm, ArmModel):
        raise ValidationError(f"arm: expected an exo.ArmModel or None, got {type(arm).__name__}")
    if not isinstance(controller, str) or controller not in TUNABLE:
        raise ValidationError(f"controller: expected one of {', '.join(TUNABLE)}, got {controller!r}")
    delays = _delays(delay_compensation, settings_hw, controller)
    if isinstance(scenarios, str) or not isinstance(scenarios, Sequence) or not scenarios:
        raise ValidationError(f"scenarios: expected a non-empty list of scenario names, got {scenarios!r}")
    for s in scenarios:
        if s not in SCENARIO_RUNS:
            raise ValidationError(
                f"scenarios: unknown name {s!r}; expected some of {', '.join(SCENARIO_RUNS)}"
            )
    if isinstance(plants, (str, bytes)) or not isinstance(plants, Sequence) or not plants:
        raise ValidationError(f"plants: expected a non-empty list of mass scales, got {plants!r}")
    plant_scales = [positive(f"plants[{i}]", p) for i, p in enumerate(plants)]
    if hardware_plants is None:
        hw_scales = plant_scales
    elif (
        isinstance(hardware_plants, (str, bytes))
        or not isinstance(hardware_plants, Sequence)
        or not hardware_plants
    ):
        raise ValidationError(
            f"hardware_plants: expected None or a non-empty list of mass scales, got {hardware_plants!r}"
        )
    else:
        hw_scales = [positive(f"hardware_plants[{i}]", p) for i, p in enumerate(hardware_plants)]
    dt = positive("dt", dt, unit="s")
    if duration is not None:
        duration = positive("duration", duration, unit="s")
    if isinstance(budget, bool) or not isinstance(budget, (int, np.integer)) or budget < 1:
        raise ValidationError(f"budget: expected an integer >= 1, got {budget!r}")
    if popsize is not None and (
        isinstance(popsize, bool) or not isinstance(popsize, (int, np.integer)) or popsize < 2
    ):
        raise ValidationError(f"popsize: expected None or an integer >= 2, got {popsize!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 1:
        raise ValidationError(
            f"seed: expected an integer >= 1 (cma reads 0 as 'from the clock'), got {seed!r}"
        )
    sigma0 = positive("sigma0", sigma0)
    effort_weight = number("effort_weight", effort_weight)
    chatter_weight = number("chatter_weight", chatter_weight)
    if effort_weight < 0 or chatter_weight < 0:
        raise ValidationError(
            f"effort_weight, chatter_weight: expected >= 0, got {effort_weight}, {chatter_weight}"
        )

    n = arm.n_joints
    dims = _space(controller, per_joint, n, bounds, initial)
    limits = arm.effort_limits
    lower, upper = arm.position_limits
    base = {**_arm_config(arm), "controller": _BATCH_NAME[controller], "dt": dt}
    runs = [
        (s, p, h, k)
        for s in scenarios
        for h in range(len(settings_hw))
        for p in (plant_scales if settings_hw[h] is None else hw_scales)
        for k in (seed_list if settings_hw[h] is not None else seed_list[:1])
    ]

    def config(gains: dict[str, Any], scenario: str, scale: float, hw: int, sd: int) -> dict[str, Any]:
        c = {**base, "gains": gains, "scenario": scenario, "mass_scale": scale}
        if settings_hw[hw] is not None:
            c["hardware"] = settings_hw[hw]
            c["seed"] = sd
        if delays[hw]:
            c["gains"] = {**gains, "delay_compensation": delays[hw]}
        if duration is not None:
            c["duration"] = duration
        return c

    scorer = metrics.Scorer(limits, lower, upper)
    # Each scenario's run length, s (for the unfinished share of a failed run).
    run_length = {s: duration if duration is not None else SCENARIO_RUNS[s](arm)[2] for s in scenarios}

    rows: list[dict[str, Any]] = []

    def evaluate(cands: list[dict[str, Any]], generation: int) -> list[float]:
        configs = [config(g, *run) for g in cands for run in runs]
        # Scored where the runs run (on the Dask workers with a client): only scores come back.
        scored = score_batch(configs, scorer, workers=workers, client=client)
        out = []
        for c, gains in enumerate(cands):
            worst: tuple[float, tuple[str, float, int, int], dict[str, Any]] | None = None
            failed = 0
            unfinished = 0.0
            js: list[float] = []
            for r, run in enumerate(runs):
                sc = scored[c * len(runs) + r]
                if sc["status"] != "ok":
                    failed += 1
                    at = sc["diverged_at"]
                    full = run_length[run[0]]
                    unfinished += 1.0 if at is None else min(1.0, max(0.0, 1.0 - at / full))
                    continue
                j = (
                    float(np.mean(sc["rms"]))
                    + effort_weight * float(np.mean(sc["effort"]))
                    + chatter_weight * float(np.max(sc["chatter"]))
                )
                js.append(j)
                if worst is None or j > worst[0]:
                    worst = (j, run, sc)
            if failed or worst is None:
                objective = INFEASIBLE * (1.0 + unfinished / len(runs))
            else:
                objective = float(np.quantile(js, quantile, method="higher"))
            row: dict[str, Any] = {"evaluation": len(rows), "generation": generation}
            for name, joint, *_ in dims:
                if joint is None:
                    row[name] = gains[name]
                else:
                    row[f"{name}[{arm.joint_names[joint]}]"] = gains[name][joint]
            row.update(
                objective=objective,
                feasible=failed == 0,
                failed_runs=failed,
                worst_scenario=None if worst is None else worst[1][0],
                worst_plant=None if worst is None else worst[1][1],
                worst_hardware=None if worst is None else _hw_label(settings_hw[worst[1][2]]),
                worst_seed=None if worst is None or settings_hw[worst[1][2]] is None else worst[1][3],
                rms=math.nan if worst is None else float(np.mean(worst[2]["rms"])),
                effort=math.nan if worst is None else float(np.mean(worst[2]["effort"])),
                chatter=math.nan if worst is None else float(np.max(worst[2]["chatter"])),
            )
            rows.append(row)
            out.append(objective)
        return out

    initial_gains = _initial_gains(dims, n)
    f0 = evaluate([initial_gains], 0)[0]
    best_gains, best_f = initial_gains, f0
    opts: dict[str, Any] = {"bounds": [0.0, _SPAN], "seed": int(seed), "verbose": -9}
    if popsize is not None:
        opts["popsize"] = int(popsize)
    es = cma.CMAEvolutionStrategy(_to_x(dims).tolist(), sigma0, opts)
    generation = 0
    while len(rows) < budget and not es.stop():
        generation += 1
        xs = es.ask()
        cands = [_to_gains(dims, x, n) for x in xs]
        fs = evaluate(cands, generation)
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best_gains, best_f = cands[i], fs[i]
    history = pd.DataFrame(rows)
    return TuneResult(
        controller_name=controller,
        arm=arm,
        gains=best_gains,
        objective=best_f,
        initial_gains=initial_gains,
        initial_objective=f0,
        history=history,
        infeasible=int((~history["feasible"]).sum()),
        settings={
            "scenarios": list(scenarios),
            "plants": plant_scales,
            "hardware": [_hw_label(h) for h in settings_hw],
            "delay_compensation": delays,
            "hardware_plants": hw_scales,
            "seeds": seed_list,
            "quantile": quantile,
            "dt": dt,
            "duration": duration,
            "budget": int(budget),
            "evaluations": len(rows),
            "popsize": es.popsize,
            "per_joint": sorted({name for name, j, *_ in dims if j is not None}),
            "sigma0": sigma0,
            "effort_weight": effort_weight,
            "chatter_weight": chatter_weight,
            "seed": int(seed),
        },
    )


def preset(controller: str = "rbfnn_dob") -> dict[str, Any]:
    """The shipped tuned gains for the default arm (``exo/data/tuned_gains.json``, the ``"tuned"``
    gain set of :mod:`exo.gain_sets`), as keyword arguments of the controller; see that file's
    ``command`` for how they were found."""
    if "tuned" not in gain_sets.gain_set_names(controller):
        have = ", ".join(k for k in TUNABLE if "tuned" in gain_sets.gain_set_names(k))
        raise ValidationError(f"controller: no tuned preset for {controller!r}; expected one of {have}")
    return gain_sets.gain_set(controller, "tuned")
