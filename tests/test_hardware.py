"""Hardware in the loop from Python (issue 12): exo.Hardware and its presets, simulate(hardware=,
seed=), the built-in encoder + backward difference against a by-hand wrapper, the estimators'
stability at 1 kHz, simulate_batch configs, the Monte Carlo summary, MCAP and the CLI."""

from __future__ import annotations

import json
import math

import exo
import exo.cli
import numpy as np
import pytest
from exo import _core

ARM = exo.ArmModel()
BITS14 = 2 * math.pi / 2**14


def _noisy(seedless: float = 1e-3) -> exo.Hardware:
    return exo.Hardware(
        sensor=exo.Sensor(bits=14, noise=seedless), estimator=exo.hardware.backward_difference()
    )


def test_the_presets_are_exo_cores_own():
    t = exo.hardware.typical()
    assert t._inner == _core.Hardware.typical()
    assert exo.hardware.ideal()._inner == _core.Hardware.ideal()
    assert t.sensor.resolution == pytest.approx(BITS14)
    assert t.estimator == exo.hardware.Estimator("alpha_beta", 400.0)
    assert t.actuator.delay == 1 and t.actuator.current_loop_hz == 1000.0
    # The plain-data form gives the same models.
    again = exo.hardware.as_hardware(
        {
            "sensor": {"resolution": t.sensor.resolution},
            "estimator": {"name": "alpha_beta", "param": 400.0},
            "actuator": {"delay": 1, "current_loop_hz": 1000.0, "torque_resolution": 0.01},
        }
    )
    assert again is not None and again._inner == t._inner


def test_without_hardware_no_hardware_arrays_and_ideal_hardware_is_the_same_run():
    plain = exo.simulate(ARM, "rbfnn_dob", duration=0.3)
    ideal = exo.simulate(ARM, "rbfnn_dob", duration=0.3, hardware="ideal", seed=5)
    assert plain.q_measured is None and plain.qd_estimated is None and plain.tau_commanded is None
    np.testing.assert_array_equal(plain.q, ideal.q)
    np.testing.assert_array_equal(plain.tau, ideal.tau)
    np.testing.assert_array_equal(ideal.q_measured, ideal.q)
    np.testing.assert_array_equal(ideal.qd_estimated, ideal.qd)
    np.testing.assert_array_equal(ideal.tau_commanded, ideal.tau)


