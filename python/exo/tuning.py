"""Gain tuning (the paper's "future research could focus on refining control parameters"):
:func:`tune` searches a built-in controller's gains with CMA-ES (the ``cma`` package) for the
worst case over plants, hardware settings, seeds and scenarios, starting where the fit ends
(``Controller.for_arm(arm, dt)``, on any arm) and keeping the fit's stability margin as a
constraint, evaluating each generation with
:func:`exo.batch.score_batch` (the local rayon pool, or a Dask cluster with ``client``, where only
the scores come back). Needs the ``tune`` extra
(``pip install "exo-rehab[tune]"``). See ``docs/sweeps.md``.

The shipped preset (``python/exo/data/tuned_gains.json``, read by :func:`preset` and
``RbfnnDobController(arm, gains="tuned")``) is reproduced by ``python benches/python/tune_preset.py``
(its ``command`` field gives the exact arguments).
"""

from __future__ import annotations

import inspect
import json
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import gain_sets, metrics
from ._extras import require
from ._validate import number, positive
from .batch import score_batch
from .controllers import (
    ComputedTorqueController,
    Controller,
    PidController,
    RbfnnDobController,
    check_delay_compensation,
    make_controller,
)
from .errors import TuningWarning, ValidationError
from .hardware import actuation_delay, as_hardware, check_seed
from .model import ArmModel
from .modes import Tracking
from .scenarios import SCENARIO_RUNS, WITHIN_LIMITS_DURATION
from .stability import FIT_SAFETY, check_stability

