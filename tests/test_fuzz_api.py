"""Fuzzing the public Python API (tracker issue 14 item 7, "no input ends the process").

Property: every call returns finite values (torques within the effort limit where the API
promises it) or raises an :class:`exo.ExoError` — never a PanicException, TypeError,
OverflowError, MemoryError or an abort. The budget is fixed (``max_examples``, derandomized)
so the file stays well under a minute on a loaded 2-core machine; ``EXO_FUZZ_PROFILE=ci``
selects the same fixed budget explicitly, ``=long`` a larger one for local hunting.

A case found failing gets a test here (a strict xfail with ``reason="binding: …"`` while the
fix is pending, removed with the fix); the binding-level ones of tracker issue 14 are fixed.
"""

from __future__ import annotations

import copy
import math
import os
import subprocess
import sys
import textwrap
import warnings
from typing import Any, Callable

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
import exo  # noqa: E402
from exo import trajectory  # noqa: E402
from hypothesis import HealthCheck, Phase, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

# "ci" (the default): a fixed, derandomized budget; no shrinking and one bug per test, so a
# strict xfail fails fast (shrinking the safety layer's sequences took 100 s). "long": a larger
# random budget with shrinking, to hunt and minimise new failures locally.
settings.register_profile(
    "ci",
    max_examples=200,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow],
    database=None,
    phases=[Phase.explicit, Phase.reuse, Phase.generate],
    report_multiple_bugs=False,
)
settings.register_profile("long", max_examples=2000, deadline=None, database=None)
settings.load_profile(os.environ.get("EXO_FUZZ_PROFILE", "ci"))

ARM = exo.ArmModel()
EFFORT = np.asarray(ARM.effort_limits, dtype=float)


def _outcome(call: Callable[..., Any], *args: Any) -> Any:
    """Run ``call(*args)``; return its value, or None if it raised an ExoError. Any other exception —
    including BaseExceptions such as pyo3's PanicException — fails the test with its type."""
    try:
        return call(*args)
    except exo.ExoError:
        return None
    except BaseException as e:  # noqa: BLE001 - the point is to see what escapes
        if isinstance(e, (KeyboardInterrupt, SystemExit)):
            raise
        raise AssertionError(f"non-exo exception {type(e).__module__}.{type(e).__name__}: {e}") from e


def _finite(value: Any) -> None:
    if value is None:
        return
    if isinstance(value, (tuple, list)):
        for v in value:
            _finite(v)
        return
    if isinstance(value, dict):
        for v in value.values():
            _finite(v)
        return
    arr = np.asarray(value)
    if arr.dtype.kind in "fc":
        assert np.all(np.isfinite(arr)), f"non-finite result {arr!r}"


def _torque(value: Any) -> None:
    if value is None:
        return
    tau = np.asarray(value, dtype=float)
    assert tau.shape == (4,), tau.shape
    assert np.all(np.isfinite(tau)), tau
    assert np.all(np.abs(tau) <= EFFORT * (1 + 1e-12)), f"torque {tau} beyond the effort limits {EFFORT}"


# --- strategies ------------------------------------------------------------------------------
# ``numbers``: every kind of real number (floats incl. ±inf/nan and extremes, ints, numpy scalars,
# 0-d arrays); the API converts or refuses these today. ``odd``: values that are not real numbers
# (bool, None, str, complex, object, an int beyond float range); the binding refuses them with a
# ValidationError naming the argument.

numbers = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(min_value=-10.0, max_value=10.0),
    st.integers(min_value=-(10**30), max_value=10**30),
    st.sampled_from(
        [1e308, -1e308, 1e-300, -0.0, np.float64(1e308), np.float32(0.5), np.int64(3), np.array(0.25)]
    ),
)
ODD = [True, None, "x", "1.0", 1 + 2j, np.bool_(True), np.array(1 + 1j), object(), 10**400]
anything = st.one_of(numbers, st.sampled_from(ODD))
times = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-100.0, 100.0))

# Plausible readings (mostly), arbitrary float ones, wrong shapes and non-arrays.
plausible_vec = st.lists(st.floats(-2.0, 2.0), min_size=4, max_size=4).map(np.array)
float_vec = st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=0, max_size=6)
WRONG_SHAPES = [np.zeros(3), np.zeros((4, 1)), np.zeros((2, 4)), "abcd", None, [None] * 4, [[0.0]] * 4]
float_vectors = st.one_of(plausible_vec, plausible_vec, float_vec, st.sampled_from(WRONG_SHAPES), numbers)
# Arrays of the wrong kind: bool, complex, object (refusing them is the binding's job).
ODD_ARRAYS = [
    np.array([True, False, True, True]),
    np.zeros(4) + 0.5j,
    np.array([0.1, 0.2, 0.3, 0.4], dtype=object),
    [True, False, True, False],
]
vectors = st.one_of(float_vectors, st.sampled_from(ODD_ARRAYS), st.sampled_from(ODD))


# Each fuzz test below runs twice: over real numbers and float arrays ("numbers"), and over
# anything ("anything": also bool/complex/object arrays and non-numbers, refused).
KINDS = ["numbers", "anything"]
VECTORS = {"numbers": float_vectors, "anything": vectors}
SCALARS = {"numbers": numbers, "anything": anything}


# --- ArmModel ---------------------------------------------------------------------------------


@given(height=anything, mass=anything)
def test_arm_model_construction(height: Any, mass: Any) -> None:
    """The Python front end validates height and mass: anything at all is a model or an ExoError."""
    arm = _outcome(lambda: exo.ArmModel(height, mass))
    if arm is not None:
        _finite(arm.effort_limits)
        _finite(arm.gravity(np.zeros(4)))


