"""The compiled binding itself (issue 10): exceptions defined in Rust with their inheritance, typed
batch configs, the one step schema, and the MCAP recorder's dispatch over the joint count."""

from __future__ import annotations

from typing import Any

import exo
import exo._core as core
import numpy as np
import pytest
from mcap.reader import make_reader


def test_exceptions_come_from_the_binding_with_their_bases() -> None:
    assert exo.errors.ExoError is core.ExoError
    assert exo.ValidationError is core.ValidationError
    assert issubclass(core.ValidationError, core.ExoError)
    assert issubclass(core.ValidationError, ValueError)
    assert issubclass(core.ModelError, core.ValidationError)
    assert issubclass(core.UrdfError, core.ModelError)
    assert issubclass(core.SimulationError, core.ExoError)
    assert issubclass(core.SimulationError, RuntimeError)
    assert not issubclass(core.SimulationError, ValueError)
    for cls in (core.ExoError, core.ValidationError, core.ModelError, core.UrdfError, core.SimulationError):
        assert cls.__module__ == "exo.errors" and cls.__doc__


def _run(arm: exo.ArmModel, ctrl: Any, ref: Any, duration: float, dt: float = 1e-3, **kw: Any) -> Any:
    """The binding's run of ``ctrl`` on ``arm`` along ``ref`` with the paper's disturbance."""
    return core.RunConfig(
        plant=arm._inner,
        controller=ctrl,
        reference=ref,
        duration=duration,
        dt=dt,
        substeps=1,
        speed_bound=50.0,
        disturbance="paper",
        disturbance_scale=1.0,
        **kw,
    )


def test_the_binding_raises_its_own_classes() -> None:
    arm = exo.ArmModel()
    ctrl = exo.RbfnnDobController(arm)._inner
    ref = core.Trajectory.periodic()
    with pytest.raises(core.ValidationError, match="dt: expected a finite number > 0 s, got -1"):
        core.simulate(_run(arm, ctrl, ref, 0.1, dt=-1.0))
    with pytest.raises(core.ModelError, match="joint"):
        exo.ArmModel.from_params([f"j{i}" for i in range(9)], exo.ArmModel().params())


def test_the_binding_names_each_bad_setting_it_is_given() -> None:
    """Settings that reach the binding directly (not through exo's Python checks) are refused
    with the argument, what was expected and what was given (exo_sim::positive and friends)."""
    arm = exo.ArmModel()
    ctrl = exo.RbfnnDobController(arm)._inner
    ref = core.Trajectory.periodic()
    with pytest.raises(core.ValidationError, match=r"^height: expected a finite body height > 0 m, got -1$"):
        core.ArmModel.default_arm(-1.0, 70.0)
    with pytest.raises(core.ValidationError, match=r"^mass: expected a finite body mass > 0 kg, got NaN$"):
        core.ArmModel.default_arm(1.75, float("nan"))
    with pytest.raises(core.ValidationError, match=r"^scale: expected a finite number > 0, got 0$"):
        arm._inner.with_mass_scale(0.0)
    with pytest.raises(core.ValidationError, match=r"^dt: expected a finite number > 0 s, got 0$"):
        ctrl.step(0.0, np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), np.zeros(4), 0.0)
    with pytest.raises(core.ValidationError, match=r"^dt: expected a finite number > 0 s, got -0.001$"):
        core.fitted_gains(arm._inner, "rbfnn_dob", -1e-3)
    with pytest.raises(core.ValidationError, match=r"^disturbance_scale: expected a finite number, got inf$"):
        core.simulate(
            core.RunConfig(
                plant=arm._inner,
                controller=ctrl,
                reference=ref,
                duration=0.1,
                dt=1e-3,
                substeps=1,
                speed_bound=50.0,
                disturbance="paper",
                disturbance_scale=float("inf"),
            )
        )


