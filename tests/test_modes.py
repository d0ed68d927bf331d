"""The rehabilitation modes from Python (issue 33, docs/modes.md): the API, validation, the
record's mode and effort columns, and the issue's "Shown by" items measured through
exo.simulate — transparency, an assist-as-needed session, bumpless switching."""

from __future__ import annotations

import copy

import exo
import exo.cli
import numpy as np
import pytest
from exo import modes, rehab_metrics

DT = 1e-3
# The paper's gains on the default arm at 1 kHz (the controller the modes wrap) warn by design.
pytestmark = pytest.mark.filterwarnings("ignore::exo.StabilityWarning")


@pytest.fixture(scope="module")
def arm() -> exo.ArmModel:
    return exo.ArmModel()


@pytest.fixture(scope="module")
def device() -> exo.ArmModel:
    return modes.device_arm()


def reach() -> object:
    return exo.trajectory.min_jerk([0.2, 0.3, 0.6, -0.1], [0.9, 1.2, 1.4, 0.15], t0=0.3, duration=1.2)


AAN = exo.AssistAsNeeded(forgetting=0.3, tunnel=0.05, bound=[30.0, 30.0, 15.0, 5.0])
IMPEDANCE = exo.Impedance(
    stiffness=[40.0, 40.0, 20.0, 2.0], damping=[4.0, 4.0, 2.0, 0.1], inertia_feedforward=True
)


# --- the API ---------------------------------------------------------------------------------


def test_a_controller_built_with_a_mode_reports_and_switches_it(arm: exo.ArmModel) -> None:
    plain = exo.RbfnnDobController(arm)
    assert plain.mode == exo.Tracking() and plain.effort is None
    with pytest.raises(exo.ValidationError, match="no modes"):
        plain.set_mode(exo.Transparent())
    c = exo.RbfnnDobController(arm, mode=exo.Transparent(inertia_compensation=0.1))
    assert c.mode == exo.Transparent(0.1)
    c.set_mode(IMPEDANCE)
    m = c.mode
    assert isinstance(m, exo.Impedance) and m.inertia_feedforward
    np.testing.assert_array_equal(m.stiffness, [40.0, 40.0, 20.0, 2.0])
    c.set_mode(exo.AssistAsNeeded())  # bound None: half the effort limits
    m = c.mode
    assert isinstance(m, exo.AssistAsNeeded)
    np.testing.assert_allclose(m.bound, 0.5 * np.asarray(arm.effort_limits))
    c.set_mode(exo.Tracking())
    assert c.mode == exo.Tracking()
    # A copy keeps the mode.
    c.set_mode(exo.Transparent())
    assert copy.deepcopy(c).mode == exo.Transparent()


def test_tracking_mode_is_the_papers_controller_in_a_run(arm: exo.ArmModel) -> None:
    a = exo.simulate(arm, exo.RbfnnDobController(arm), duration=0.5)
    b = exo.simulate(arm, exo.RbfnnDobController(arm, mode=exo.Tracking()), duration=0.5)
    np.testing.assert_array_equal(a.tau_raw, b.tau_raw)
    np.testing.assert_array_equal(a.q, b.q)


@pytest.mark.parametrize(
    ("mode", "message"),
    [
        (exo.Transparent(inertia_compensation=1.5), "inertia_compensation: expected a number from 0 to 1"),
        (exo.Impedance(stiffness=-1.0, damping=1.0), "stiffness"),
        (
            exo.Impedance(stiffness=[1.0, 2.0], damping=1.0),
            "stiffness: expected a number or an array of shape",
        ),
        (exo.AssistAsNeeded(forgetting=-0.1), "forgetting: expected a number >= 0"),
        (exo.AssistAsNeeded(bound=0.0), "bound"),
        (exo.AssistAsNeeded(tunnel=float("nan"), bound=1.0), "tunnel"),
        (exo.AssistAsNeeded(wall=-1.0), "wall: expected a rate >= 0 1/s"),
        (exo.AssistAsNeeded(wall=float("inf")), "wall: expected a finite number in 1/s"),
        ("transparent", "mode: expected exo.Tracking()"),
    ],
)
def test_bad_mode_parameters_are_refused_naming_them(arm: exo.ArmModel, mode: object, message: str) -> None:
    with pytest.raises(exo.ValidationError, match=message.replace("(", r"\(").replace(")", r"\)")):
        exo.RbfnnDobController(arm, mode=mode)
    c = exo.RbfnnDobController(arm, mode=exo.Transparent())
    with pytest.raises(exo.ValidationError, match=message.replace("(", r"\(").replace(")", r"\)")):
        c.set_mode(mode)  # type: ignore[arg-type]
    assert c.mode == exo.Transparent(), "a refused mode changes nothing"