def test_the_same_seed_is_bit_identical_and_another_seed_differs():
    a = exo.simulate(ARM, "rbfnn_dob", duration=0.5, hardware=_noisy(), seed=11)
    b = exo.simulate(ARM, "rbfnn_dob", duration=0.5, hardware=_noisy(), seed=11)
    c = exo.simulate(ARM, "rbfnn_dob", duration=0.5, hardware=_noisy(), seed=12)
    assert a.ok and c.ok
    for name in ("q", "qd", "tau", "q_measured", "qd_estimated", "tau_commanded"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
    assert not np.array_equal(a.q_measured, c.q_measured)
    assert not np.array_equal(a.q, c.q)
    # The noise is the configured one: reading − truth has std ≈ 1e-3 rad (plus quantisation).
    assert np.std(a.q_measured - a.q) == pytest.approx(1e-3, rel=0.1)


class _ByHand:
    """A 14-bit encoder and a backward difference written around a built-in controller."""

    def __init__(self, inner: exo.Controller) -> None:
        self.inner = inner
        self.previous: np.ndarray | None = None

    def reset(self) -> None:
        self.inner.reset()
        self.previous = None

    def step(self, t, q, qd, q_ref, qd_ref, qdd_ref, dt):
        qm = np.round(np.asarray(q) / BITS14) * BITS14
        prev = qm if self.previous is None else self.previous
        self.previous = qm
        return self.inner.step(t, qm, (qm - prev) / dt, q_ref, qd_ref, qdd_ref, dt)


def test_the_built_in_encoder_and_backward_difference_match_a_by_hand_wrapper():
    duration = 2.0
    hw = exo.Hardware(sensor=exo.Sensor(bits=14), estimator=exo.hardware.backward_difference())
    built_in = exo.simulate(ARM, exo.RbfnnDobController(ARM), duration=duration, hardware=hw)
    by_hand = exo.simulate(ARM, _ByHand(exo.RbfnnDobController(ARM)), duration=duration)
    ideal = exo.simulate(ARM, exo.RbfnnDobController(ARM), duration=duration)
    assert built_in.ok and by_hand.ok
    rms_b, rms_h = built_in.rms_error(), by_hand.rms_error()
    np.testing.assert_allclose(rms_b, rms_h, rtol=0.03)
    # ... and the encoder is not a no-op: the RMS differs from the ideal run's.
    assert not np.allclose(rms_b, ideal.rms_error(), rtol=1e-3)


def test_a_50_hz_low_pass_on_qd_diverges_at_1_khz_and_alpha_beta_400_hz_does_not():
    sensor = exo.Sensor(bits=14)
    lp = exo.Hardware(sensor=sensor, estimator=exo.hardware.low_pass(50.0))
    ab = exo.Hardware(sensor=sensor, estimator=exo.hardware.alpha_beta(400.0))
    r_lp = exo.simulate(ARM, "rbfnn_dob", duration=1.0, hardware=lp)
    r_ab = exo.simulate(ARM, "rbfnn_dob", duration=1.0, hardware=ab)
    assert r_lp.status == "diverged" and r_lp.diverged_at is not None and r_lp.diverged_at < 0.5
    assert r_ab.ok, r_ab.summary()
    assert np.all(r_ab.rms_error() < 0.01)


def test_typical_hardware_diverges_at_1_khz_and_tracks_at_2_khz():
    r1 = exo.simulate(ARM, "rbfnn_dob", duration=0.5, hardware="typical")
    r2 = exo.simulate(ARM, "rbfnn_dob", duration=0.5, dt=5e-4, hardware="typical")
    assert r1.status == "diverged"
    assert r2.ok and np.all(r2.rms_error() < 0.01), r2.summary()
    # The actuator lags: the applied torque is not the commanded one.
    assert not np.array_equal(r2.tau, r2.tau_commanded)


def test_batch_configs_take_hardware_as_plain_data_and_equal_simulate():
    cfg = {
        "duration": 0.3,
        "hardware": {"sensor": {"bits": 14, "noise": 5e-4}, "estimator": "backward_difference"},
        "seed": 3,
    }
    (b,) = exo.simulate_batch([cfg])
    s = exo.simulate(ARM, "rbfnn_dob", duration=0.3, hardware=cfg["hardware"], seed=3)
    np.testing.assert_array_equal(b.q, s.q)
    np.testing.assert_array_equal(b.q_measured, s.q_measured)
    (t,) = exo.simulate_batch([{"duration": 0.1, "hardware": "typical"}])
    assert t.meta["hardware"] == exo.hardware.typical()


def test_monte_carlo_summarises_seeds_times_plants():
    cfg = {
        "duration": 0.5,
        "hardware": {"sensor": {"bits": 14, "noise": 1e-3}, "estimator": "backward_difference"},
    }
    mc = exo.monte_carlo(cfg, seeds=[0, 1, 2], mass_scales=[0.9, 1.1])
    assert mc.runs == 6 and len(mc.results) == 6 and mc.fraction_diverged == 0.0
    rms = np.array([r.rms_error() for r in mc.results])
    np.testing.assert_allclose(mc.rms_mean, rms.mean(axis=0))
    np.testing.assert_allclose(mc.rms_std, rms.std(axis=0))
    assert np.all(mc.rms_std > 0), "seeds and plants differ"
    assert [r.meta["seed"] for r in mc.results] == [0, 0, 1, 1, 2, 2]
    diverging = exo.monte_carlo({"duration": 0.3, "hardware": "typical"}, seeds=[0, 1])
    assert diverging.fraction_diverged == 1.0 and np.all(np.isnan(diverging.rms_mean))
    json.dumps(diverging.summary_dict())


def test_mcap_round_trip_keeps_the_hardware_arrays(tmp_path):
    path = tmp_path / "hw.mcap"
    res = exo.simulate(ARM, "rbfnn_dob", duration=0.2, hardware=_noisy(), seed=4, record=str(path))
    back = exo.read_mcap(path)
    for name in ("q", "q_measured", "qd_estimated", "tau_commanded"):
        np.testing.assert_array_equal(getattr(back, name), getattr(res, name), err_msg=name)
    assert back.meta["config"]["seed"] == 4
    assert back.meta["config"]["hardware"]["estimator"] == "backward_difference"
    plain = tmp_path / "plain.mcap"
    exo.simulate(ARM, "rbfnn_dob", duration=0.05, record=str(plain))
    assert exo.read_mcap(plain).q_measured is None


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"hardware": "realistic"}, "hardware: expected None, one of ideal, typical"),
        (
            {"hardware": {"sensor": {"noise": -1.0}}},
            "sensor_noise: expected a finite std dev >= 0 rad, got -1",
        ),
        ({"hardware": {"estimator": "kalman"}}, "estimator: expected None or one of backward_difference"),
        ({"hardware": {"estimator": {"name": "low_pass"}}}, "estimator_param: expected the cutoff, Hz"),
        ({"hardware": {"actuator": {"delay": 10_000}}}, "actuator_delay: expected at most"),
        # Not a count: named, with the value (these were an OverflowError / a TypeError).
        ({"hardware": {"sensor": {"delay": -1}}}, "sensor_delay: expected an integer >= 0, got -1"),
        ({"hardware": {"actuator": {"delay": 1.5}}}, "actuator_delay: expected an integer >= 0, got 1.5"),
        ({"hardware": {"sensor": {"delay": True}}}, "sensor_delay: expected an integer >= 0, got True"),
        ({"hardware": {"sensor": {"bits": 40}}}, "sensor.bits: expected an integer in 1..=32, got 40"),
        ({"hardware": {"motor": {}}}, "hardware: unknown key 'motor'"),
        ({"seed": -1}, r"seed: expected an integer in \[0, 2\*\*64\), got -1"),
        ({"seed": 1.5}, "seed: expected an integer"),
    ],
)
def test_bad_hardware_is_refused_naming_the_argument(kwargs, match):
    with pytest.raises(exo.ValidationError, match=match):
        exo.simulate(ARM, "rbfnn_dob", duration=0.01, **kwargs)


