"""Closed-loop simulation: a controller at period dt (zero-order hold) on a plant integrated by
RK4, with the actuator saturated at the plant's effort limits (docs/paper-notes.md, reading 7)."""

from __future__ import annotations

import inspect
import os
import tempfile
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _core
from ._validate import number, positive
from .controllers import Controller, make_controller
from .coupled import PAPER_DEFAULT, CoupledPlant, record_coupled, simulate_coupled
from .errors import RecordingWarning, ValidationError
from .hardware import as_hardware, check_seed
from .model import ArmModel
from .plant_limits import as_hard_stops
from .recording import McapRecorder, check_record_path, live_port, run_config
from .result import SimResult
from .stability import warn_if_unstable
from .trajectory import MAX_CHECK_SAMPLES, check_limits, check_samples, periodic_for

__all__ = ["simulate", "check_settings", "SimResult"]

Array = np.ndarray


#: Most RK4 substeps of the plant per control period :func:`simulate` accepts. Beyond a few tens
#: the integration error no longer changes; the bound keeps an absurd value (10**20) a
#: ValidationError instead of an overflow or a run that never ends.
MAX_SUBSTEPS: int = 10_000

#: Period of :func:`simulate`'s check of a trajectory reference against the plant's limits, s.
REFERENCE_CHECK_DT: float = 0.01

#: Most control steps of a run with a callable reference: it is sampled up front into three
#: (steps, n) float64 arrays, 24·n bytes a step, so this bound is ≈ 0.96 GB for the 4-joint arm
#: (2.8 h at 1 ms) and ≈ 1.9 GB for 8 joints.
MAX_CALLABLE_STEPS: int = 10_000_000


def _sample_callable(
    reference: Callable[[float], Any], n: int, dt: float, joints: int
) -> tuple[Array, Array, Array]:
    """The callable ``reference`` sampled at the ``n`` control steps of period ``dt``: three
    (n, joints) arrays, each of its returns checked (three finite (joints,) arrays)."""
    if n > MAX_CALLABLE_STEPS:
        raise ValidationError(
            f"duration: a callable reference is sampled up front, and duration / dt = {n} steps would "
            f"need {24 * joints * n / 1e9:.3g} GB; expected at most {MAX_CALLABLE_STEPS} steps "
            "(shorten the run or pass an exo.trajectory trajectory)"
        )
    q = np.empty((n, joints))
    qd = np.empty((n, joints))
    qdd = np.empty((n, joints))
    for k in range(n):
        t = k * dt
        out = reference(t)
        try:
            parts = [np.asarray(x, dtype=float) for x in out]
        except (TypeError, ValueError):
            parts = []
        if len(parts) != 3 or any(p.shape != (joints,) for p in parts):
            raise ValidationError(
                f"reference: a callable reference must return (q_d, qd_d, qdd_d), three arrays of shape "
                f"({joints},) (the plant's joints); "
                f"at t = {t} it returned {type(out).__name__} {out!r:.80}"
            )
        if not all(np.all(np.isfinite(p)) for p in parts):
            raise ValidationError(f"reference: the callable returned a non-finite value at t = {t}")
        q[k], qd[k], qdd[k] = parts
    return q, qd, qdd


def check_settings(
    *,
    duration: Any = 20.0,
    dt: Any = 1e-3,
    substeps: Any = 1,
    speed_bound: Any = 50.0,
    disturbance_scale: Any = 1.0,
) -> tuple[float, float, int, float, float]:
    """The run settings of :func:`simulate` (and of ``simulate_batch``'s configs), checked once
    where they enter, each error naming the argument: ``duration`` ≥ ``dt`` > 0 s, ``substeps``
    an integer from 1 to :data:`MAX_SUBSTEPS`, ``speed_bound`` > 0 rad/s, ``disturbance_scale`` finite. Returns them as
    ``(duration, dt, substeps, speed_bound, disturbance_scale)``."""
    dt = positive("dt", dt, unit="s")
    duration = positive("duration", duration, unit="s")
    if duration < dt:
        raise ValidationError(f"duration: expected duration >= dt = {dt} s, got {duration} s")
    if (
        isinstance(substeps, (bool, np.bool_))
        or not isinstance(substeps, (int, np.integer))
        or not 1 <= substeps <= MAX_SUBSTEPS
    ):
        raise ValidationError(f"substeps: expected an integer from 1 to {MAX_SUBSTEPS}, got {substeps!r}")
    speed_bound = positive("speed_bound", speed_bound, unit="rad/s")
    return duration, dt, int(substeps), speed_bound, number("disturbance_scale", disturbance_scale)