def test_a_custom_arm_needs_its_device_model(arm: exo.ArmModel, device: exo.ArmModel) -> None:
    custom = exo.ArmModel.from_params(arm.joint_names, arm.params())
    with pytest.raises(exo.ValidationError, match="device: expected the model of the device alone"):
        exo.RbfnnDobController(custom, mode=exo.Transparent())
    c = exo.RbfnnDobController(custom, mode=exo.Transparent(), device=device)
    assert c.mode == exo.Transparent()
    params = {k: (v[:2] if np.ndim(v) and len(v) == 4 else v) for k, v in arm.params().items()}
    two = exo.ArmModel.from_params(arm.joint_names[:2], params)
    with pytest.raises(exo.ValidationError, match="device: expected a device model of 4 joints"):
        exo.RbfnnDobController(arm, mode=exo.Transparent(), device=two)
    with pytest.raises(exo.ValidationError, match="rate_limit"):
        exo.RbfnnDobController(arm, mode=exo.Tracking(), rate_limit=-1.0)


def test_the_voluntary_patient_validates_its_arguments(arm: exo.ArmModel) -> None:
    r = reach()
    with pytest.raises(exo.ValidationError, match="reaction: expected a number >= 0 s"):
        modes.voluntary_patient(arm, r, reaction=-0.1)
    with pytest.raises(exo.ValidationError, match="end: expected a capacity from 0 to 1"):
        modes.voluntary_patient(arm, r, capacity=exo.CapacitySchedule(0.2, 1.3, 3, 5.0))
    with pytest.raises(exo.ValidationError, match="repetitions: expected an integer >= 1"):
        modes.voluntary_patient(arm, r, capacity=exo.CapacitySchedule(0.2, 0.3, 0, 5.0))
    with pytest.raises(exo.ValidationError, match="strength"):
        modes.voluntary_patient(arm, r, strength=[1.0, 1.0, 0.0, 1.0])
    with pytest.raises(exo.ValidationError, match="intention: expected an exo.trajectory"):
        modes.voluntary_patient(arm, lambda t: t)  # type: ignore[arg-type]


def test_the_capacity_schedule_is_linear_over_the_repetitions() -> None:
    s = exo.CapacitySchedule(0.2, 0.8, 7, 5.0)
    np.testing.assert_allclose(s.at([0.0, 4.9, 5.0, 17.0, 34.9, 100.0]), [0.2, 0.2, 0.3, 0.5, 0.8, 0.8])


def test_the_record_has_the_mode_and_the_effort_estimate(arm: exo.ArmModel) -> None:
    plain = exo.simulate(arm, exo.RbfnnDobController(arm), duration=0.2)
    assert plain.mode is None and plain.effort is None
    c = exo.RbfnnDobController(arm, mode=exo.Tracking())
    res = exo.simulate(arm, c, duration=0.3)
    mode = np.asarray(res.mode)
    assert mode.shape == (300,) and np.all(mode == 0)
    effort = np.asarray(res.effort)
    assert effort.shape == (300, 4)
    np.testing.assert_array_equal(effort[-1], c.effort)
    assert np.abs(effort).max() > 0.1, "the paper's disturbance is seen"


# --- "Shown by": transparency -------------------------------------------------------------------


class Unpowered:
    """The device switched off."""

    def reset(self) -> None:
        pass

    def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):  # noqa: ANN001, ANN201
        return np.zeros(4)


class GravityOnly:
    """The device's own gravity compensated, nothing else."""

    def __init__(self, device: exo.ArmModel) -> None:
        self.device = device

    def reset(self) -> None:
        pass

    def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):  # noqa: ANN001, ANN201
        return self.device.gravity(q)