@given(scale=anything)
def test_arm_model_mass_scale(scale: Any) -> None:
    scaled = _outcome(lambda: ARM.with_mass_scale(scale))
    if scaled is not None:
        _finite(scaled.gravity(np.zeros(4)))


@pytest.mark.parametrize("kind", KINDS)
@given(data=st.data())
def test_arm_model_dynamics(kind: str, data: st.DataObject) -> None:
    q, qd, x = (data.draw(VECTORS[kind]) for _ in range(3))
    for call in (
        lambda: ARM.mass_matrix(q),
        lambda: ARM.gravity(q),
        lambda: ARM.coriolis(q, qd),
        lambda: ARM.coriolis_matrix(q, qd),
        lambda: ARM.friction(qd),
        lambda: ARM.inverse_dynamics(q, qd, x),
        lambda: ARM.forward_dynamics(q, qd, x),
        lambda: ARM.kinetic_energy(q, qd),
        lambda: ARM.potential_energy(q),
        lambda: ARM.link_poses(q),
    ):
        _finite(_outcome(call))
    if kind == "anything":
        _refused_odd_arrays(lambda v: ARM.gravity(v))


@pytest.mark.parametrize(
    "call",
    [
        lambda: ARM.forward_dynamics(np.zeros(4), np.zeros(4), np.full(4, 1e308)),
        lambda: ARM.inverse_dynamics(np.zeros(4), np.zeros(4), np.full(4, 1e308)),
        lambda: ARM.forward_dynamics(
            np.array([0.0, 0.0, 0.0, 5.6e154]), np.array([0.0, 0.0, 0.0, 5.6e154]), np.zeros(4)
        ),
    ],
    ids=["forward_dynamics(tau=1e308)", "inverse_dynamics(qdd=1e308)", "forward_dynamics(q=qd=5.6e154)"],
)
def test_arm_model_dynamics_huge_finite_inputs(call: Callable[[], Any]) -> None:
    """Found by the long profile: finite inputs, NaN out."""
    _finite(_outcome(call))


def _refused_odd_arrays(call: Callable[[Any], Any]) -> None:
    """A bool, complex or object array as a reading is refused (not converted to 0/1 rad or
    truncated to its real part)."""
    for v in ODD_ARRAYS:
        with pytest.raises(exo.ValidationError):
            call(v)


# --- controllers and the safety layer -----------------------------------------------------------

CONTROLLERS: dict[str, Callable[[], exo.Controller]] = {
    "rbfnn_dob": lambda: exo.RbfnnDobController(ARM),
    "pid_tuned": lambda: exo.PidController.tuned(ARM),
    "computed_torque": lambda: exo.ComputedTorqueController(ARM),
}


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("name", sorted(CONTROLLERS))
@given(data=st.data())
def test_controller_step(name: str, kind: str, data: st.DataObject) -> None:
    ctrl = CONTROLLERS[name]()
    vec, num = VECTORS[kind], SCALARS[kind]
    t = data.draw(st.one_of(times, num))
    q, qd, q_ref = data.draw(vec), data.draw(vec), data.draw(vec)
    dt = data.draw(st.one_of(st.just(1e-3), num))
    for _ in range(2):
        tau = _outcome(lambda: ctrl.step(t, q, qd, q_ref, np.zeros(4), np.zeros(4), dt))
        _finite(tau)
        if name == "rbfnn_dob":  # saturate=True by default: clamped at the nominal effort limits
            _torque(tau)
    ctrl.reset()
    if kind == "anything":
        z = np.zeros(4)
        _refused_odd_arrays(lambda v: ctrl.step(0.0, v, z, z, z, z, 1e-3))


@pytest.mark.parametrize("kind", KINDS)
@given(data=st.data())
def test_safety_layer_sequences(kind: str, data: st.DataObject) -> None:
    """Any sequence of step / step_timed / clear_fault / reset on any inputs: torque finite and
    within the effort limits, or an ExoError."""
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM)
    vec, num = VECTORS[kind], SCALARS[kind]
    ops = data.draw(st.lists(st.sampled_from(["step", "timed", "clear", "reset"]), min_size=1, max_size=6))
    z = np.zeros(4)
    for op in ops:
        t = data.draw(st.one_of(times, num))
        q, qd, q_ref = data.draw(vec), data.draw(vec), data.draw(vec)
        dt = data.draw(st.one_of(st.just(1e-3), num))
        if op == "step":
            _torque(_outcome(layer.step, t, q, qd, q_ref, z, z, dt))
        elif op == "timed":
            cycle_time = data.draw(st.one_of(st.just(1e-4), times, num))
            _torque(_outcome(layer.step_timed, t, q, qd, q_ref, z, z, dt, cycle_time))
        elif op == "clear":
            _outcome(layer.clear_fault)
        else:
            _outcome(layer.reset)
        fault = _outcome(lambda: layer.fault)  # its "value" is the offending reading: may be inf
        assert fault is None or isinstance(fault["check"], str), fault
    if kind == "anything":
        _refused_odd_arrays(lambda v: layer.step(0.0, v, z, z, z, z, 1e-3))


@pytest.mark.parametrize("cycle_time", ["x", None, 1 + 1j, 10**400, True, np.bool_(True)], ids=repr)
def test_safety_layer_step_timed_refuses_a_non_number_cycle_time(cycle_time: Any) -> None:
    layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM)
    q = np.array(trajectory.periodic().sample(0.0)[0])
    with pytest.raises(exo.ValidationError, match="cycle_time"):
        layer.step_timed(0.0, q, np.zeros(4), q, np.zeros(4), np.zeros(4), 1e-3, cycle_time)