def core_run(
    plant: ArmModel,
    controller: Any,
    reference: Any,
    disturbance: Any,
    settings: tuple[float, float, int, float, float],
    initial: tuple[Any, Any],
    hardware: Any,
    seed: int,
    hard_stops: tuple[float, float] | None,
) -> _core.RunConfig:
    """The binding's config of one run from checked values (``settings`` as
    :func:`check_settings` returns them, ``initial`` = ``(q0, qd0)``): shared by
    :func:`simulate` and ``simulate_batch``."""
    duration, dt, substeps, speed_bound, scale = settings
    q0, qd0 = initial
    return _core.RunConfig(
        plant=plant._inner,
        controller=controller._inner if isinstance(controller, Controller) else controller,
        reference=reference,
        duration=duration,
        dt=dt,
        substeps=substeps,
        speed_bound=speed_bound,
        disturbance=disturbance,
        disturbance_scale=scale,
        q0=q0,
        qd0=qd0,
        hardware=None if hardware is None else hardware._inner,
        seed=seed,
        hard_stops=hard_stops,
    )


def _prepare(
    plant: ArmModel,
    controller: Any,
    reference: Any,
    duration: float,
    dt: float,
    disturbance: Any,
    substeps: int,
    *,
    disturbance_scale: float,
    speed_bound: float,
    q0: Any,
    qd0: Any,
    hardware: Any,
    seed: int,
    hard_stops: Any,
    check_reference: bool,
    stacklevel: int,
) -> _Prepared:
    """Every argument of :func:`simulate` but the recording's, checked once: the binding's run
    and what its result needs."""
    if not isinstance(plant, ArmModel):
        raise ValidationError(f"plant: expected an exo.ArmModel, got {type(plant).__name__}")
    duration, dt, substeps, speed_bound, scale = check_settings(
        duration=duration,
        dt=dt,
        substeps=substeps,
        speed_bound=speed_bound,
        disturbance_scale=disturbance_scale,
    )
    hw = as_hardware(hardware)
    seed = check_seed(seed)
    stops = as_hard_stops(hard_stops)
    if isinstance(controller, str):
        controller = make_controller(controller, plant)
    warn_if_unstable(controller, plant, dt, stacklevel=stacklevel)
    if reference is None:
        reference = periodic_for(
            plant,
            named="reference: the default, exo.trajectory.periodic(),",
            instead=f"pass one for {plant.n_joints} joints, e.g. exo.trajectory.within_limits(plant)",
        )
    if not isinstance(check_reference, bool):
        raise ValidationError(f"check_reference: expected True or False, got {check_reference!r}")
    n = round(duration / dt)
    if isinstance(reference, _core.Trajectory):
        ref_arg: Any = reference
    elif callable(reference):
        ref_arg = _sample_callable(reference, n, dt, plant.n_joints)
    else:
        raise ValidationError(
            f"reference: expected an exo.trajectory trajectory or a callable t -> (q_d, qd_d, qdd_d), "
            f"got {type(reference).__name__}"
        )
    if check_reference:
        if isinstance(ref_arg, _core.Trajectory):
            # A joint-count mismatch is refused by the run naming both counts, and a run past
            # MAX_CHECK_SAMPLES checks (> 27 h) by the bound of its record: both left to it.
            if ref_arg.n_joints == plant.n_joints and duration < REFERENCE_CHECK_DT * MAX_CHECK_SAMPLES:
                check_limits(ref_arg, plant, duration, dt=REFERENCE_CHECK_DT, what="reference")
        else:
            check_samples(np.arange(n) * dt, ref_arg[0], ref_arg[1], plant, what="reference")
    checked = (duration, dt, substeps, speed_bound, scale)
    run = core_run(plant, controller, ref_arg, disturbance, checked, (q0, qd0), hw, seed, stops)
    meta = {
        "duration": duration,
        "substeps": int(substeps),
        "disturbance": disturbance
        if isinstance(disturbance, str) or disturbance is None
        else getattr(disturbance, "name", "callable"),
        "disturbance_scale": scale,
        "speed_bound": speed_bound,
        "effort": [float(x) for x in plant.params()["effort"]],  # N·m, the plant's limits (figures)
        "hardware": hw,
        "seed": seed,
        "hard_stops": stops is not None,
    }
    name = getattr(controller, "name", type(controller).__name__)
    return _Prepared(run, plant, controller, reference, disturbance, checked, (q0, qd0), hw, seed, name, meta)


