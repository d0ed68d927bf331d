"""Many simulations in parallel: :func:`simulate_batch` runs plain parameter dicts on a rayon pool
in Rust, without the GIL, and returns one :class:`exo.SimResult` per dict, in order."""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core, coupled, distributed, modes, trajectory
from ._calling import old_positional
from ._validate import positive
from .controllers import CONTROLLER_ALIASES, CONTROLLER_NAMES, Controller, make_controller
from .coupled import CoupledPlant, Cuff, HumanArm
from .errors import ValidationError
from .hardware import as_hardware, check_seed
from .model import ArmModel
from .plant_limits import as_hard_stops
from .result import UNFINISHED, SimResult
from .scenarios import SCENARIO_RUNS
from .simulation import check_settings, core_run

__all__ = [
    "simulate_batch",
    "score_batch",
    "BATCH_KEYS",
    "SCENARIO_RUNS",
    "register_scenario",
    "monte_carlo",
    "MonteCarloSummary",
]


def register_scenario(name: str, run: Callable[[ArmModel], tuple[Any, Any, float]]) -> None:
    """Make ``name`` usable as a config's ``scenario``: ``run(nominal)`` returns the run's
    (reference, disturbance, duration s), as the entries of :data:`SCENARIO_RUNS`
    (:data:`exo.scenarios.SCENARIO_RUNS`: the library's scenarios and ``"within_limits"``)."""
    SCENARIO_RUNS[name] = run


#: The config key ``reference`` had this name before (accepted for one release, with a
#: DeprecationWarning).
OLD_REFERENCE_KEY = "trajectory"

#: The keys a config dict may have, with their defaults (see :func:`simulate_batch`).
BATCH_KEYS: dict[str, Any] = {
    "height": 1.75,
    "mass": 75.0,
    "params": None,
    "joint_names": None,
    "mass_scale": 1.0,
    "controller": "rbfnn_dob",
    "gains": None,
    "reference": "periodic",
    "disturbance": "paper",
    "disturbance_scale": 1.0,
    "duration": 20.0,
    "dt": 1e-3,
    "substeps": 1,
    "speed_bound": 50.0,
    "q0": None,
    "qd0": None,
    "scenario": None,
    "hardware": None,
    "seed": 0,
    "hard_stops": False,
    "mode": None,
    "coupled": None,
}

#: The keys of a coupled config (``coupled`` given) that must stay at their defaults: the coupled
#: plant has its own model (no ``params`` / ``mass_scale``), the scenarios' patients are written
#: for the device's joints, and hardware and hard stops are not in the coupled run yet.
COUPLED_FIXED = ("params", "joint_names", "mass_scale", "scenario", "hardware", "hard_stops")
#: The keys of config key ``coupled`` given as a dict (plain data: the arguments of
#: :class:`exo.CoupledPlant` and two factors on the published cuffs).
COUPLED_KEYS = ("misalignment", "tilt", "cuff_stiffness", "cuff_damping")


def _mode(value: Any) -> modes.Mode:
    """Config key ``mode``: a mode's name (:data:`exo.modes.MODE_NAMES`) or a dict with ``name``
    and the mode's parameters (``{"name": "impedance", "stiffness": 20.0}``)."""
    if isinstance(value, str):
        return modes.make_mode(value)
    if isinstance(value, Mapping) and isinstance(value.get("name"), str):
        return modes.make_mode(value["name"], **{k: v for k, v in value.items() if k != "name"})
    raise ValidationError(
        f"mode: expected one of {', '.join(modes.MODE_NAMES)} or a dict with 'name' and its parameters, "
        f"got {value!r}"
    )


# The dict forms of config key ``reference``: name -> (constructor on the nominal arm, the keys
# it needs, the keys it may take).
_TRAJECTORIES: dict[str, tuple[Callable[..., _core.Trajectory], tuple[str, ...], tuple[str, ...]]] = {
    "hold": (lambda _arm, **a: trajectory.hold(**a), ("q",), ()),
    "multisine": (
        lambda _arm, **a: trajectory.multisine(**a),
        ("offset", "amplitude", "frequency"),
        ("phase",),
    ),
    "within_limits": (trajectory.within_limits, (), ("fraction",)),
}