def test_cli_run_takes_a_hardware_preset(tmp_path, capsys):
    argv = ["run", "--scenario", "periodic", "--duration", "0.2", "--quiet", "--hardware", "typical"]
    assert exo.cli.main([*argv, "--dt", "0.0005", "--out", str(tmp_path / "a")]) == 0
    assert exo.cli.main([*argv, "--out", str(tmp_path / "b")]) == exo.cli.EXIT_DIVERGED
    assert "diverged" in capsys.readouterr().out


def test_actuation_delay_is_what_delay_compensation_wants():
    assert exo.hardware.actuation_delay(None) == 0
    assert exo.hardware.actuation_delay("ideal") == 0
    assert exo.hardware.actuation_delay("typical") == exo.hardware.typical().actuator.delay == 1
    assert exo.hardware.actuation_delay({"actuator": {"delay": 2}}) == 2
    with pytest.raises(exo.ValidationError, match="hardware"):
        exo.hardware.actuation_delay("fast")


# ---- the holding brake (issue 31) ------------------------------------------------------------


def test_brake_is_parsed_once_and_round_trips():
    assert exo.hardware.BRAKE_ENGAGE_TIME == _core.BRAKE_ENGAGE_TIME == 0.02
    hw = exo.Hardware(brake=exo.Brake())
    p = hw._inner.params()
    assert p["brake_engage_time"] == 0.02 and p["brake_holding_torque"] is None
    assert exo.Hardware._from_core(hw._inner) == hw
    assert exo.hardware.ideal().brake is None and exo.hardware.typical().brake is None
    given = exo.Hardware(brake=exo.Brake(engage_time=0.01, holding_torque=(20.0, 20.0, 10.0, 2.0)))
    assert exo.Hardware._from_core(given._inner) == given
    # The plain-data form (the JSON file of `exo check --hardware`) takes it too.
    spec = json.loads('{"sensor": {"bits": 14}, "brake": {"engage_time": 0.03, "holding_torque": null}}')
    assert exo.hardware.as_hardware(spec).brake == exo.Brake(0.03)
    assert exo.hardware.as_hardware({"sensor": {}}).brake is None
    # ... and a batch's hardware key (the same parser).
    (batched,) = exo.simulate_batch([{"hardware": {"brake": {"engage_time": 0.01}}, "duration": 0.02}])
    alone = exo.simulate(ARM, "rbfnn_dob", duration=0.02, hardware=exo.Hardware(brake=exo.Brake(0.01)))
    np.testing.assert_array_equal(batched.q, alone.q)