@dataclass(frozen=True)
class _Prepared:
    """One checked run (:func:`_prepare`)."""

    run: Any
    plant: ArmModel
    controller: Any
    reference: Any
    disturbance: Any
    settings: tuple[float, float, int, float, float]
    initial: tuple[Any, Any]
    hardware: Any
    seed: int
    name: str
    meta: dict[str, Any]

    def result(self, out: dict[str, Any], **meta: Any) -> SimResult:
        return SimResult.from_arrays(
            out,
            dt=self.settings[1],
            controller=self.name,
            joint_names=self.plant.joint_names,
            meta={**self.meta, **meta},
        )


def simulate(
    plant: ArmModel | CoupledPlant,
    controller: Any,
    reference: Any = None,
    duration: float = 20.0,
    dt: float = 1e-3,
    disturbance: Any = PAPER_DEFAULT,
    substeps: int = 1,
    *,
    disturbance_scale: float = 1.0,
    speed_bound: float = 50.0,
    q0: Any = None,
    qd0: Any = None,
    record: Any = None,
    hardware: Any = None,
    seed: int = 0,
    hard_stops: Any = False,
    live: Any = None,
    real_time: bool = False,
    check_reference: bool = True,
) -> SimResult:
    """Run ``controller`` on ``plant`` for ``duration`` s and return a :class:`SimResult`.

    Args:
        plant: the simulated arm (:class:`exo.ArmModel`); it may differ from the controller's
            nominal model (e.g. ``nominal.with_mass_scale(1.3)``).
        controller: an exo controller; or the name of a built-in one (``"rbfnn_dob"``,
            ``"pid"``, … as :func:`exo.make_controller` takes them), built on ``plant`` as its
            nominal model (to give it another model, pass ``exo.make_controller(name, nominal)``);
            or any object with ``step(t, q, qd, q_ref, qd_ref, qdd_ref, dt) -> (n,)`` (n the
            plant's joints) and ``reset()`` (run with the GIL, slower). It is reset first and
            keeps its final state.
        reference: an :mod:`exo.trajectory` trajectory (default: :func:`exo.trajectory.periodic`,
            the paper's, for a 4-joint plant only; for another arm pass one, e.g.
            :func:`exo.trajectory.within_limits`), or a callable ``t -> (q_d, qd_d, qdd_d)`` of
            three (n,) arrays, sampled at every control step.
        duration: simulated time, s (≥ dt); the run has round(duration / dt) steps.
        dt: control period, s (default 1 ms); the torque is held over each period.
        disturbance: ``"paper"`` (τ_h of eq. (73) and F_ext of eq. (74); 4-joint plants only),
            ``"none"``/``None``, or a callable ``f(t, q, qd) -> (n,)`` returning the net external
            torque τ_h − F_ext, N·m.
        substeps: RK4 steps of the plant per control period (≥ 1).
        disturbance_scale: factor on the disturbance (e.g. 3 for a stress test).
        speed_bound: rad/s; a joint faster than this ends the run as ``"diverged"``.
        q0, qd0: initial state (default: the reference at t = 0).
        record: a path: stream the run to this MCAP file (:mod:`exo.recording`; read it back with
            :func:`exo.read_mcap`), or an :class:`exo.McapRecorder` that has not logged yet (its
            metadata is kept). A path that cannot be written raises before the run.
        hardware: the encoders, velocity estimator and actuators between the plant and the
            controller (:mod:`exo.hardware`): None (none: exact state, torque applied at once),
            ``"ideal"``, ``"typical"``, an :class:`exo.Hardware` or its plain-data dict. With
            hardware the result also has ``q_measured``, ``qd_estimated`` and ``tau_commanded``
            (``tau`` is then the applied torque).
        seed: seed of the hardware's noise (an integer in [0, 2^64)): the same seed repeats a run
            bit for bit, another gives other noise.
        hard_stops: mechanical end stops at the plant's position limits (a stiff spring-damper,
            :class:`exo.HardStops`): False (default: none, the plant of eq. (1)), True (the
            defaults), an :class:`exo.HardStops` or a dict of its fields. With or without, the
            result's :attr:`~exo.SimResult.limit_violations` names every joint that left its range
            and :attr:`~exo.SimResult.left_range` says whether any did.
        live: serve the recording's channels live over Foxglove's WebSocket protocol on
            127.0.0.1 while the run goes on: True (port 8765) or a port (0: any free one). Without
            ``record`` the run is recorded to a temporary file, removed at the end. With an
            :class:`exo.McapRecorder`, give ``live=`` to the recorder instead.
        real_time: pace the run at the wall clock (with ``record`` or ``live``), so a live view
            shows it at the speed of the device.
        check_reference: refuse (:class:`exo.ValidationError`, naming the joint, the time and the
            value) a reference that leaves ``plant``'s position ranges or velocity limits over the
            run: a trajectory sampled every 10 ms (:func:`exo.trajectory.check_limits`), a callable
            at every control step (:func:`exo.trajectory.check_samples`; a trajectory over more
            than 10⁵ s is left to the bound of the run's record). False runs it anyway (to
            exercise the hard stops or the safety layer with a reference past a limit).

    A built-in controller whose gains are past the discrete-time stability limit of some joint
    of ``plant`` at ``dt`` (:func:`exo.check_stability`, margin < 1) raises an
    :class:`exo.StabilityWarning` naming the joints before the run (the run still happens).

    A recording that fails while the run goes on (a full disk) stops; the run goes on and its
    result is returned, with a warning (:class:`exo.RecordingWarning`) and
    ``meta["recording_error"]`` naming the cause.

    The loop runs in Rust without the GIL when the controller, the reference and the disturbance
    are built in.

    With an :class:`exo.CoupledPlant` as ``plant`` (the device alone, the subject's arm and the
    cuffs, ``docs/coupled.md``) the result is an :class:`exo.CoupledResult`: the controller
    (a name is built on ``plant.lumped``) drives the device, ``disturbance`` is the patient on the
    *human* joints (``"passive"`` when not given, ``"paper"``, ``"none"``/None or a callable
    ``f(t, q_h, qd_h) -> (7,)``), the reference an exo trajectory; ``record`` (a path) is
    written after the run with the human arm and the cuffs as extra channels
    (:func:`exo.coupled.record_coupled`); ``hardware``, ``hard_stops``, ``live`` and
    ``real_time`` are not available there yet.
    """
    if isinstance(plant, CoupledPlant):
        checked = check_settings(
            duration=duration,
            dt=dt,
            substeps=substeps,
            speed_bound=speed_bound,
            disturbance_scale=disturbance_scale,
        )
        if isinstance(controller, str):
            controller = make_controller(controller, plant.lumped)
        warn_if_unstable(controller, plant.lumped, checked[1], stacklevel=3)
        if record is not None and not isinstance(record, (str, os.PathLike)):
            raise ValidationError(
                f"record: expected a file path for an exo.CoupledPlant (written after the run), got {type(record).__name__}"
            )
        path = None if record is None else check_record_path("record", record)
        res = simulate_coupled(
            plant,
            controller,
            reference,
            checked,
            disturbance,
            q0,
            qd0,
            check_reference=check_reference,
            unsupported={
                "hardware": hardware,
                "hard_stops": hard_stops,
                "live": live,
                "real_time": real_time,
            },
        )
        if path is not None:
            record_coupled(res, path, plant)
        return res
    p = _prepare(
        plant,
        controller,
        reference,
        duration,
        dt,
        disturbance,
        substeps,
        disturbance_scale=disturbance_scale,
        speed_bound=speed_bound,
        q0=q0,
        qd0=qd0,
        hardware=hardware,
        seed=seed,
        hard_stops=hard_stops,
        check_reference=check_reference,
        stacklevel=4,
    )
    duration, dt, substeps, speed_bound, scale = p.settings
    plant, controller, hw = p.plant, p.controller, p.hardware
    port = live_port("live", live)
    if not isinstance(real_time, bool):
        raise ValidationError(f"real_time: expected True or False, got {real_time!r}")
    if isinstance(record, McapRecorder) and (port is not None or real_time):
        raise ValidationError("live, real_time: give them to the exo.McapRecorder passed as record")
    temporary = None
    if record is None and port is not None:
        fd, temporary = tempfile.mkstemp(prefix="exo-live-", suffix=".mcap")
        os.close(fd)
        record = temporary
    recorder = None
    if record is not None:
        rec = (
            record
            if isinstance(record, McapRecorder)
            # Checked here under the argument's own name ('record: ...', not the recorder's 'path').
            else McapRecorder(
                check_record_path("record", record), plant.joint_names, live=port, real_time=real_time
            )
        )
        if rec.closed or rec.steps:
            raise ValidationError(f"record: expected a path or an unused exo.McapRecorder, got {rec!r}")
        settings = {"duration": duration, "dt": dt, "substeps": int(substeps), "speed_bound": speed_bound}
        settings.update(disturbance_scale=scale, q0=p.initial[0], qd0=p.initial[1])
        if hw is not None:
            settings.update(hardware=hw._inner.params(), seed=p.seed)
        rec._inner.add_metadata(*run_config(plant, controller, p.reference, p.disturbance, settings))
        if plant.description is not None and not rec.has_description:
            rec._inner.set_description(plant.description)
        recorder = rec._inner
    try:
        out = _core.simulate(p.run, recorder)
    finally:
        if recorder is not None:
            recorder.close("error", "the run did not start")
        if temporary is not None:
            os.unlink(temporary)
    recording_error = out.pop("recording_error", None)
    if recording_error is not None:
        warnings.warn(
            f"{recording_error}; the recording stopped there, the run went on (its result is complete)",
            RecordingWarning,
            stacklevel=2,
        )
    extra = {"recording_error": recording_error} if recording_error is not None else {}
    return p.result(out, **extra)