def _reference(spec: Any, nominal: ArmModel, key: str = "reference") -> _core.Trajectory:
    """The reference of config key ``reference`` (given as ``key``: its old name
    ``trajectory`` too) for the arm ``nominal``."""
    if spec == "within_limits":
        spec = {"name": "within_limits"}
    if isinstance(spec, Mapping):
        args = dict(spec)
        name = args.pop("name", None)
        if name == "periodic" and not args:
            spec = "periodic"
        elif name in _TRAJECTORIES:
            make, needs, may = _TRAJECTORIES[name]
            takes = ", ".join(map(repr, needs + may))
            unknown = [k for k in args if k not in needs + may]
            if unknown:
                raise ValidationError(f"{key}: {name} takes only {takes}, got {unknown[0]!r}")
            missing = [k for k in needs if k not in args]
            if missing:
                raise ValidationError(
                    f"{key}: {name} needs {', '.join(map(repr, needs))}, got no {missing[0]!r}"
                )
            try:
                made = make(nominal, **args)
            except ValidationError as e:  # a value inside the dict: name the key it sits under
                raise type(e)(f"{key}: {name}: {e}") from None
            if made.n_joints != nominal.n_joints:
                raise ValidationError(
                    f"{key}: {name}: expected values for the arm's {nominal.n_joints} joints, "
                    f"got {made.n_joints}"
                )
            return made
    if spec == "periodic":
        return trajectory.periodic_for(
            nominal,
            named=f"{key}: 'periodic' (the default)",
            instead=f"give one for {nominal.n_joints} joints, e.g. 'within_limits'",
        )
    raise ValidationError(
        f"{key}: expected "
        "'periodic', 'within_limits', {'name': 'within_limits', 'fraction': ...}, "
        "{'name': 'hold', 'q': ...} or "
        f"{{'name': 'multisine', 'offset': ..., 'amplitude': ..., 'frequency': ...}}, got {spec!r}"
    )


def _nominal(raw: Mapping[str, Any], cfg: Mapping[str, Any]) -> ArmModel:
    if cfg["params"] is not None:
        if "height" in raw or "mass" in raw:
            raise ValidationError("params: give either params or height/mass, not both")
        names = cfg["joint_names"] if cfg["joint_names"] is not None else _core.ARM_JOINT_NAMES
        return ArmModel.from_params(list(names), dict(cfg["params"]))
    return ArmModel(height=cfg["height"], mass=cfg["mass"])