__all__ = [
    "TUNABLE",
    "FIT_TUNABLE",
    "START_SPAN",
    "MAX_SATURATION",
    "REASONS",
    "WITHIN_LIMITS_DURATION",
    "DEFAULT_SEEDS",
    "MARGIN_TOLERANCE",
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

#: The gains :func:`tune` searches from the fit (``start="fit"``), per controller: name →
#: per-joint allowed. Each is searched as a factor on the fitted value (one factor for every
#: joint, or one per joint), in log space within [1/``span``, ``span``] of the fit:
#:
#: * ``rbfnn_dob`` (:meth:`exo.RbfnnDobController.for_arm`): ``lam`` Λ 1/s, ``k_obs`` K
#:   N·m·s/rad, ``k_l`` K_l N·m·s/rad, ``xi`` Ξ, ``sigma`` σ (scalar); α stays the fit's 1.
#: * ``pid`` (:meth:`exo.PidController.for_arm`): ``kp`` N·m/rad, ``ki`` N·m/(rad·s), ``kd``
#:   N·m·s/rad.
#: * ``computed_torque`` (:meth:`exo.ComputedTorqueController.for_arm`): ``kp`` 1/s², ``ki``
#:   1/s³, ``kd`` 1/s of the outer loop, ``damping`` D N·m·s/rad.
FIT_TUNABLE: dict[str, dict[str, bool]] = {
    "rbfnn_dob": {"lam": True, "k_obs": True, "k_l": True, "xi": True, "sigma": False},
    "pid": {"kp": True, "ki": True, "kd": True},
    "computed_torque": {"kp": True, "ki": True, "kd": True, "damping": True},
}
#: The fitted form of each tunable controller (``for_arm``), and the config name its fitted
#: gains run under in a batch (keyword arguments of that constructor).
_FITTED: dict[str, tuple[Callable[..., Controller], str]] = {
    "rbfnn_dob": (RbfnnDobController.for_arm, gain_sets.FILE_CONTROLLERS["rbfnn_dob"]),
    "pid": (PidController.for_arm, gain_sets.FILE_CONTROLLERS["pid"]),
    "computed_torque": (ComputedTorqueController.for_arm, gain_sets.FILE_CONTROLLERS["computed_torque"]),
}
#: Default search range from the fit: each gain within [fit / START_SPAN, fit · START_SPAN].
START_SPAN = 4.0
#: Default largest share of a run's steps any joint's torque may spend at its effort limit
#: (|τ| ≥ :data:`exo.metrics.LIMIT_FRACTION` · limit) for a feasible candidate (``start="fit"``).
MAX_SATURATION = 0.1
#: The reasons a candidate is infeasible, in the order they are checked (one per candidate):
#: its stability margin below the required one (not simulated), a run that diverged (or whose
#: controller failed), a run that left a joint range, a run at the effort limit too long.
REASONS = ("unstable_margin", "diverged", "left_range", "effort")
#: Relative tolerance of the margin constraint: the fit caps its gains at the margin 1 /
#: FIT_SAFETY to about 1e-6, so a margin within 0.1 % below the required one passes.
MARGIN_TOLERANCE = 1e-3


def _accepts_hardware(fn: Callable[..., Any]) -> bool:
    try:
        return "hardware" in inspect.signature(fn).parameters
    except (TypeError, ValueError):
        return False


def _hardware_aware(fn: Callable[..., Any], hardware: Any, **kwargs: Any) -> Any:
    """``fn(**kwargs, hardware=hardware)`` for the hardware-aware fit and margins
    (``Controller.for_arm`` and :func:`exo.check_stability` with ``hardware=``): the one place that
    passes the hardware to them. Where ``fn`` does not take ``hardware`` yet, the margins are
    those of the ideal loop (the runs of :func:`tune` still go through the hardware)."""
    if hardware is not None and _accepts_hardware(fn):
        return fn(**kwargs, hardware=hardware)
    return fn(**kwargs)


def _margin(controller: Controller, arm: ArmModel, dt: float, hardware: Any) -> float:
    """The smallest stability margin of ``controller`` on ``arm`` at ``dt``: every joint's and
    the coupled one (:func:`exo.check_stability`)."""
    report = _hardware_aware(check_stability, hardware, controller=controller, arm=arm, dt=dt)
    return float(min(report.coupled_margin, *(m.margin for m in report.joints.values())))


class _TuneScorer(metrics.Scorer):
    """:class:`exo.metrics.Scorer` and the largest share of steps any joint's torque spends at
    its effort limit (``saturation``), for the effort constraint of :func:`tune`."""

    def __call__(self, res: Any) -> dict[str, Any]:
        out = super().__call__(res)
        tau = np.abs(np.asarray(res.tau))
        lim = metrics.LIMIT_FRACTION * np.asarray(self.effort_limits)
        out["saturation"] = float(np.max(np.mean(tau >= lim, axis=0))) if tau.shape[0] else 0.0
        return out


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
            With ``start="fit"`` also ``margin`` (the candidate's smallest stability margin)
            and ``reason`` (why it is infeasible: one of :data:`REASONS`, None if feasible).
        infeasible: how many candidates were infeasible; ``infeasible_reasons`` counts them by
            reason (the keys of :data:`REASONS`, every one present).
        settings: the arguments of the search (scenarios, plants, dt, budget, …).
        feasible: whether :attr:`gains` are feasible (False only when no candidate was, the
            start included: then a :class:`exo.TuningWarning` said so and the gains are the
            least bad).
        start: ``"fit"`` (the search started from ``for_arm``) or ``"paper"`` (from the
            controller's default gains, absolute bounds of :data:`TUNABLE`).
        margin, initial_margin: the smallest stability margin (every joint's and the coupled
            one, :func:`exo.check_stability` on the nominal arm at dt) of the best and of the
            initial gains; ``required_margin`` the smallest a feasible candidate may have
            (0: no constraint).
        score: how the runs of a candidate make its objective: ``"worst"`` (the worst run over
            plants × hardware × seeds × scenarios) or ``"quantile 0.9"``.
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
    infeasible_reasons: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REASONS, 0))
    feasible: bool = True
    start: str = "paper"
    margin: float = math.nan
    initial_margin: float = math.nan
    required_margin: float = 0.0
    score: str = "worst"

    @property
    def controller(self) -> Controller:
        """A ready controller with the best gains on :attr:`arm`."""
        return make_controller(self.batch_controller, self.arm, **self.gains)

    @property
    def batch_controller(self) -> str:
        """The controller name :attr:`gains` are keyword arguments of (:func:`exo.make_controller`,
        a config's ``controller``): ``"pid_tuned"`` (ω, d) or ``"pid_paper"`` (K_p, K_i, K_d from
        the fit) for ``"pid"``."""
        if self.start == "fit":
            return _FITTED[self.controller_name][1]
        return _BATCH_NAME[self.controller_name]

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


def _to_gains(
    dims: list[tuple[str, int | None, float, float, float]],
    x: Any,
    n: int,
    base: Mapping[str, Any] | None = None,
) -> dict[str, Any]:
    """The gains of search point ``x``: each dimension's value (a gain, or with ``base`` a factor
    on the start's value ``base[gain]``, a scalar or one per joint)."""
    gains: dict[str, Any] = {}
    for (name, j, lo, hi, _), u in zip(dims, np.clip(np.asarray(x, dtype=float), 0.0, _SPAN)):
        v = float(lo * math.exp(u / _SPAN * math.log(hi / lo)))
        if base is not None:
            b = np.asarray(base[name], dtype=float)
            if b.ndim == 0:
                gains[name] = float(b) * v
                continue
            out = gains.setdefault(name, b.tolist())
            for k in range(n) if j is None else (j,):
                out[k] = float(b[k]) * v
        elif j is None:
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


def _fit_space(
    controller: str,
    fitted: Controller,
    per_joint: Any,
    n: int,
    bounds: Mapping[str, Any] | None,
    initial: Mapping[str, Any] | None,
    span: float,
) -> tuple[list[tuple[str, int | None, float, float, float]], dict[str, Any]]:
    """The search of ``start="fit"``: dimensions (gain, joint or None, lower, upper factor, 1.0)
    on the start's gains (the fit's, ``initial`` overriding some), and those start gains."""
    spec = FIT_TUNABLE[controller]
    fit = fitted.gains
    start: dict[str, Any] = {}
    for name in spec:
        v = np.asarray(fit[name], dtype=float)
        start[name] = float(v.ravel()[0]) if name == "sigma" else v.tolist()
    for name, value in (initial or {}).items():
        if name not in spec:
            raise ValidationError(
                f"initial: {name!r} is not a tunable gain of {controller}; expected some of {', '.join(spec)}"
            )
        v = np.asarray(value, dtype=float)
        if v.ndim > 1 or (v.ndim == 1 and v.shape[0] != n) or (name == "sigma" and v.ndim):
            want = "a scalar" if name == "sigma" else f"a scalar or {n} values"
            raise ValidationError(f"initial: {name}: expected {want}, got {value!r}")
        if not np.all(np.isfinite(v)) or not np.all(v > 0):
            raise ValidationError(f"initial: {name}: expected values > 0, got {value!r}")
        start[name] = float(v) if name == "sigma" else np.broadcast_to(v, (n,)).tolist()
    factors = {name: (1.0 / span, span) for name in spec}
    for name, value in (bounds or {}).items():
        if name not in spec:
            raise ValidationError(
                f"bounds: {name!r} is not a tunable gain of {controller}; expected some of {', '.join(spec)}"
            )
        if not (isinstance(value, Sequence) and len(value) == 2):
            raise ValidationError(
                f"bounds: {name}: expected (lower, upper) factors on the start, got {value!r}"
            )
        lo, hi = positive(f"bounds[{name}][0]", value[0]), positive(f"bounds[{name}][1]", value[1])
        if not lo <= 1.0 <= hi or not lo < hi:
            raise ValidationError(
                f"bounds: {name}: expected factors on the start with lower <= 1 <= upper and lower < upper, "
                f"got ({lo}, {hi})"
            )
        factors[name] = (lo, hi)
    if per_joint is True:
        per = {k for k, v in spec.items() if v}
    elif per_joint is False or per_joint is None:
        per = set()
    elif isinstance(per_joint, Sequence) and not isinstance(per_joint, str):
        per = set(per_joint)
        for name in per:
            if name not in spec or not spec[name]:
                allowed = [k for k, v in spec.items() if v]
                raise ValidationError(
                    f"per_joint: {name!r} cannot be tuned per joint for {controller}; expected some of {', '.join(allowed)}"
                )
    else:
        raise ValidationError(f"per_joint: expected True, False or a list of gain names, got {per_joint!r}")
    dims: list[tuple[str, int | None, float, float, float]] = []
    for name in spec:
        lo, hi = factors[name]
        joints: list[int | None] = list(range(n)) if name in per else [None]
        dims += [(name, j, lo, hi, 1.0) for j in joints]
    return dims, start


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


#: The hardware noise seeds of each candidate's runs with hardware when ``seeds`` is None.
DEFAULT_SEEDS = (0, 1, 2)


def _seeds(seeds: Any, with_hardware: bool) -> list[int]:
    if seeds is None:
        return list(DEFAULT_SEEDS) if with_hardware else [0]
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
    start: str = "fit",
    span: float = START_SPAN,
    min_margin: float | None = None,
    max_saturation: float | None = None,
    progress: Callable[[int, int, float], None] | None = None,
    mode: Any = None,
    device: ArmModel | None = None,
) -> Any:
    """Tune a built-in controller's gains on ``arm`` (default: the default arm) by CMA-ES,
    starting where the fit ends — or, with ``mode``, a rehabilitation mode's parameters.

    **A mode** (``mode=exo.Transparent(...)``, ``exo.Impedance(...)`` or
    ``exo.AssistAsNeeded(...)``, ``controller="rbfnn_dob"``): the mode's own parameters are
    searched from the mode given, each mode scored on what it is for with a voluntary patient
    (:mod:`exo.mode_tuning`, ``docs/modes.md`` "Tuning a mode"): Transparent the interaction
    torque of a reach (over c_I), Impedance the interaction torque's distance from the given
    spring-damper (over the commanded damping, per joint), AssistAsNeeded the device's share of the work
    plus the time outside the tunnel (over σ_a and b). ``arm`` may then be an
    :class:`exo.CoupledPlant` (Transparent and Impedance), ``device`` the device-alone model; only
    ``dt``, ``budget``, ``popsize``, ``sigma0``, ``seed`` and ``progress`` apply (the others must
    stay at their defaults). Returns an :class:`exo.mode_tuning.ModeTuneResult`.

    **Start and bounds** (``start="fit"``, the default): the search starts from the gains
    ``Controller.for_arm(arm, dt)`` fits to the arm (any joint count; with ``hardware``, the fit
    for the first hardware setting that is not None once ``for_arm`` takes ``hardware``), and
    ``initial`` ({gain: value or one per joint}) replaces some of them. Each gain of
    :data:`FIT_TUNABLE` is searched as a factor on its start value, in log space within
    [1/``span``, ``span``] (default ×1/4 … ×4), one factor for every joint or, with ``per_joint``
    (True or a list of names), one per joint; ``bounds`` ({gain: (lower, upper)}) overrides the
    factors of a gain (lower ≤ 1 ≤ upper). ``start="paper"`` is the former search: from the
    controller's default gains (the paper's for ``rbfnn_dob``) within the absolute ranges of
    :data:`TUNABLE`, with ``initial`` and ``bounds`` absolute gains, no margin or effort constraint
    unless ``min_margin`` / ``max_saturation`` are given (it reproduces the shipped preset).

    **Objective** (smaller is better). One run r (a plant × hardware × seed × scenario) scores

        J_r = mean_j RMS(e_j)  +  effort_weight · mean_j RMS(τ_j)/τ_max,j  +  chatter_weight · max_j c_j,

    with e = q − q_d in rad over the whole run (the Table 2 metric), τ the applied torque and c_j
    the fraction of steps whose torque reverses sign at the effort limit
    (:func:`exo.metrics.chatter_fraction`). A feasible candidate scores the **worst case**
    max_r J_r over the plants (``nominal.with_mass_scale(s)`` for s in ``plants``, the controller
    keeping the nominal model) × the hardware settings × the seeds × the scenarios — or, with
    ``quantile`` q < 1, the q-quantile of the J_r (``numpy.quantile(..., method="higher")``: a
    score one of the runs had). :attr:`TuneResult.score` says which.

    **Constraints.** A candidate is **infeasible**, for the first of these reasons
    (:data:`REASONS`, counted in :attr:`TuneResult.infeasible_reasons`, reported by a
    :class:`exo.TuningWarning`):

    * ``unstable_margin``: its smallest stability margin (:func:`exo.check_stability` on the
      nominal arm at dt, every joint's and the coupled one; under each hardware setting once
      ``check_stability`` takes ``hardware``) is below ``min_margin`` (default with
      ``start="fit"``: the fit's own, 1 / :data:`exo.stability.FIT_SAFETY` = 2). It is not
      simulated, and scores :data:`INFEASIBLE` · (2 + the relative shortfall, ≤ 1). (A margin
      within :data:`MARGIN_TOLERANCE` of the required one passes: the fit's own is 2 − 2e-6.)
    * ``diverged``: a run diverged (a joint past the speed bound or a non-finite state: the run
      stops there, so a hopeless candidate costs little) or its controller failed;
    * ``left_range``: a run left a joint range by more than :data:`exo.metrics.RANGE_MARGIN`;
    * ``effort``: in a run some joint's torque sat at its effort limit on more than
      ``max_saturation`` of the steps (default with ``start="fit"``: :data:`MAX_SATURATION`).

    A candidate infeasible by its runs scores :data:`INFEASIBLE` · (1 + min(1, mean_r u_r)),
    u_r the share of run r not completed (1 − t_diverged/duration for a diverged run, 1 for one
    out of range, the excess share at the limit for an effort failure, 0 for a good run): large,
    finite, lower the closer to feasible (a slope for CMA-ES). Infeasibility stays "any run
    failed" for every quantile. The best candidate is the feasible one of lowest objective; when
    none is (the start included), :attr:`TuneResult.feasible` is False and the warning says so.

    **Hardware**: ``hardware`` is None (ideal: the controller gets the exact state), a hardware
    spec of :func:`exo.hardware.as_hardware` (``"typical"``, a plain-data dict, an
    :class:`exo.Hardware`) or a list of them, each a setting of the objective (``[None,
    "typical"]``: good on ideal and on typical hardware). ``seeds`` are the noise seeds of every
    run with hardware (default :data:`DEFAULT_SEEDS`, three seeds: the score is the worst over
    them); a run without hardware, or through hardware without a random part
    (:attr:`exo.Hardware.is_random`; ``"typical"`` has none), runs once, with the first seed.
    ``hardware_plants`` (default: ``plants``) are the plants of the runs with hardware, e.g.
    ``plants=(0.7, 1.0, 1.3), hardware_plants=(1.0, 1.3)``. With ``client``, give hardware as
    names or dicts (plain data). ``delay_compensation`` (``"rbfnn_dob"`` only) is the d of the
    runs with hardware (:class:`exo.RbfnnDobController`'s): an integer, or ``"hardware"`` for each
    setting's own actuator delay (:func:`exo.hardware.actuation_delay`, 1 for ``"typical"``);
    runs without hardware always use 0 (there is no delay to predict across). It is not tuned;
    give the controller the same d on the device.

    **Search**: CMA-ES (``cma``) over the log-gains (log-factors), each mapped linearly onto
    [0, 10] (``sigma0`` is the initial step in those units). The start is evaluation 0. Each
    generation (``popsize`` candidates, default cma's 4 + 3 ln n) × runs is one
    :func:`exo.simulate_batch` call (of the candidates that pass the margin), on ``client`` (a
    ``dask.distributed.Client``) when given, with ``workers`` threads. ``budget`` is the number
    of evaluations, rounded up to whole generations; ``seed`` (≥ 1) makes the search repeatable.

    Arguments:
        controller: ``"rbfnn_dob"``, ``"pid"`` (``start="fit"``: K_p, K_i, K_d of
            :meth:`exo.PidController.for_arm`; ``"paper"``: the tuned PID's ω and extra damping)
            or ``"computed_torque"``.
        scenarios: names of :data:`exo.batch.SCENARIO_RUNS`: the scenarios of
            :data:`exo.scenarios.SCENARIOS` and ``"within_limits"`` (the multisine inside the
            joint ranges, no disturbance, :data:`WITHIN_LIMITS_DURATION` s: any arm);
            ``duration`` (s) shortens every run.
        dt: control period, s.
        hardware, seeds: see **Hardware** above.
        quantile: in (0, 1]; 1 (default) is the worst case over the runs.
        start, span, min_margin, max_saturation: see **Start and bounds** and **Constraints**.
        progress: called after every generation as ``progress(evaluations, budget, best)``
            (``best`` the best objective so far), e.g. for a progress bar.

    Returns a :class:`TuneResult`. Needs the ``tune`` extra (``cma``, ``pandas``).
    """
    if mode is not None and not isinstance(mode, Tracking):
        from .mode_tuning import tune_mode

        if controller != "rbfnn_dob":
            raise ValidationError(
                f"controller: expected 'rbfnn_dob' with a mode (the modes wrap it), got {controller!r}"
            )
        given = {
            "scenarios": (scenarios, ("periodic",)),
            "plants": (plants, (0.7, 1.0, 1.3)),
            "seeds": (seeds, None),
            "client": (client, None),
            "hardware": (hardware, None),
            "hardware_plants": (hardware_plants, None),
            "initial": (initial, None),
            "bounds": (bounds, None),
            "duration": (duration, None),
            "delay_compensation": (delay_compensation, 0),
        }
        for name, (value, default) in given.items():
            same = value is default or (
                tuple(value) == default
                if isinstance(value, (list, tuple)) and isinstance(default, tuple)
                else value == default
            )
            if not same:
                raise ValidationError(
                    f"{name}: not used when tuning a mode (each mode has its own run; docs/modes.md), got {value!r}"
                )
        return tune_mode(
            arm,
            mode,
            device=device,
            dt=dt,
            budget=budget,
            popsize=popsize,
            sigma0=sigma0,
            seed=seed,
            progress=progress,
        )
    if device is not None:
        raise ValidationError(f"device: only used with a mode, got {device!r}")
    cma = require("cma", "tune", "exo.tune")
    pd = require("pandas", "tune", "exo.tune")
    settings_hw = _hardware_settings(hardware)
    seed_list = _seeds(seeds, any(h is not None for h in settings_hw))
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
    if start not in ("fit", "paper"):
        raise ValidationError(f"start: expected 'fit' (for_arm's gains) or 'paper', got {start!r}")
    if start == "fit":
        span = positive("span", span)
        if span <= 1.0:
            raise ValidationError(
                f"span: expected a factor > 1 (the search is fit/span … fit·span), got {span}"
            )
        fit_hw = next((h for h in settings_hw if h is not None), None)
        fitted = _hardware_aware(_FITTED[controller][0], as_hardware(fit_hw), arm=arm, dt=dt)
        dims, base = _fit_space(controller, fitted, per_joint, n, bounds, initial, span)
        batch_name = _FITTED[controller][1]
    else:
        dims, base = _space(controller, per_joint, n, bounds, initial), None
        batch_name = _BATCH_NAME[controller]
    required = (1.0 / FIT_SAFETY if start == "fit" else 0.0) if min_margin is None else min_margin
    required = number("min_margin", required)
    if required < 0:
        raise ValidationError(f"min_margin: expected >= 0, got {required}")
    max_sat = (MAX_SATURATION if start == "fit" else None) if max_saturation is None else max_saturation
    if max_sat is not None:
        max_sat = number("max_saturation", max_sat)
        if not 0.0 < max_sat <= 1.0:
            raise ValidationError(f"max_saturation: expected None or a share in (0, 1], got {max_sat}")
    margin_hw = [as_hardware(h) for h in settings_hw]
    limits = arm.effort_limits
    lower, upper = arm.position_limits
    base_cfg = {**_arm_config(arm), "controller": batch_name, "dt": dt}
    runs = [
        (s, p, h, k)
        for s in scenarios
        for h in range(len(settings_hw))
        for p in (plant_scales if settings_hw[h] is None else hw_scales)
        for k in (seed_list if margin_hw[h] is not None and margin_hw[h].is_random else seed_list[:1])
    ]

    def config(gains: dict[str, Any], scenario: str, scale: float, hw: int, sd: int) -> dict[str, Any]:
        c = {**base_cfg, "gains": gains, "scenario": scenario, "mass_scale": scale}
        if settings_hw[hw] is not None:
            c["hardware"] = settings_hw[hw]
            c["seed"] = sd
        if delays[hw]:
            c["gains"] = {**gains, "delay_compensation": delays[hw]}
        if duration is not None:
            c["duration"] = duration
        return c

    scorer = _TuneScorer(limits, lower, upper)
    # Each scenario's run length, s (for the unfinished share of a failed run).
    run_length = {s: duration if duration is not None else SCENARIO_RUNS[s](arm)[2] for s in scenarios}

    rows: list[dict[str, Any]] = []

    def margin_of(gains: dict[str, Any]) -> float:
        ctrl = make_controller(batch_name, arm, **gains)
        return min(_margin(ctrl, arm, dt, h) for h in margin_hw)

    def evaluate(cands: list[dict[str, Any]], generation: int) -> list[float]:
        margins = [margin_of(g) for g in cands]
        # A candidate below the required margin is infeasible as it is: not simulated.
        stable = [m >= required * (1.0 - MARGIN_TOLERANCE) for m in margins]
        configs = [config(g, *run) for g, ok in zip(cands, stable) if ok for run in runs]
        # Scored where the runs run (on the Dask workers with a client): only scores come back.
        scored = score_batch(configs, scorer, workers=workers, client=client) if configs else []
        out = []
        k = 0
        for gains, margin, ok in zip(cands, margins, stable):
            worst: tuple[float, tuple[str, float, int, int], dict[str, Any]] | None = None
            failed = 0
            unfinished = 0.0
            js: list[float] = []
            reason: str | None = None if ok else "unstable_margin"
            statuses = set()
            excess = 0.0
            for run in runs if ok else ():
                sc = scored[k]
                k += 1
                statuses.add(sc["status"])
                if sc["status"] != "ok":
                    failed += 1
                    at = sc["diverged_at"]
                    full = run_length[run[0]]
                    unfinished += 1.0 if at is None else min(1.0, max(0.0, 1.0 - at / full))
                    continue
                if max_sat is not None and sc["saturation"] > max_sat:
                    failed += 1
                    excess += (sc["saturation"] - max_sat) / max(1.0 - max_sat, 1e-12)
                j = (
                    float(np.mean(sc["rms"]))
                    + effort_weight * float(np.mean(sc["effort"]))
                    + chatter_weight * float(np.max(sc["chatter"]))
                )
                js.append(j)
                if worst is None or j > worst[0]:
                    worst = (j, run, sc)
            if not ok:
                short = (required - margin) / required if required > 0 else 1.0
                objective = INFEASIBLE * (2.0 + min(1.0, max(0.0, short)))
            elif failed or worst is None:
                if statuses - {"ok", "out_of_range"}:
                    reason = "diverged"
                elif "out_of_range" in statuses:
                    reason = "left_range"
                else:
                    reason = "effort"
                objective = INFEASIBLE * (1.0 + min(1.0, (unfinished + excess) / len(runs)))
            else:
                objective = float(np.quantile(js, quantile, method="higher"))
            row: dict[str, Any] = {"evaluation": len(rows), "generation": generation}
            for name in dict.fromkeys(d[0] for d in dims):
                v = gains[name]
                if np.ndim(v) == 0:
                    row[name] = v
                else:
                    row.update({f"{name}[{jn}]": x for jn, x in zip(arm.joint_names, v)})
            row.update(
                objective=objective,
                feasible=reason is None,
                reason=reason,
                margin=margin,
                failed_runs=failed,
                worst_scenario=None if worst is None or failed else worst[1][0],
                worst_plant=None if worst is None or failed else worst[1][1],
                worst_hardware=None if worst is None or failed else _hw_label(settings_hw[worst[1][2]]),
                worst_seed=None
                if worst is None or failed or settings_hw[worst[1][2]] is None
                else worst[1][3],
                rms=math.nan if worst is None else float(np.mean(worst[2]["rms"])),
                effort=math.nan if worst is None else float(np.mean(worst[2]["effort"])),
                chatter=math.nan if worst is None else float(np.max(worst[2]["chatter"])),
            )
            rows.append(row)
            out.append(objective)
        return out

    initial_gains = _initial_gains(dims, n) if base is None else json.loads(json.dumps(base))
    f0 = evaluate([initial_gains], 0)[0]
    best_gains, best_f = initial_gains, f0
    if progress is not None:
        progress(len(rows), int(budget), best_f)
    opts: dict[str, Any] = {"bounds": [0.0, _SPAN], "seed": int(seed), "verbose": -9}
    if popsize is not None:
        opts["popsize"] = int(popsize)
    es = cma.CMAEvolutionStrategy(_to_x(dims).tolist(), sigma0, opts)
    generation = 0
    while len(rows) < budget and not es.stop():
        generation += 1
        xs = es.ask()
        cands = [_to_gains(dims, x, n, base) for x in xs]
        fs = evaluate(cands, generation)
        es.tell(xs, fs)
        i = int(np.argmin(fs))
        if fs[i] < best_f:
            best_gains, best_f = cands[i], fs[i]
        if progress is not None:
            progress(len(rows), int(budget), best_f)
    history = pd.DataFrame(rows)
    reasons = {r: int((history["reason"] == r).sum()) for r in REASONS}
    infeasible = int((~history["feasible"]).sum())
    best_row = int(np.argmin(history["objective"].to_numpy()))
    feasible = bool(history.loc[best_row, "feasible"])
    score = "worst" if quantile == 1.0 else f"quantile {quantile:g}"
    if infeasible:
        counts = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in reasons.items() if v)
        what = (
            "no candidate was feasible, the start included: the returned gains are the least bad and "
            "are not fit to run; widen span (or bounds), lower min_margin or check the arm and hardware"
            if not feasible
            else "the best feasible candidate is returned"
        )
        warnings.warn(
            f"exo.tune {controller} on {n} joints: {infeasible} of {len(history)} candidates infeasible "
            f"({counts}; required margin {required:.3g}"
            + (f", at most {max_sat:.0%} of steps at the effort limit" if max_sat is not None else "")
            + f"); {what} (TuneResult.infeasible_reasons)",
            TuningWarning,
            stacklevel=2,
        )
    return TuneResult(
        controller_name=controller,
        arm=arm,
        gains=best_gains,
        objective=best_f,
        initial_gains=initial_gains,
        initial_objective=f0,
        history=history,
        infeasible=infeasible,
        infeasible_reasons=reasons,
        feasible=feasible,
        start=start,
        margin=float(history.loc[best_row, "margin"]),
        initial_margin=float(history.loc[0, "margin"]),
        required_margin=required,
        score=score,
        settings={
            "start": start,
            "span": span if start == "fit" else None,
            "min_margin": required,
            "max_saturation": max_sat,
            "score": score,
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