#: The binding's refusal of a run that needs the GIL inside a batch (a Python controller or
#: disturbance callback): :func:`simulate_many` then runs one after the other.
_NEEDS_GIL = "a Python callback cannot run in a batch"


def simulate_many(runs: Sequence[Mapping[str, Any]], *, workers: int | None = None) -> list[SimResult]:
    """:func:`simulate` of each dict of its keyword arguments in ``runs`` (``plant``,
    ``controller``, ``reference``, … — not ``record``, ``live`` or ``real_time``), on ``workers``
    threads without the GIL (None: one per core), the results in order, each equal to
    :func:`simulate`'s bit for bit. Every run is checked before any starts (an error names
    ``runs[i]``). Unlike :func:`simulate` the controllers do not keep their final state, so one
    controller object can be in several runs. With a Python callback (a controller or a
    disturbance of your own) the runs go one after the other."""
    if isinstance(runs, (str, bytes, Mapping)) or not isinstance(runs, Sequence):
        raise ValidationError(
            f"runs: expected a list of dicts of simulate's arguments, got {type(runs).__name__}"
        )
    prepared = []
    for i, kw in enumerate(runs):
        if not isinstance(kw, Mapping):
            raise ValidationError(
                f"runs[{i}]: expected a dict of simulate's arguments, got {type(kw).__name__}"
            )
        bad = sorted(set(kw) & {"record", "live", "real_time"})
        if bad:
            raise ValidationError(f"runs[{i}]: {bad[0]}: not taken by simulate_many (use simulate)")
        args = {**_MANY_DEFAULTS, **kw}
        try:
            prepared.append(_prepare(**args, stacklevel=4))
        except ValidationError as e:
            raise ValidationError(f"runs[{i}]: {e}") from None
        except TypeError as e:
            raise ValidationError(f"runs[{i}]: {e}") from None
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int) or workers < 1):
        raise ValidationError(f"workers: expected None or an integer >= 1, got {workers!r}")
    threads = None if workers is None else min(workers, max(len(prepared), 1))
    try:
        outs = _core.simulate_batch([p.run for p in prepared], threads)
    except ValidationError as e:
        if _NEEDS_GIL not in str(e):
            raise
        outs = [_core.simulate(p.run, None) for p in prepared]
    return [p.result(out) for p, out in zip(prepared, outs)]


#: :func:`simulate`'s defaults (read from its signature: one source), for :func:`simulate_many`.
_MANY_DEFAULTS: dict[str, Any] = {
    k: v.default
    for k, v in inspect.signature(simulate).parameters.items()
    if v.default is not inspect.Parameter.empty and k not in ("record", "live", "real_time")
}