def _prepare(raw: Any) -> tuple[_core.RunConfig, ArmModel, Controller, dict[str, Any]]:
    """Validates one config dict: the arguments of ``_core.simulate`` and what the result needs."""
    if not isinstance(raw, Mapping):
        raise ValidationError(f"expected a dict of parameters, got {type(raw).__name__}")
    ref_key = "reference"
    if OLD_REFERENCE_KEY in raw:
        if "reference" in raw:
            raise ValidationError(
                f"reference: give either reference or {OLD_REFERENCE_KEY} (its old name), not both"
            )
        warnings.warn(
            f"config key {OLD_REFERENCE_KEY!r} is now 'reference' (the name exo.simulate uses); "
            "the old key goes in the next release",
            DeprecationWarning,
            stacklevel=4,
        )
        ref_key = OLD_REFERENCE_KEY
        raw = {("reference" if k == OLD_REFERENCE_KEY else k): v for k, v in raw.items()}
    unknown = [k for k in raw if k not in BATCH_KEYS]
    if unknown:
        raise ValidationError(f"{unknown[0]}: unknown key; expected some of {', '.join(BATCH_KEYS)}")
    cfg = {**BATCH_KEYS, **raw}
    if cfg["coupled"] is not None and cfg["coupled"] is not False:
        return _prepare_coupled(raw, cfg, ref_key)
    nominal = _nominal(raw, cfg)
    plant = nominal.with_mass_scale(positive("mass_scale", cfg["mass_scale"]))
    controller = _config_controller(cfg, nominal)
    duration, dt, substeps, speed_bound, scale = check_settings(
        duration=cfg["duration"],
        dt=cfg["dt"],
        substeps=cfg["substeps"],
        speed_bound=cfg["speed_bound"],
        disturbance_scale=cfg["disturbance_scale"],
    )
    if cfg["scenario"] is not None:
        reference, disturbance, duration = _scenario(raw, cfg, nominal, duration, ref_key)
        if duration < dt:
            raise ValidationError(f"duration: expected duration >= dt = {dt} s, got {duration} s")
    else:
        reference = _reference(cfg["reference"], nominal, ref_key)
        disturbance = cfg["disturbance"]
        if disturbance is None:
            disturbance = "none"
        if disturbance not in ("paper", "none"):
            raise ValidationError(f"disturbance: expected 'paper', 'none' or None, got {disturbance!r}")
    hw = as_hardware(cfg["hardware"])
    seed = check_seed(cfg["seed"])
    stops = as_hard_stops(cfg["hard_stops"])
    settings = (duration, dt, substeps, speed_bound, scale)
    args = core_run(
        plant, controller, reference, disturbance, settings, (cfg["q0"], cfg["qd0"]), hw, seed, stops
    )
    meta = {
        "duration": duration,
        "substeps": int(substeps),
        "disturbance": disturbance if isinstance(disturbance, str) else cfg["scenario"],
        "disturbance_scale": scale,
        "speed_bound": speed_bound,
        "hardware": hw,
        "seed": seed,
        "hard_stops": stops is not None,
    }
    if cfg["scenario"] is not None:
        meta["scenario"] = cfg["scenario"]
    return args, plant, controller, meta


def _coupled_plant(value: Any, height: Any, mass: Any) -> CoupledPlant:
    """Config key ``coupled``: True (the default pair for ``height`` and ``mass``), an
    :class:`exo.CoupledPlant`, or a dict of :data:`COUPLED_KEYS`."""
    if isinstance(value, CoupledPlant):
        return value
    human = HumanArm(height, mass)
    if value is True:
        return CoupledPlant(human=human)
    if isinstance(value, Mapping):
        unknown = [k for k in value if k not in COUPLED_KEYS]
        if unknown:
            raise ValidationError(
                f"coupled: {unknown[0]!r}: unknown key; expected some of {', '.join(COUPLED_KEYS)}"
            )
        k = value.get("cuff_stiffness", 1.0)
        c = value.get("cuff_damping", 1.0)
        return CoupledPlant(
            human=human,
            cuffs=Cuff().scaled(k, c),
            misalignment=value.get("misalignment"),
            tilt=value.get("tilt"),
        )
    raise ValidationError(
        f"coupled: expected None, True, an exo.CoupledPlant or a dict of {', '.join(COUPLED_KEYS)}, got {value!r}"
    )


def _config_controller(cfg: Mapping[str, Any], nominal: ArmModel) -> Controller:
    """The controller a config names (``controller``, ``gains``, ``mode``) on ``nominal``."""
    name = cfg["controller"]
    if not isinstance(name, str) or name not in CONTROLLER_NAMES:
        got = (
            repr(name)
            if isinstance(name, str)
            else f"a {type(name).__name__} (a config names its controller: give the name and its gains)"
        )
        raise ValidationError(f"controller: expected one of {', '.join(CONTROLLER_NAMES)}, got {got}")
    gains = cfg["gains"] if cfg["gains"] is not None else {}
    if isinstance(gains, str):  # a gain set's name, e.g. "tuned" (exo.gain_sets)
        gains = {"gains": gains}
    if not isinstance(gains, Mapping):
        raise ValidationError(f"gains: expected a dict of the controller's keyword arguments, got {gains!r}")
    if cfg["mode"] is not None:
        if CONTROLLER_ALIASES.get(name, name) != "rbfnn_dob":
            raise ValidationError(f"mode: only the controller rbfnn_dob has modes, got {name!r}")
        gains = {**gains, "mode": _mode(cfg["mode"])}
    try:
        return make_controller(name, nominal, **gains)
    except TypeError as e:  # a keyword the controller does not take
        raise ValidationError(f"gains: {e}") from None