def _interaction(arm: exo.ArmModel, device: exo.ArmModel, controller: object) -> np.ndarray:
    r = reach()
    patient = modes.voluntary_patient(arm, r, device=device)
    res = exo.simulate(arm, controller, r, duration=3.0, disturbance=patient, qd0=np.zeros(4))
    assert res.ok, res.summary()
    return rehab_metrics.interaction_rms(res, arm, device)


def test_transparent_mode_lowers_the_interaction_torque_five_fold_on_every_joint(
    arm: exo.ArmModel, device: exo.ArmModel
) -> None:
    off = _interaction(arm, device, Unpowered())
    grav = _interaction(arm, device, GravityOnly(device))
    transparent = _interaction(arm, device, exo.RbfnnDobController(arm, mode=exo.Transparent()))
    print(f"interaction RMS N·m: unpowered {off}, gravity-only {grav}, transparent {transparent}")
    assert np.all(transparent * 5.0 <= off), (transparent, off)
    assert np.all(transparent < grav), (transparent, grav)


# --- "Shown by": an assist-as-needed session --------------------------------------------------

PERIOD = 5.0  # the periodic reference's
REPS = 7


def _session(arm: exo.ArmModel, device: exo.ArmModel, start: float, end: float) -> tuple[np.ndarray, float]:
    traj = exo.trajectory.periodic()
    capacity = exo.CapacitySchedule(start, end, REPS, PERIOD)
    patient = modes.voluntary_patient(arm, traj, device=device, reaction=0.0, capacity=capacity)
    ctrl = exo.RbfnnDobController(arm, mode=AAN)
    res = exo.simulate(arm, ctrl, traj, duration=PERIOD * REPS, disturbance=patient, qd0=np.zeros(4))
    assert res.ok, res.summary()
    share = rehab_metrics.work_per_repetition(res, device, PERIOD, REPS)["share"]
    max_error = float(np.max(np.abs(np.asarray(res.q) - np.asarray(res.q_ref))))
    inside = rehab_metrics.time_in_tunnel(res, 0.05, PERIOD)
    print(f"capacity {start} -> {end}: device share {np.round(share, 3)}, in tunnel {np.round(inside, 2)}")
    return share, max_error


def test_assist_as_needed_share_falls_as_capacity_rises_and_rises_as_it_falls(
    arm: exo.ArmModel, device: exo.ArmModel
) -> None:
    rising, e_rise = _session(arm, device, 0.2, 0.8)
    assert np.all(np.diff(rising) <= 0.02), rising
    assert rising[0] > 0.6 and rising[-1] < 0.15, rising
    falling, e_fall = _session(arm, device, 0.8, 0.2)
    assert np.all(np.diff(falling) >= -0.02), falling
    assert falling[0] < 0.15 and falling[-1] > 0.6, falling
    # The path rides the tunnel's edge (w = 0.05 rad) and no further than half its width out.
    assert max(e_rise, e_fall) <= 1.5 * 0.05, (e_rise, e_fall)


# --- "Shown by": bumpless switching during motion ----------------------------------------------


def test_switching_through_every_pair_of_modes_is_rate_limited_and_never_trips_the_safety_layer(
    arm: exo.ArmModel,
) -> None:
    t_, i_, r_, a_ = exo.Tracking(), IMPEDANCE, exo.Transparent(), AAN
    circuit = [i_, r_, a_, t_, r_, i_, a_, r_, t_, a_, i_, t_]  # from tracking: every ordered pair once
    rng = np.random.default_rng(33)
    times = 0.8 + np.cumsum(rng.uniform(0.4, 1.2, len(circuit)))
    times = np.round(times, 3)  # on control steps
    layer = exo.SafetyLayer(exo.RbfnnDobController(arm, mode=t_), arm)
    schedule = exo.ModeSchedule(layer, list(zip(times.tolist(), circuit)))
    traj = exo.trajectory.periodic()
    patient = modes.voluntary_patient(arm, traj, capacity=0.5)
    duration = float(times[-1] + 1.5)
    res = exo.simulate(arm, schedule, traj, duration=duration, disturbance=patient, qd0=np.zeros(4))
    assert res.ok, res.summary()
    assert layer.fault is None, layer.fault
    assert len(schedule.switch_steps) == len(circuit)
    rate = exo.modes.SWITCH_RATE_LIMIT * np.asarray(arm.effort_limits)
    tau = np.asarray(res.tau_raw)
    k = np.rint(times / DT).astype(int)
    jumps = np.abs(tau[k] - tau[k - 1]) / (rate * DT)
    print(f"torque step at the switches / (rate·dt): max {jumps.max():.3f}")
    assert jumps.max() <= 1.0 + 1e-9, jumps
    # Without the limit the same switches jump far beyond it.
    fast = exo.SafetyLayer(exo.RbfnnDobController(arm, mode=t_, rate_limit=1e9), arm)
    res_fast = exo.simulate(
        arm,
        exo.ModeSchedule(fast, list(zip(times.tolist(), circuit))),
        traj,
        duration=duration,
        disturbance=patient,
        qd0=np.zeros(4),
    )
    tau_f = np.asarray(res_fast.tau_raw)
    kf = k[k < len(tau_f)]
    assert np.max(np.abs(tau_f[kf] - tau_f[kf - 1]) / (rate * DT)) > 5.0