def test_controller_step_refuses_non_numbers_as_time() -> None:
    ctrl = exo.RbfnnDobController(ARM)
    q = np.zeros(4)
    for t, dt in (("0", 1e-3), (0.0, None), (None, 1e-3), (0.0, "x")):
        with pytest.raises(exo.ValidationError):
            ctrl.step(t, q, q, q, q, q, dt)


def test_bool_arrays_are_refused_as_readings() -> None:
    ctrl = exo.RbfnnDobController(ARM)
    q = np.array([True, False, True, True])
    z = np.zeros(4)
    with pytest.raises(exo.ValidationError, match="q"):
        ctrl.step(0.0, q, z, z, z, z, 1e-3)


def test_complex_arrays_are_refused_as_readings() -> None:
    ctrl = exo.RbfnnDobController(ARM)
    z = np.zeros(4)
    with pytest.raises(exo.ValidationError, match="q"):
        ctrl.step(0.0, z + 1j, z, z, z, z, 1e-3)


def test_complex_lists_are_refused_without_a_cast() -> None:
    """Entry points whose joint count comes from the argument (hold, multisine) read its dtype first:
    a list of complex numbers is refused as complex, not cast to real with a ComplexWarning."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(exo.ValidationError, match="complex"):
            exo.trajectory.hold([1 + 1j, 0.0, 0.0, 0.0])
        with pytest.raises(exo.ValidationError, match="complex"):
            exo.trajectory.multisine(np.zeros(2), [[1j], [0.1]], [[0.5], [0.5]], [[0.0], [0.0]])


def test_object_arrays_are_refused_as_readings() -> None:
    ctrl = exo.RbfnnDobController(ARM)
    z = np.zeros(4)
    with pytest.raises(exo.ValidationError, match="q"):
        ctrl.step(0.0, np.array([0.1, 0.2, 0.3, 0.4], dtype=object), z, z, z, z, 1e-3)


@pytest.mark.parametrize("how", [copy.copy, copy.deepcopy], ids=["copy", "deepcopy"])
@pytest.mark.parametrize(
    "make", [lambda: exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM), CONTROLLERS["pid_tuned"]]
)
def test_copies_are_full_or_refused(how: Callable[[Any], Any], make: Callable[[], Any]) -> None:
    """copy.copy used to share the Rust state between the copy and the original."""
    ctrl = make()
    try:
        other = how(ctrl)
    except exo.ValidationError as e:
        assert "copy" in str(e)
        return  # refusing copies is allowed
    assert other._inner is not ctrl._inner
    if not isinstance(ctrl, exo.SafetyLayer):
        return
    layer = ctrl
    z = np.zeros(4)
    other.step(0.0, np.full(4, math.nan), z, z, z, z, 1e-3)  # latches a fault in the copy
    assert other.fault is not None
    assert layer.fault is None, "the original latched the copy's fault: they share one state"


# --- trajectories -----------------------------------------------------------------------------

TRAJECTORIES: dict[str, Callable[[], Any]] = {
    "periodic": trajectory.periodic,
    "multisine": lambda: trajectory.multisine(np.zeros(4), np.full((4, 1), 0.3), np.full((4, 1), 1e6)),
    "hold": lambda: trajectory.hold(np.zeros(4)),
    "min_jerk": lambda: trajectory.min_jerk(np.zeros(4), np.ones(4), 0.0, 2.0),
    "via_points": lambda: trajectory.via_points(
        [0.0, 1.0, 3.0], np.array([np.zeros(4), np.ones(4), np.zeros(4)])
    ),
    "sampled": lambda: trajectory.sampled(
        [0.0, 1.0], np.array([np.zeros(4), np.ones(4)]), np.zeros((2, 4)), np.zeros((2, 4))
    ),
}

EXTREME_TIMES = [1e308, -1e308, math.inf, -math.inf, math.nan, 1e-300, 4.5e15, np.float64(1e308)]


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
@pytest.mark.parametrize("t", EXTREME_TIMES, ids=repr)
def test_trajectory_is_finite_at_extreme_times(name: str, t: float) -> None:
    """Finite at any float t (the periodic reference gave NaN at 1e308 before the phase reduction)."""
    _finite(_outcome(lambda: TRAJECTORIES[name]().sample(t)))


@pytest.mark.parametrize("name", sorted(TRAJECTORIES))
@given(t=times)
def test_trajectory_sample_any_float(name: str, t: float) -> None:
    _finite(_outcome(lambda: TRAJECTORIES[name]().sample(t)))


@pytest.mark.parametrize("t", ["x", None, 1 + 1j, 10**400, True], ids=repr)
def test_trajectory_sample_refuses_non_numbers(t: Any) -> None:
    with pytest.raises(exo.ValidationError, match="t"):
        trajectory.periodic().sample(t)


# --- constructors -----------------------------------------------------------------------------

ARGS = st.one_of(
    float_vectors, anything, st.sampled_from(ODD_ARRAYS), st.sampled_from([np.zeros((4, 1)), [0.0, 1.0]])
)
CONSTRUCTORS: dict[str, Callable[[Any], Any]] = {
    "multisine.offset": lambda v: trajectory.multisine(v, np.full((4, 1), 0.1), np.full((4, 1), 0.2)),
    "multisine.amplitude": lambda v: trajectory.multisine(np.zeros(4), v, np.full((4, 1), 0.2)),
    "multisine.frequency": lambda v: trajectory.multisine(np.zeros(4), np.full((4, 1), 0.1), v),
    "multisine.phase": lambda v: trajectory.multisine(
        np.zeros(4), np.full((4, 1), 0.1), np.full((4, 1), 0.2), v
    ),
    "hold": lambda v: trajectory.hold(v),
    "min_jerk.q1": lambda v: trajectory.min_jerk(np.zeros(4), v),
    "min_jerk.t0": lambda v: trajectory.min_jerk(np.zeros(4), np.ones(4), v),
    "min_jerk.duration": lambda v: trajectory.min_jerk(np.zeros(4), np.ones(4), 0.0, v),
    "via_points.times": lambda v: trajectory.via_points(v, np.zeros((2, 4))),
    "via_points.positions": lambda v: trajectory.via_points([0.0, 1.0], v),
    "sampled.times": lambda v: trajectory.sampled(v, np.zeros((2, 4)), np.zeros((2, 4)), np.zeros((2, 4))),
    "sampled.q": lambda v: trajectory.sampled([0.0, 1.0], v, np.zeros((2, 4)), np.zeros((2, 4))),
    "check_limits.duration": lambda v: trajectory.check_limits(trajectory.periodic(), ARM, duration=v),
    "rbfnn_dob.lam": lambda v: exo.RbfnnDobController(ARM, lam=v),
    "rbfnn_dob.sigma": lambda v: exo.RbfnnDobController(ARM, sigma=v),
    "rbfnn_dob.widths": lambda v: exo.RbfnnDobController(ARM, widths=v),
    "rbfnn_dob.inputs": lambda v: exo.RbfnnDobController(ARM, inputs=v),
    "rbfnn_dob.weight_bound": lambda v: exo.RbfnnDobController(ARM, weight_bound=v),
    "pid.kp": lambda v: exo.PidController(ARM, kp=v),
    "pid.tuned.q0": lambda v: exo.PidController.tuned(ARM, q0=v),
    "pid.tuned.omega": lambda v: exo.PidController.tuned(ARM, omega=v),
    "computed_torque.omega": lambda v: exo.ComputedTorqueController(ARM, omega=v),
    "computed_torque.kp": lambda v: exo.ComputedTorqueController(ARM, kp=v),
    "make_controller": lambda v: exo.make_controller(v, ARM),
    "safety_layer.deadline": lambda v: exo.SafetyLayer(exo.PidController(ARM), ARM, deadline=v),
}


@pytest.mark.parametrize("name", sorted(CONSTRUCTORS))
@given(value=ARGS)
@settings(max_examples=30)
def test_constructors(name: str, value: Any) -> None:
    """Every constructor argument, anything at all: an object or an ExoError (via_points with a
    complex or huge-int time, check_limits(duration=1e308) and ComputedTorqueController(omega=1e308)
    raised TypeError / OverflowError before)."""
    _outcome(CONSTRUCTORS[name], value)


# --- simulate ---------------------------------------------------------------------------------

SHORT = dict(duration=0.01, dt=1e-3)


@given(
    duration=st.one_of(st.floats(1e-3, 0.02), anything.filter(lambda x: not _huge(x))),
    dt=st.one_of(st.just(1e-3), anything.filter(lambda x: not _tiny(x))),
    substeps=st.one_of(st.just(1), anything),
)
@settings(max_examples=40)
def test_simulate_settings(duration: Any, dt: Any, substeps: Any) -> None:
    """Settings that cannot make a huge run (the huge ones are below, one by one)."""
    out = _outcome(lambda: exo.simulate(ARM, "pid", duration=duration, dt=dt, substeps=substeps))
    if out is not None:
        _finite(out.tau)


def _num(x: Any) -> float | None:
    try:
        return abs(float(x))
    except Exception:  # noqa: BLE001 - anything not a number is not huge
        return None


def _huge(x: Any) -> bool:
    v = _num(x)
    return v is not None and v > 0.05 and not isinstance(x, (bool, np.bool_))


def _tiny(x: Any) -> bool:
    v = _num(x)
    return v is not None and 0 < v < 1e-4


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(substeps=10**20),
        dict(substeps=True),
        dict(substeps=np.int64(2**62)),
        dict(substeps=2.0),
        dict(duration="1"),
        dict(duration=None),
        dict(duration=1 + 0j),
        dict(duration=True),
        dict(dt=np.array([1e-3])),
        dict(duration=np.float64(0.01), dt=np.float32(1e-3)),
        dict(duration=np.array(0.01)),
    ],
    ids=repr,
)
def test_simulate_odd_settings(kwargs: dict[str, Any]) -> None:
    args = {**SHORT, **kwargs}
    out = _outcome(lambda: exo.simulate(ARM, "pid", **args))
    if out is not None:
        _finite(out.tau)


@pytest.mark.parametrize(
    "q0",
    [
        np.array([True, False, True, False]),
        np.zeros(4) + 1j,
        np.array([0.1, 0.2, 0.3, 0.4], dtype=object),
        np.zeros(3),
        "q0",
    ],
    ids=["bool", "complex", "object", "short", "str"],
)
def test_simulate_odd_initial_state(q0: Any) -> None:
    try:
        exo.simulate(ARM, "pid", q0=q0, **SHORT)
    except exo.ValidationError:
        return
    raise AssertionError(f"q0={q0!r} accepted")


def test_simulate_callable_reference_refuses_a_huge_run_up_front() -> None:
    """The pure-Python path samples a callable reference up front: a huge run is refused with the
    memory it would need, before anything is allocated or called."""
    calls = []

    def ref(t: float) -> Any:
        calls.append(t)
        return np.zeros(4), np.zeros(4), np.zeros(4)

    with pytest.raises(exo.ValidationError, match=r"duration: .* GB"):
        exo.simulate(ARM, "pid", ref, duration=1e9, dt=1e-3)
    assert calls == []


def _in_subprocess(body: str) -> subprocess.CompletedProcess[str]:
    """Run ``body`` in a fresh interpreter with its address space capped at 2 GiB, so a run that
    tries to allocate its whole record up front fails there instead of taking the machine."""
    code = textwrap.dedent(
        """
        import resource, sys
        resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))
        import exo
        arm = exo.ArmModel()
        try:
        {body}
        except exo.ExoError as e:
            print("exo-error", type(e).__name__, e)
            sys.exit(0)
        except BaseException as e:
            print("escaped", type(e).__module__, type(e).__name__, e)
            sys.exit(3)
        print("returned")
        """
    ).replace("{body}", textwrap.indent(textwrap.dedent(body), "    "))
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


HUGE_RUNS = {
    "duration=1e9": "exo.simulate(arm, 'pid', duration=1e9, dt=1e-3)",
    "duration=1e300": "exo.simulate(arm, 'pid', duration=1e300, dt=1e-3)",
    "dt=1e-300": "exo.simulate(arm, 'pid', duration=1.0, dt=1e-300)",
}


@pytest.mark.parametrize("case", sorted(HUGE_RUNS))
def test_simulate_huge_runs_are_refused_not_fatal(case: str) -> None:
    done = _in_subprocess(HUGE_RUNS[case])
    assert done.returncode == 0 and done.stdout.startswith("exo-error"), (
        f"rc={done.returncode} stdout={done.stdout[-300:]!r} stderr={done.stderr[-300:]!r}"
    )


def test_record_bound_is_named_in_the_refusal() -> None:
    """The bound of a run's record (exo._core.MAX_RECORD_BYTES, 4 GiB): a run past it is refused
    in-process before anything is allocated, the message naming duration / dt and the GB."""
    assert exo._core.MAX_RECORD_BYTES == 4 << 30
    with pytest.raises(
        exo.ValidationError,
        match=r"duration: duration / dt = 1e9 s / 0.001 s = 1e12 steps, .* GB of record; expected at most 4 GiB",
    ):
        exo.simulate(ARM, "pid", duration=1e9, dt=1e-3)
    # A batch holds every run's record at once: the sum is bounded too (each run alone fits).
    with pytest.raises(exo.ValidationError, match="records together"):
        exo.simulate_batch([{"duration": 3e3, "dt": 1e-3, "controller": "pid_tuned"}] * 10)


# --- hardware (tracker issue 31 item 7) -------------------------------------------------------

HARDWARE_FIELDS: dict[str, Callable[[Any], Any]] = {
    "sensor.bits": lambda v: exo.Hardware(sensor=exo.Sensor(bits=v)),
    "sensor.resolution": lambda v: exo.Hardware(sensor=exo.Sensor(resolution=v)),
    "sensor.noise": lambda v: exo.Hardware(sensor=exo.Sensor(noise=v)),
    "sensor.offset": lambda v: exo.Hardware(sensor=exo.Sensor(offset=v)),
    "sensor.dropout": lambda v: exo.Hardware(sensor=exo.Sensor(dropout=v)),
    "sensor.delay": lambda v: exo.Hardware(sensor=exo.Sensor(delay=v)),
    "estimator.name": lambda v: exo.Hardware(estimator=exo.hardware.Estimator(v, 100.0)),
    "estimator.param": lambda v: exo.Hardware(estimator=exo.hardware.low_pass(v)),
    "levant.param": lambda v: exo.Hardware(estimator=exo.hardware.levant(v)),
    "actuator.delay": lambda v: exo.Hardware(actuator=exo.Actuator(delay=v)),
    "actuator.current_loop_hz": lambda v: exo.Hardware(actuator=exo.Actuator(current_loop_hz=v)),
    "actuator.torque_resolution": lambda v: exo.Hardware(actuator=exo.Actuator(torque_resolution=v)),
    "actuator.torque_noise": lambda v: exo.Hardware(actuator=exo.Actuator(torque_noise=v)),
    "as_hardware": lambda v: exo.hardware.as_hardware(v),
    "as_hardware.sensor": lambda v: exo.hardware.as_hardware({"sensor": v}),
    "as_hardware.actuator": lambda v: exo.hardware.as_hardware({"actuator": {"torque_noise": v}}),
    "core.torque_noise": lambda v: exo._core.Hardware(torque_noise=v),
    "core.sensor_resolution": lambda v: exo._core.Hardware(sensor_resolution=v),
    "core.estimator": lambda v: exo._core.Hardware(estimator=v, estimator_param=100.0),
}
HARDWARE_ARGS = st.one_of(ARGS, st.sampled_from([np.zeros(4), np.zeros((2, 2)), np.zeros(1), [0.1] * 4, {}]))


@pytest.mark.parametrize("name", sorted(HARDWARE_FIELDS))
@given(value=HARDWARE_ARGS)
@settings(max_examples=30)
def test_hardware(name: str, value: Any) -> None:
    """Every hardware setting, anything at all: exo.Hardware or an ExoError (an array given for a
    scalar setting raised numpy's TypeError before: 310 of 9,547 calls of issue 31's fuzzing)."""
    _outcome(HARDWARE_FIELDS[name], value)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"actuator": exo.Actuator(torque_noise=np.zeros(4))},
        {"actuator": exo.Actuator(current_loop_hz=np.zeros(4))},
        {"sensor": exo.Sensor(noise=np.zeros(4))},
        {"sensor": exo.Sensor(resolution=np.zeros(4))},
        {"estimator": exo.hardware.low_pass(np.zeros(4))},
    ],
    ids=["torque_noise", "current_loop_hz", "noise", "resolution", "low_pass"],
)
def test_hardware_array_for_a_scalar_is_named(kwargs: dict[str, Any]) -> None:
    field = next(iter(kwargs))
    with pytest.raises(
        exo.ValidationError, match=rf"{field}\.\w+: expected a number.* got ndarray of shape \(4,\)"
    ):
        exo.Hardware(**kwargs)


def test_core_hardware_array_for_a_scalar_is_named() -> None:
    with pytest.raises(
        exo.ValidationError, match=r"torque_noise: expected a number in N·m, got ndarray of shape \(4,\)"
    ):
        exo._core.Hardware(torque_noise=np.zeros(4))


# --- trajectories that would sample to NaN are refused (issue 31 item 7) ----------------------


@pytest.mark.parametrize(
    "make",
    [
        lambda: trajectory.min_jerk(np.zeros(4), np.ones(4), 0.0, 1e-300),
        lambda: trajectory.min_jerk(np.zeros(4), np.zeros(4), 0.0, 1e-300),
        lambda: trajectory.min_jerk(np.zeros(4), np.full(4, 1e300), 0.0, 1e-10),
        lambda: trajectory.min_jerk(np.full(4, -1e308), np.full(4, 1e308), 0.0, 1.0),
        lambda: trajectory.multisine(np.zeros(4), np.full((4, 2), 1e308), np.full((4, 2), 0.2)),
        lambda: trajectory.multisine(np.zeros(4), np.full((4, 1), 1.0), np.full((4, 1), 1e300)),
        lambda: trajectory.multisine(np.full(4, 1e308), np.full((4, 1), 1e308), np.full((4, 1), 0.1)),
        lambda: trajectory.sampled(
            [0.0, 1.0], np.array([np.full(4, -1e308), np.full(4, 1e308)]), np.zeros((2, 4)), np.zeros((2, 4))
        ),
        lambda: trajectory.sampled([0.0, 1.0], np.zeros((2, 4)), np.full((2, 4), 1e308), np.zeros((2, 4))),
        lambda: trajectory.sampled(
            [0.0, 1e-300], np.array([np.zeros(4), np.ones(4)]), np.zeros((2, 4)), np.zeros((2, 4))
        ),
        lambda: trajectory.via_points([0.0, 1.0], np.array([np.full(4, -1e308), np.full(4, 1e308)])),
        lambda: trajectory.via_points([0.0, 1e-300], np.array([np.zeros(4), np.ones(4)])),
    ],
    ids=[
        "min_jerk-1e-300",
        "min_jerk-still-1e-300",
        "min_jerk-steep",
        "min_jerk-span",
        "multisine-amp",
        "multisine-freq",
        "multisine-offset",
        "sampled-span",
        "sampled-qd",
        "sampled-1e-300",
        "via_points-span",
        "via_points-1e-300",
    ],
)
def test_trajectories_that_would_sample_nan_are_refused(make: Callable[[], Any]) -> None:
    with pytest.raises(exo.ValidationError, match="overflows the float range"):
        make()


@given(
    amplitude=st.floats(0.0, 1e308),
    frequency=st.floats(0.0, 1e308),
    duration=st.floats(1e-320, 1e3),
    span=st.floats(-1e308, 1e308),
    t=times,
)
@settings(max_examples=200)
def test_trajectories_built_never_sample_nan(
    amplitude: float, frequency: float, duration: float, span: float, t: float
) -> None:
    """What the constructors accept samples finite at every time: min_jerk, via_points and
    sampled at any duration and distance (sampled with any velocity and acceleration), multisine
    at any amplitude and frequency."""
    two = np.array([np.zeros(4), np.full(4, span)])
    for make in (
        lambda: trajectory.min_jerk(np.zeros(4), np.full(4, span), 0.0, duration),
        lambda: trajectory.multisine(np.zeros(4), np.full((4, 2), amplitude), np.full((4, 2), frequency)),
        lambda: trajectory.via_points([0.0, duration], two),
        lambda: trajectory.sampled(
            [0.0, duration], two, np.full((2, 4), amplitude), np.full((2, 4), frequency)
        ),
    ):
        traj = _outcome(make)
        if traj is not None:
            for tt in (t, 0.5 * duration, 0.25 * duration):
                _finite(_outcome(traj.sample, tt))


# --- from_csv (issue 31 item 5) ---------------------------------------------------------------

CSV_PIECES = st.sampled_from(
    [
        "t",
        "time",
        "SR",
        "SP",
        "EP",
        "WY",
        ",",
        ";",
        "\t",
        "\n",
        "\r\n",
        "0",
        "1",
        "-2.5",
        "1e308",
        "1e-300",
        "nan",
        "inf",
        "1e5",
        "1e9",
        '"',
        '"a,b"',
        " ",
        "\ufeff",
        "x",
        ",,",
        "0,5",
        "\x00",
        "é",
    ]
)
csv_text = st.one_of(
    st.lists(CSV_PIECES, max_size=60).map("".join),
    st.lists(
        st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=5, max_size=5), max_size=5
    ).map(lambda rows: "t,SR,SP,EP,WY\n" + "".join(",".join(repr(v) for v in r) + "\n" for r in rows)),
    st.binary(max_size=200),
)


@given(
    text=csv_text,
    rate=st.one_of(st.just(1000.0), anything),
    degrees=st.one_of(st.just(False), st.sampled_from([True, None, 1, "x"])),
    columns=st.one_of(
        st.none(), st.sampled_from([["SR"], ["SR", "SR"], ["t"], "SR", [1, 2], [None], [], ["x"] * 9])
    ),
    time_column=st.one_of(st.none(), st.sampled_from(["t", "time", "SR", 1, ""])),
)
@settings(max_examples=300)
def test_from_csv(
    text: str | bytes, rate: Any, degrees: Any, columns: Any, time_column: Any, tmp_path_factory: Any
) -> None:
    """Any CSV text and any arguments: a trajectory that samples finite, or an ExoError (a huge
    span, a 1e308 time or a huge field raised MemoryError / OverflowError / _csv.Error before)."""
    path = tmp_path_factory.mktemp("csv") / "fuzz.csv"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    traj = _outcome(
        lambda: trajectory.from_csv(
            path, columns=columns, rate=rate, degrees=degrees, time_column=time_column
        )
    )
    if traj is not None:
        for t in (0.0, 0.5, 1e308):
            _finite(traj.sample(t))


def _write(tmp_path: Any, text: str) -> Any:
    p = tmp_path / "rec.csv"
    p.write_text(text)
    return p


def test_from_csv_bounds_the_samples(tmp_path: Any) -> None:
    """A 56-byte CSV whose two rows span 10⁵ s (10⁸ samples at 1 kHz) is refused naming the file,
    the line and the time column, as are 10⁹ s and a time of 1e308."""
    for last in ("100000", "1000000000", "1e308"):
        p = _write(tmp_path, f"t,SR,SP,EP,WY\n0,0,0,0,0\n{last},0.1,0.1,0.1,0.1\n")
        with pytest.raises(exo.ValidationError, match=r"rec\.csv: line 3, column 't': .*MAX_CSV_SAMPLES"):
            trajectory.from_csv(p)
    # Just under the bound is built (and the bound is what the docs say).
    assert trajectory.MAX_CSV_SAMPLES == 200_000
    span = (trajectory.MAX_CSV_SAMPLES - 1) / 1000.0
    p = _write(tmp_path, f"t,SR,SP,EP,WY\n0,0,0,0,0\n{span},0.1,0.1,0.1,0.1\n")
    traj = trajectory.from_csv(p)
    assert np.allclose(traj.sample(span)[0], 0.1)


def test_from_csv_refuses_a_duplicate_column(tmp_path: Any) -> None:
    p = _write(tmp_path, "t,SR,SP,SR,EP,WY\n0,0,0,1,0,0\n1,0,0,1,0,0\n")
    with pytest.raises(
        exo.ValidationError,
        match=r"rec\.csv: line 1, column 'SR': the header names 'SR' twice \(columns 2 and 4\)",
    ):
        trajectory.from_csv(p)


def test_from_csv_huge_field_is_named(tmp_path: Any) -> None:
    p = tmp_path / "rec.csv"
    p.write_text("t,SR,SP,EP,WY\n0,0,0,0,0\n1," + "9" * (1 << 20) + ",0,0,0\n")
    with pytest.raises(exo.ValidationError, match=r"rec\.csv: line 3: not readable as CSV .*MAX_CSV_FIELD"):
        trajectory.from_csv(p)


def test_from_csv_too_many_rows_is_named(tmp_path: Any) -> None:
    rows = "".join(f"{k * 1e-4!r},0,0,0,0\n" for k in range(trajectory.MAX_CSV_SAMPLES + 1))
    p = _write(tmp_path, "t,SR,SP,EP,WY\n" + rows)
    with pytest.raises(exo.ValidationError, match=rf"line {trajectory.MAX_CSV_SAMPLES + 2}: more than"):
        trajectory.from_csv(p)


def test_from_csv_overflowing_spline_is_named(tmp_path: Any) -> None:
    p = _write(tmp_path, "t,SR,SP,EP,WY\n0,1e308,0,0,0\n1e-3,-1e308,0,0,0\n2e-3,1e308,0,0,0\n")
    with pytest.raises(exo.ValidationError, match=r"rec\.csv: column 'SR': the spline's \w+ overflows"):
        trajectory.from_csv(p)


# --- from_params (its 0 kg arm is issue 31 item 6's; here: nothing but ExoErrors) -----------------

PARAMS = ARM.params()


@pytest.mark.parametrize("key", sorted(PARAMS))
@given(
    value=st.one_of(
        ARGS, st.sampled_from([np.zeros(4), np.full(4, 1e308), np.full(4, -1.0), np.zeros((4, 3)), []])
    )
)
@settings(max_examples=25)
def test_from_params(key: str, value: Any) -> None:
    params = {**PARAMS, key: value}
    arm = _outcome(lambda: exo.ArmModel.from_params(ARM.joint_names, params))
    if arm is not None:
        _finite(_outcome(lambda: arm.gravity(np.zeros(arm.n_joints))))


@given(
    names=st.one_of(st.lists(st.text(max_size=3), max_size=9), anything), drop=st.sampled_from(sorted(PARAMS))
)
@settings(max_examples=50)
def test_from_params_names_and_missing_keys(names: Any, drop: str) -> None:
    _outcome(lambda: exo.ArmModel.from_params(names, PARAMS))
    _outcome(
        lambda: exo.ArmModel.from_params(ARM.joint_names, {k: v for k, v in PARAMS.items() if k != drop})
    )


# --- files up to 10 MB are bounded in memory (issue 31 items 5 and "shown by") -----------------

_RSS_BODY = """
import os, resource, sys
import numpy as np
import exo
kind, path = sys.argv[1], sys.argv[2]
size = os.path.getsize(path)