def _prepare_coupled(
    raw: Mapping[str, Any], cfg: Mapping[str, Any], ref_key: str
) -> tuple[dict[str, Any], CoupledPlant, Controller, dict[str, Any]]:
    """A config with ``coupled``: the arguments of ``_core.simulate_coupled`` (as
    :func:`exo.simulate` on the plant), the plant, the controller and the result's metadata."""
    for key in COUPLED_FIXED:
        if key in raw and raw[key] != BATCH_KEYS[key]:
            raise ValidationError(f"{key}: not available with coupled (docs/coupled.md), got {raw[key]!r}")
    plant = _coupled_plant(cfg["coupled"], cfg["height"], cfg["mass"])
    nominal = plant.lumped
    controller = _config_controller(cfg, nominal)
    settings = check_settings(
        duration=cfg["duration"],
        dt=cfg["dt"],
        substeps=cfg["substeps"],
        speed_bound=cfg["speed_bound"],
        disturbance_scale=cfg["disturbance_scale"],
    )
    reference = _reference(cfg["reference"], nominal, ref_key)
    # The patient on the human joints: as exo.simulate's, "passive" unless given.
    patient = raw["disturbance"] if "disturbance" in raw else coupled.DEFAULT_PATIENT
    if patient is not None and patient not in coupled.PATIENTS:
        raise ValidationError(
            f"disturbance: expected one of {', '.join(coupled.PATIENTS)} or None with coupled, got {patient!r}"
        )
    kwargs, controller = coupled.simulate_coupled(
        plant,
        controller,
        reference,
        settings,
        patient,
        cfg["q0"],
        cfg["qd0"],
        check_reference=True,
        unsupported={},
        prepare_only=True,
    )
    return kwargs, plant, controller, {}


def _scenario(
    raw: Mapping[str, Any], cfg: Mapping[str, Any], nominal: ArmModel, duration: float, ref_key: str
) -> tuple[Any, Any, float]:
    """The reference, disturbance and duration of config key ``scenario`` (a name of
    :data:`SCENARIO_RUNS` (the scenarios of :data:`exo.scenarios.SCENARIOS`)); ``duration`` overrides the scenario's only when given."""
    for key, named in (("reference", ref_key), ("disturbance", "disturbance")):
        if key in raw:
            raise ValidationError(f"{named}: give either scenario or {named}, not both")
    name = cfg["scenario"]
    if not isinstance(name, str):
        raise ValidationError(f"scenario: expected a name (str), got {name!r}")
    if name not in SCENARIO_RUNS:
        raise ValidationError(f"scenario: unknown name {name!r}; expected one of {', '.join(SCENARIO_RUNS)}")
    reference, disturbance, own_duration = SCENARIO_RUNS[name](nominal)
    return reference, disturbance, duration if "duration" in raw else own_duration


def _on_cluster(configs: Any, client: Any, workers: Any, chunk_size: Any, reduce: Any = None) -> list[Any]:
    """The configs run on a Dask cluster (:func:`exo.distributed.simulate_batch`), chunk by chunk;
    with ``reduce`` (one callable per config) each result is scored on its worker."""
    return distributed.simulate_batch(
        configs,
        client,
        prepare=prepare_all,
        run_local=simulate_batch,
        workers=workers,
        chunk_size=chunk_size,
        reduce=reduce,
    )


def prepare_all(configs: Any) -> list[tuple[tuple[Any, ...], ArmModel, Controller, dict[str, Any]]]:
    """Validates a list of config dicts; a bad one raises :class:`exo.ValidationError` naming its
    index and key (``configs[3]: dt: ...``)."""
    if isinstance(configs, (str, bytes, Mapping)) or not isinstance(configs, Sequence):
        raise ValidationError(f"configs: expected a list of dicts, got {type(configs).__name__}")
    prepared = []
    for i, raw in enumerate(configs):
        try:
            prepared.append(_prepare(raw))
        except ValidationError as e:
            raise type(e)(f"configs[{i}]: {e}") from None
    return prepared