def test_run_config_is_keyword_only_and_typed() -> None:
    arm = exo.ArmModel()
    ctrl = exo.RbfnnDobController(arm)
    cfg = core.RunConfig(
        plant=arm._inner,
        controller=ctrl._inner,
        reference=core.Trajectory.periodic(),
        duration=0.05,
        dt=1e-3,
        substeps=1,
        speed_bound=50.0,
        disturbance="paper",
        disturbance_scale=1.0,
    )
    assert cfg.dt == 1e-3 and cfg.q0 is None and cfg.substeps == 1
    (out,) = core.simulate_batch([cfg])
    assert out["steps"] == 50 and out["status"] == "ok"
    with pytest.raises(TypeError):
        core.RunConfig(arm._inner, ctrl._inner)  # type: ignore[misc]
    with pytest.raises(TypeError):
        core.simulate_batch([(arm._inner, ctrl._inner)])  # type: ignore[list-item]


def test_step_schema_is_the_record_and_the_log_fields() -> None:
    names = [f[0] for f in core.STEP_SCHEMA]
    assert names == list(core.MCAP_STEP_FIELDS)
    assert len(set(names)) == len(names)
    arm = exo.ArmModel()
    # With (ideal) hardware a run of the RBFNN controller with modes (exo.modes) records every
    # field of the schema.
    ctrl = exo.RbfnnDobController(arm, mode=exo.Tracking())._inner
    out = core.simulate(_run(arm, ctrl, core.Trajectory.periodic(), 0.02, hardware=core.Hardware.ideal()))
    for name, unit, per_joint, doc in core.STEP_SCHEMA:
        assert unit and doc
        assert out[name].shape == ((20, 4) if per_joint else (20,)), name


@pytest.mark.parametrize("joints", [1, 7])
def test_the_recorder_takes_any_supported_joint_count(tmp_path, joints: int) -> None:
    path = tmp_path / f"j{joints}.mcap"
    names = [f"j{i}" for i in range(joints)]
    rec = core.McapRecorder(str(path), names)
    for k in range(5):
        rec.log(k * 1e-3, {"q": np.arange(joints) + k, "tau": np.full(joints, -k / 3)})
    rec.close()
    back = core.read_mcap(str(path))
    assert back["joint_names"] == names and back["steps"] == 5 and back["status"] == "ok"
    np.testing.assert_array_equal(back["q"], np.arange(joints) + np.arange(5)[:, None])
    np.testing.assert_array_equal(back["tau"], np.tile(-np.arange(5)[:, None] / 3, (1, joints)))
    with path.open("rb") as f:
        msgs = [m for _, ch, m in make_reader(f).iter_messages() if ch.topic == "/exo/joint_state"]
    assert len(msgs) == 5
    with pytest.raises(core.ValidationError, match="joint_names"):
        core.McapRecorder(str(tmp_path / "x.mcap"), [f"j{i}" for i in range(9)])


def test_a_recorder_of_another_joint_count_is_refused_by_simulate(tmp_path) -> None:
    rec = core.McapRecorder(str(tmp_path / "two.mcap"), ["a", "b"])
    arm = exo.ArmModel()
    with pytest.raises(core.ValidationError, match="another number of joints"):
        core.simulate(_run(arm, exo.RbfnnDobController(arm)._inner, core.Trajectory.periodic(), 0.01), rec)
    rec.log(0.0, {"q": [1.0, 2.0]})  # still usable: it was handed back
    rec.close()
    assert rec.steps == 0 and rec.closed


def test_vectors_are_read_through_their_strides_and_checked() -> None:
    """The binding's fast read of a float64 (n,) array: strided and reversed views give the same
    torque as their contiguous copies; a non-finite value is still named with its index."""
    arm = exo.ArmModel()
    rng = np.random.default_rng(7)
    wide = rng.uniform(-0.5, 0.5, (5, 8))
    views = [wide[k, ::2] for k in range(5)]  # every other element: stride 16 bytes
    views[1] = wide[1, 7::-2]  # reversed: a negative stride
    copies = [np.ascontiguousarray(v) for v in views]
    a, b = exo.RbfnnDobController(arm), exo.RbfnnDobController(arm)
    for k in range(3):
        np.testing.assert_array_equal(a.step(k * 1e-3, *views, 1e-3), b.step(k * 1e-3, *copies, 1e-3))
    bad = copies[0].copy()
    bad[2] = np.nan
    with pytest.raises(exo.ValidationError, match=r"q: expected finite values, got NaN at flat index 2"):
        a.step(0.0, bad, *copies[1:], 1e-3)