def peak():
    # ru_maxrss survives execve (it starts at the forking pytest's size); VmHWM is this image's.
    hwm = [l for l in open("/proc/self/status") if l.startswith("VmHWM:")]
    return int(hwm[0].split()[1]) if hwm else resource.getrusage(resource.RUSAGE_SELF).ru_maxrss


before = peak()
try:
    if kind == "csv":
        exo.trajectory.from_csv(path)
    else:
        exo.read_mcap(path)
    outcome = "returned"
except exo.ExoError as e:
    outcome = "exo-error " + type(e).__name__ + " " + str(e)[:200]
except BaseException as e:
    outcome = "escaped " + type(e).__module__ + "." + type(e).__name__ + " " + str(e)[:200]
grown = (peak() - before) * 1024
print(outcome)
print(grown, size)
"""


def _rss_of(kind: str, path: Any) -> tuple[str, int, int]:
    done = subprocess.run(
        [sys.executable, "-c", _RSS_BODY, kind, str(path)], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 0, f"rc={done.returncode} stderr={done.stderr[-500:]!r}"
    outcome, numbers_line = done.stdout.strip().splitlines()[-2:]
    grown, size = (int(x) for x in numbers_line.split())
    return outcome, grown, size


def _ten_mb_files(tmp_path: Any) -> dict[str, tuple[str, Any]]:
    rng = np.random.default_rng(31)
    ten = 10_000_000 - 100
    files: dict[str, tuple[str, Any]] = {}

    def put(name: str, kind: str, data: bytes) -> None:
        p = tmp_path / name
        p.write_bytes(data)
        files[name] = (kind, p)

    # CSV: the most rows that fit (tiny rows), one giant field, a giant header, a huge span, garbage.
    row = b"0,0,0,0,0\n"
    put(
        "rows.csv",
        "csv",
        (b"t,SR,SP,EP,WY\n" + b"".join(b"%d,0,0,0,0\n" % k for k in range(ten // len(row))))[:ten],
    )
    put("field.csv", "csv", b"t,SR,SP,EP,WY\n0,0,0,0,0\n1," + b"7" * ten + b",0,0,0\n")
    put("commas.csv", "csv", b"t,SR,SP,EP,WY" + b"," * ten + b"\n0,0,0,0,0\n1,0,0,0,0\n")
    put("span.csv", "csv", b"t,SR,SP,EP,WY\n0,0,0,0,0\n1e5,0,0,0,0\n")
    # The longest span accepted: MAX_CSV_SAMPLES samples built from two rows.
    last = (trajectory.MAX_CSV_SAMPLES - 1) / 1000.0
    put("max-span.csv", "csv", b"t,SR,SP,EP,WY\n0,0,0,0,0\n%r,1,1,1,1\n" % last)
    put("garbage.csv", "csv", rng.integers(0, 256, ten, dtype=np.uint8).tobytes())
    # MCAP: garbage, a real recording cut short and padded, a header followed by garbage.
    put("garbage.mcap", "mcap", rng.integers(0, 256, ten, dtype=np.uint8).tobytes())
    real = tmp_path / "real.mcap"
    exo.simulate(ARM, "pid", duration=2.0, dt=1e-3, record=real)
    data = real.read_bytes()
    put("truncated.mcap", "mcap", data[: len(data) // 2])
    put("magic-garbage.mcap", "mcap", data[:8] + rng.integers(0, 256, ten, dtype=np.uint8).tobytes())
    put("padded.mcap", "mcap", (data[: len(data) // 2] + b"\xff" * ten)[:ten])
    return files


def test_files_up_to_10_mb_are_bounded(tmp_path: Any) -> None:
    """No CSV or MCAP file up to 10 MB ends the process or grows it by more than 100 MB plus 20×
    its size (peak RSS, VmHWM, in a fresh interpreter after importing exo: getrusage's ru_maxrss
    would start at the forking pytest's size); each is read or refused with an ExoError."""
    report = []
    for name, (kind, path) in sorted(_ten_mb_files(tmp_path).items()):
        outcome, grown, size = _rss_of(kind, path)
        report.append(f"{name}: {size / 1e6:.1f} MB file, +{grown / 1e6:.1f} MB, {outcome[:100]}")
        assert not outcome.startswith("escaped"), report[-1]
        assert grown <= 100e6 + 20 * size, report[-1]
    print("\n".join(report))


@given(value=st.one_of(anything, st.integers(-5, 100)))
@settings(max_examples=30)
def test_live_clients(value: Any, tmp_path_factory: Any) -> None:
    """``McapRecorder(live_clients=...)``: 1 to MAX_LIVE_CLIENTS, else an ExoError naming it."""
    path = tmp_path_factory.mktemp("live") / "live.mcap"
    try:
        rec = exo.McapRecorder(path, live=0, live_clients=value)
    except exo.ValidationError as e:
        assert "live_clients" in str(e)
        return
    rec.close()
    assert value is None or 1 <= int(value) <= exo.recording.MAX_LIVE_CLIENTS