def _batch_options(
    function: str, old: tuple[Any, ...], client: Any, workers: Any, chunk_size: Any
) -> tuple[Any, Any, Any]:
    """(client, workers, chunk_size) of a batch call, its old positional order (workers, client,
    chunk_size) filled in with a DeprecationWarning (:func:`exo._calling.old_positional`)."""
    kw = old_positional(
        function,
        old,
        ("workers", "client", "chunk_size"),
        {"client": client, "workers": workers, "chunk_size": chunk_size},
        stacklevel=4,
    )
    return kw["client"], kw["workers"], kw["chunk_size"]


def simulate_batch(
    configs: Sequence[Mapping[str, Any]],
    *old: Any,
    client: Any = None,
    workers: int | None = None,
    chunk_size: int | None = None,
) -> list[SimResult]:
    """Run one closed-loop simulation per config dict, in parallel, and return the results in order.

    Each config is a plain dict (picklable, easy to generate in a sweep); every key is optional
    (defaults in :data:`BATCH_KEYS`):

    * the arm: ``height`` (m), ``mass`` (kg) of the default arm, or ``params`` (a dict like
      :meth:`exo.ArmModel.params`, with optional ``joint_names``) — the controller's nominal model;
      ``mass_scale`` (> 0) makes the simulated plant ``nominal.with_mass_scale(mass_scale)``;
    * ``controller``: a name of :data:`exo.controllers.CONTROLLER_NAMES` (``"rbfnn_dob"``,
      ``"pid_paper"``, ``"pid_tuned"``, ``"computed_torque"``, and ``"pid"``, the tuned PID) and
      ``gains``, a dict of that controller's keyword arguments (e.g. ``{"lam": 100, "xi": 3}``;
      ``{"kp": 40.0, ...}`` for ``"pid_paper"`` replaces the paper's PID gains), or the name of a
      gain set (``"tuned"``, :mod:`exo.gain_sets`);
    * ``reference`` (called ``trajectory`` before: accepted for one release, with a
      DeprecationWarning): ``"periodic"`` (the paper's, for a 4-joint arm only), ``"within_limits"``
      or ``{"name": "within_limits", "fraction": ...}`` (:func:`exo.trajectory.within_limits` on
      the nominal arm: any joint count), ``{"name": "hold", "q": [...]}`` or
      ``{"name": "multisine", "offset": ..., "amplitude": ..., "frequency": ..., "phase": ...}``;
    * ``disturbance`` (``"paper"``, ``"none"`` or None), ``disturbance_scale``, ``duration`` (s),
      ``dt`` (s), ``substeps``, ``speed_bound`` (rad/s), ``q0``, ``qd0``: as in :func:`exo.simulate`;
    * ``scenario``: a name of :data:`SCENARIO_RUNS` (the scenarios of :data:`exo.scenarios.SCENARIOS`) instead of ``reference`` and
      ``disturbance`` (its reference and disturbance on the nominal model; its duration unless
      ``duration`` is given);
    * ``hardware``: None, ``"ideal"``, ``"typical"`` or a plain-data dict (``{"sensor": {"bits": 14},
      "estimator": {"name": "alpha_beta", "param": 400.0}, "actuator": {"delay": 1}}``, see
      :func:`exo.hardware.as_hardware`), and ``seed``, the seed of its noise;
    * ``hard_stops``: False (default), True or a dict ``{"step_fraction": ..., "damping_ratio": ...}``
      (see :class:`exo.HardStops`): end stops at the plant's position limits.
    * ``mode``: None (default: the paper's tracker), a rehabilitation mode's name
      (``"transparent"``, ``"impedance"``, ``"assist_as_needed"``, ``"tracking"``) or a dict with
      ``name`` and its parameters (``{"name": "impedance", "stiffness": 20.0, "damping": 2.0}``),
      :func:`exo.modes.make_mode`; rbfnn_dob on the default arm only (its device model).
    * ``coupled``: None (default: the lumped arm), True (the coupled plant of ``height`` and
      ``mass``: the device alone, the subject's arm and the published cuffs, docs/coupled.md), an
      :class:`exo.CoupledPlant`, or a dict of :data:`COUPLED_KEYS` (``misalignment``, ``tilt``
      as :class:`exo.CoupledPlant` takes them, ``cuff_stiffness`` and ``cuff_damping`` factors
      on the published cuffs); the result is then an :class:`exo.CoupledResult`, the
      ``disturbance`` the patient on the human joints (``"passive"`` unless given, ``"paper"``,
      ``"none"``/None), and ``params``, ``mass_scale``, ``scenario``, ``hardware`` and
      ``hard_stops`` are refused (:data:`COUPLED_FIXED`).

    Every config is validated before any run starts; a bad one raises
    :class:`exo.ValidationError` naming its index and key (``configs[3]: dt: ...``). The runs then
    go on ``workers`` threads (None: one per core) without the GIL. Each result equals
    ``exo.simulate`` of the same arguments exactly.

    With ``client`` (a ``dask.distributed.Client``) the configs are split into chunks and run on
    the cluster's workers instead (:func:`exo.distributed.simulate_batch`; ``workers`` is then the
    threads per chunk, ``chunk_size`` the configs per task, default about two tasks per worker);
    the results are the same, bit for bit, and in order.
    """
    client, workers, chunk_size = _batch_options("simulate_batch", old, client, workers, chunk_size)
    if client is not None:
        return _on_cluster(configs, client, workers, chunk_size)
    prepared = prepare_all(configs)
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1
    ):
        raise ValidationError(f"workers: expected None or an integer >= 1, got {workers!r}")
    # No more threads than runs (a huge count would not even fit the binding's integer).
    threads = None if workers is None else min(int(workers), max(len(prepared), 1))
    # Coupled configs (a dict of the binding's arguments) run on exo-sim's coupled batch, the
    # others on the run-time batch; each on the one pool, the results back in order.
    lumped = [i for i, p in enumerate(prepared) if not isinstance(p[0], dict)]
    pair = [i for i, p in enumerate(prepared) if isinstance(p[0], dict)]
    results: list[Any] = [None] * len(prepared)
    if lumped:
        outs = _core.simulate_batch([prepared[i][0] for i in lumped], threads)
        for i, out in zip(lumped, outs):
            args, plant, controller, meta = prepared[i]
            results[i] = SimResult.from_arrays(
                out, dt=args.dt, controller=controller.name, joint_names=plant.joint_names, meta=meta
            )
    if pair:
        try:
            outs = _core.simulate_coupled_batch([prepared[i][0] for i in pair], threads)
        except ValidationError as e:  # the binding counts the coupled configs only
            raise type(e)(_renumbered(str(e), pair)) from None
        for i, out in zip(pair, outs):
            kwargs, plant, controller, _ = prepared[i]
            results[i] = coupled.coupled_result(out, plant, controller, kwargs)
    return results