def test_a_recording_keeps_the_mode_and_the_effort(arm: exo.ArmModel, tmp_path) -> None:  # noqa: ANN001
    path = tmp_path / "modes.mcap"
    c = exo.RbfnnDobController(arm, mode=exo.Tracking())
    res = exo.simulate(arm, c, duration=0.1, record=str(path))
    back = exo.read_mcap(str(path))
    np.testing.assert_array_equal(back.mode, res.mode)
    np.testing.assert_array_equal(back.effort, res.effort)


@pytest.mark.parametrize(("gains", "dt"), [("tuned", 1e-3), ("paper", 5e-4)])
def test_the_effort_estimate_tracks_the_true_torque_on_every_scenario(gains: str, dt: float) -> None:
    """Issue 33's "the patient-effort estimate tracks the true human torque with a stated RMS
    error on every scenario": every scenario of exo.scenarios.SCENARIOS, in Tracking, measured
    against the plant's true external torque (docs/modes.md has the table). Measured: ≤ 38 % of
    the torque's RMS over the run, ≤ 23 % after the first second (the observer and the network
    start from zero)."""
    from exo.paper import modes_study

    e = exo.scenarios.effort_estimate(gains=gains, dt=dt)
    assert list(e.rms_error) == list(exo.scenarios.SCENARIOS)
    for name in e.rms_error:
        assert np.all(e.ratio[name] < 0.45), (name, e.ratio[name])
        assert np.all(e.settled_ratio[name] < 0.3), (name, e.settled_ratio[name])
    t = exo.scenarios.transparency_assessment()
    rising = falling = exo.scenarios.aan_session(repetitions=2)
    text = modes_study.modes_section(t, rising, falling, figure=False, effort=e)
    assert f"periodic: RMS error | {e.rms_error['periodic'][0]:.3g} |" in text


def _largest_error_after_start(session: exo.scenarios.AanSession) -> float:
    """The largest |e| of a session after its first half second, rad."""
    r = session.result
    late = np.asarray(r.t) >= 0.5
    return float(np.abs(np.asarray(r.q) - np.asarray(r.q_ref))[late].max())


def test_the_scenarios_and_the_figure_of_the_modes_study(tmp_path) -> None:  # noqa: ANN001
    from exo.paper import modes_study

    t = exo.scenarios.transparency_assessment()
    assert np.all(t.ratio >= 5.0) and np.all(t.transparent < t.gravity_only), t
    assert np.all(t.effort_rms_error < 0.25 * t.patient_rms), (t.effort_rms_error, t.patient_rms)
    rising = exo.scenarios.aan_session(start=0.2, end=0.8)
    np.testing.assert_allclose(rising.capacity, np.linspace(0.2, 0.8, 7))
    assert rising.share[0] > 0.6 and rising.share[-1] < 0.15 and np.all(np.diff(rising.share) <= 0.02)
    assert np.all(rising.max_error <= 1.5 * 0.05) and rising.time_in_tunnel[-1] > 0.9
    # The wall (AAN_WALL, the session's default) holds the path at the tunnel: within 3 % of its
    # width after the first half second (docs/modes.md: 1.3 w without it).
    assert _largest_error_after_start(rising) <= 1.03 * 0.05
    assert rising.range_of_motion.shape == (7, 4) and np.all(rising.range_of_motion[:, 1] > 0.5)
    falling = exo.scenarios.aan_session(start=0.8, end=0.2)
    fig = modes_study.fig_assistance_vs_capacity(rising, falling, tmp_path / "fig")
    assert (tmp_path / "fig.png").stat().st_size > 10_000 and (tmp_path / "fig.svg").exists()
    text = modes_study.modes_section(t, rising, falling)
    assert "| unpowered / Transparent |" in text and f"{rising.share[0]:.3f}" in text
    import matplotlib.pyplot as plt

    plt.close(fig)