@pytest.mark.parametrize(
    ("brake", "match"),
    [
        (exo.Brake(engage_time=-1.0), "brake_engage_time: expected a finite engage time >= 0 s, got -1"),
        (exo.Brake(engage_time=math.nan), "brake_engage_time: expected a finite engage time >= 0 s, got NaN"),
        (exo.Brake(engage_time="soon"), "brake.engage_time: expected a number"),
        (exo.Brake(holding_torque=(1.0, -2.0)), r"brake_holding_torque: expected finite torques >= 0 N·m"),
        (
            exo.Brake(holding_torque=(1.0, math.inf)),
            "brake_holding_torque: expected finite values, got inf",
        ),
        (exo.Brake(holding_torque=((1.0, 2.0),)), "brake_holding_torque"),
        ("yes", "brake: expected None or an exo.Brake, got str"),
    ],
)
def test_brake_errors_name_the_argument(brake, match):
    with pytest.raises(exo.ValidationError, match=match):
        exo.Hardware(brake=brake)


def test_brake_joint_count_is_checked():
    # Holding torques fix the joint count, like encoder offsets; both given must agree.
    three = exo.Hardware(brake=exo.Brake(holding_torque=(1.0, 1.0, 1.0)))
    with pytest.raises(
        exo.ValidationError, match="hardware: expected brake holding torques for 4 joints, got one for 3"
    ):
        exo.simulate(ARM, "pid", duration=0.01, hardware=three)
    with pytest.raises(
        exo.ValidationError,
        match="brake_holding_torque: expected values for the 4 joints of sensor_offset, got 3",
    ):
        exo.Hardware(sensor=exo.Sensor(offset=(0.0,) * 4), brake=exo.Brake(holding_torque=(1.0,) * 3))
    with pytest.raises(exo.ValidationError, match="brake: unknown key|hardware.brake"):
        exo.hardware.as_hardware({"brake": {"engage": 0.1}})


def test_brake_holds_only_when_the_layer_asks():
    # A healthy run behind the layer never asks: with brakes it is the run without them, bit for
    # bit. A controller that asks (a fault latched with brake=True) is held by them.
    def supervised(hw, **kw):
        layer = exo.SafetyLayer(exo.RbfnnDobController(ARM), ARM, **kw)
        return exo.simulate(ARM, layer, duration=0.3, dt=5e-4, hardware=hw), layer

    plain, _ = supervised(exo.hardware.ideal(), brake=True)
    braked, layer = supervised(exo.Hardware(brake=exo.Brake()), brake=True)
    assert layer.fault is None
    np.testing.assert_array_equal(plain.q, braked.q)