def _renumbered(message: str, indices: list[int]) -> str:
    """``message`` with a leading ``configs[k]`` of the k-th coupled config renamed to its index
    in the whole batch."""
    import re

    m = re.match(r"configs\[(\d+)\]", message)
    if m is None or int(m.group(1)) >= len(indices):
        return message
    return f"configs[{indices[int(m.group(1))]}]" + message[m.end() :]


def score_batch(
    configs: Sequence[Mapping[str, Any]],
    score: Callable[[SimResult], Any] | Sequence[Callable[[SimResult], Any]],
    *old: Any,
    client: Any = None,
    workers: int | None = None,
    chunk_size: int | None = None,
) -> list[Any]:
    """``[score(r) for r in simulate_batch(configs, ...)]``, with ``score`` run where the batch
    runs: with ``client`` on the Dask workers, so that only the scores cross the wire instead of
    every step of every result (what :func:`exo.tune` and :func:`exo.sweep` need). ``score`` is
    one picklable callable (e.g. :class:`exo.metrics.Scorer`) or one per config. The scores
    equal those of the local results, which equal Dask's bit for bit."""
    client, workers, chunk_size = _batch_options("score_batch", old, client, workers, chunk_size)
    if isinstance(configs, (str, bytes, Mapping)) or not isinstance(configs, Sequence):
        raise ValidationError(f"configs: expected a list of dicts, got {type(configs).__name__}")
    if callable(score):
        scorers = [score] * len(configs)
    elif isinstance(score, Sequence) and all(callable(f) for f in score):
        scorers = list(score)
        if len(scorers) != len(configs):
            raise ValidationError(
                f"score: expected one callable per config ({len(configs)}), got {len(scorers)}"
            )
    else:
        raise ValidationError(f"score: expected a callable or a list of callables, got {score!r}")
    if client is not None:
        return _on_cluster(configs, client, workers, chunk_size, reduce=scorers)
    return [f(r) for f, r in zip(scorers, simulate_batch(configs, workers=workers))]