def test_smoothness_metrics_rank_a_smooth_reach_above_a_jerky_one() -> None:
    t = np.arange(0.0, 1.0, DT)
    s = t / t[-1]
    smooth = 30 * s**2 * (1 - s) ** 2  # the minimum-jerk speed profile
    jerky = smooth * (1 + 0.3 * np.sin(2 * np.pi * 4 * t))  # a 4 Hz tremor, inside the cutoff
    assert -1.5 < rehab_metrics.sparc(smooth, DT) < -1.3
    assert rehab_metrics.sparc(jerky, DT) < rehab_metrics.sparc(smooth, DT) - 0.2
    assert rehab_metrics.log_dimensionless_jerk(jerky, DT) < rehab_metrics.log_dimensionless_jerk(smooth, DT)


def test_the_cli_runs_a_mode_and_refuses_bad_mode_arguments(tmp_path, capsys) -> None:  # noqa: ANN001
    run = ["run", "--scenario", "active_assisted", "--duration", "0.3", "--quiet"]
    k = ["--mode-param", "stiffness=40,40,20,2", "--mode-param", "damping=4,4,2,0.1"]
    assert exo.cli.main([*run, "--mode", "impedance", *k, "--out", str(tmp_path / "i")]) == 0
    assert (tmp_path / "i" / "summary.json").exists()
    assert exo.cli.main([*run, "--mode-param", "tunnel=0.1", "--out", str(tmp_path / "x")]) == 2
    assert "--mode-param: expected --mode too" in capsys.readouterr().err
    assert (
        exo.cli.main([*run, "--mode", "transparent", "--mode-param", "tunnel=0.1", "--out", str(tmp_path)])
        == 2
    )
    assert "tunnel: not a parameter of the transparent mode" in capsys.readouterr().err
    assert exo.cli.main([*run, "--mode", "tracking", "--controller", "pid", "--out", str(tmp_path)]) == 2
    assert "--mode: only --controller rbfnn_dob has modes" in capsys.readouterr().err


def test_a_batch_config_takes_a_mode(arm: exo.ArmModel) -> None:
    base = {"disturbance": "none", "duration": 0.05}
    out = exo.simulate_batch(
        [{**base, "mode": "transparent"}, {**base, "mode": {"name": "impedance", "stiffness": 30.0}}, base]
    )
    np.testing.assert_array_equal(out[0].mode, np.full(50, 1.0))
    np.testing.assert_array_equal(out[1].mode, np.full(50, 2.0))
    assert out[2].mode is None
    with pytest.raises(exo.ValidationError, match="mode: expected one of tracking"):
        exo.simulate_batch([{**base, "mode": 3}])
    with pytest.raises(exo.ValidationError, match="mode: only the controller rbfnn_dob has modes"):
        exo.simulate_batch([{**base, "mode": "transparent", "controller": "pid"}])


def test_a_stiffer_impedance_holds_the_limb_closer(arm: exo.ArmModel) -> None:
    # No patient: the limb's own weight (the device's is compensated) sags against the spring.
    q0 = np.array([0.3, 0.6, 0.8, 0.0])
    hold = exo.trajectory.hold(q0)
    sag = []
    for k in (20.0, 80.0):
        c = exo.RbfnnDobController(arm, mode=exo.Impedance(stiffness=k, damping=0.2 * k))
        res = exo.simulate(arm, c, hold, duration=2.0, disturbance="none", qd0=np.zeros(4))
        assert res.ok, res.summary()
        sag.append(np.abs(np.asarray(res.q)[-200:] - q0).mean(axis=0))
    assert sag[1][1] < 0.5 * sag[0][1], sag  # shoulder pitch: about K-fold less
    assert sag[0][1] > 0.01, "the limb's weight is not compensated in Impedance"