@dataclass(frozen=True)
class MonteCarloSummary:
    """Seeds × plants of one config (:func:`monte_carlo`): ``runs`` in total, ``rms_mean`` and
    ``rms_std`` (per joint, rad: mean and standard deviation of the RMS tracking error over the
    runs that finished; NaN when none did), ``fraction_diverged`` (the share of runs that did not
    finish: diverged or a controller error), and every ``result`` (seed-major: for each seed,
    each mass scale)."""

    runs: int
    rms_mean: np.ndarray
    rms_std: np.ndarray
    fraction_diverged: float
    results: list[SimResult]

    def summary_dict(self) -> dict[str, Any]:
        """JSON-ready (NaN as None)."""
        fin = lambda a: [float(x) if math.isfinite(x) else None for x in a]  # noqa: E731
        return {
            "runs": self.runs,
            "rms_mean_rad": fin(self.rms_mean),
            "rms_std_rad": fin(self.rms_std),
            "fraction_diverged": self.fraction_diverged,
        }


def monte_carlo(
    config: Mapping[str, Any],
    seeds: Sequence[int],
    mass_scales: Sequence[float] = (1.0,),
    *old: Any,
    client: Any = None,
    workers: int | None = None,
) -> MonteCarloSummary:
    """A Monte Carlo study of one :func:`simulate_batch` config: every seed of ``seeds`` (the
    hardware noise) × every plant mass scale of ``mass_scales`` (the plant ``mass_scale`` times
    the config's), run in parallel — on ``client`` (a ``dask.distributed.Client``) when given,
    with ``workers`` threads, as :func:`simulate_batch` — and summarised
    (:class:`MonteCarloSummary`)."""
    workers = old_positional("monte_carlo", old, ("workers",), {"workers": workers})["workers"]
    if not isinstance(config, Mapping):
        raise ValidationError(
            f"config: expected a dict of simulate_batch parameters, got {type(config).__name__}"
        )
    if "seed" in config:
        raise ValidationError("config: seed: given by monte_carlo's seeds, leave it out of the config")
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Sequence) or not seeds:
        raise ValidationError(f"seeds: expected a non-empty list of integers, got {seeds!r}")
    if isinstance(mass_scales, (str, bytes)) or not isinstance(mass_scales, Sequence) or not mass_scales:
        raise ValidationError(f"mass_scales: expected a non-empty list of numbers > 0, got {mass_scales!r}")
    base = float(config.get("mass_scale", 1.0))
    configs = [
        {**config, "seed": check_seed(s), "mass_scale": base * positive("mass_scales", m)}
        for s in seeds
        for m in mass_scales
    ]
    results = simulate_batch(configs, client=client, workers=workers)
    done = [r for r in results if r.status not in UNFINISHED]
    joints = results[0].q.shape[1]
    if done:
        rms = np.array([r.rms_error() for r in done])
        mean, std = rms.mean(axis=0), rms.std(axis=0)
    else:
        mean = std = np.full(joints, math.nan)
    return MonteCarloSummary(
        runs=len(results),
        rms_mean=mean,
        rms_std=std,
        fraction_diverged=1.0 - len(done) / len(results),
        results=results,
    )
