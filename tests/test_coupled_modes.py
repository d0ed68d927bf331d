"""The rehabilitation modes on the coupled plant and tuning a mode (issues 32 and 33,
docs/modes.md "On the coupled plant" and "Tuning a mode"): a voluntary patient on the *human*
joints, the transparency measurement through the cuffs, and ``exo.tune(mode=...)``."""

from __future__ import annotations

import exo
import numpy as np
import pytest
from exo import coupled, mode_tuning, modes, scenarios

pytestmark = pytest.mark.filterwarnings("ignore::exo.StabilityWarning")


@pytest.fixture(scope="module")
def plant() -> exo.CoupledPlant:
    return exo.CoupledPlant()


# --- the voluntary patient on the human joints ------------------------------------------------


def test_human_posture_maps_the_device_joints_and_refuses_other_shapes() -> None:
    np.testing.assert_array_equal(
        coupled.human_posture([0.1, 0.2, 0.3, 0.4]), [0.1, 0.2, 0.0, 0.3, 0.0, 0.4, 0.0]
    )
    with pytest.raises(exo.ValidationError, match="q_device: expected the device's 4 joint angles"):
        coupled.human_posture([0.1, 0.2])


def test_the_human_model_is_the_coupled_plants_human_arm(plant: exo.CoupledPlant) -> None:
    human = plant.human_model
    assert human.joint_names == list(coupled.HUMAN_JOINT_NAMES)
    # The lumped arm's limb = lumped − device; at a posture the human arm takes from the device,
    # the human arm's gravity on the joints the device drives is that limb's.
    q = np.array([0.3, 0.6, 0.9, 0.1])
    limb = plant.lumped.gravity(q) - modes.device_arm().gravity(q)
    g = human.gravity(coupled.human_posture(q))[list(coupled.HUMAN_OF_DEVICE)]
    np.testing.assert_allclose(g, limb, rtol=1e-9, atol=1e-9)
    # Its misalignment is the plant's: a tilted shoulder turns the joints' axes under gravity.
    tilted = exo.CoupledPlant(tilt={"shoulder": (0.0, 0.0, 0.1)}).human_model
    qh = coupled.human_posture(q)
    assert np.abs(tilted.gravity(qh) - human.gravity(qh)).max() > 0.05


def test_the_coupled_voluntary_patient_refuses_a_device_trajectory(plant: exo.CoupledPlant) -> None:
    reach = exo.trajectory.min_jerk([0.2, 0.3, 0.6, -0.1], [0.9, 1.2, 1.4, 0.15], t0=0.3, duration=1.2)
    with pytest.raises(exo.ValidationError, match="intention: expected a trajectory of the human arm's 7"):
        coupled.voluntary_patient(plant, reach)
    with pytest.raises(exo.ValidationError, match="plant: expected an exo.CoupledPlant"):
        coupled.voluntary_patient(exo.ArmModel(), reach)


def test_the_coupled_voluntary_patient_is_its_law_on_the_human_joints(plant: exo.CoupledPlant) -> None:
    """The recorded patient torque is τ_h = sat(c [ID_h(q_i, q̇_i, q̈_i) + K_h(q_i − q_h) +
    B_h(q̇_i − q̇_h)]) at the recorded human state (no reaction time, so q_i is the intention at t)."""
    a, b = [0.2, 0.3, 0.6, -0.1], [0.9, 1.2, 1.4, 0.15]
    intention = exo.trajectory.min_jerk(
        coupled.human_posture(a), coupled.human_posture(b), t0=0.1, duration=0.8
    )
    capacity = 0.7
    patient = coupled.voluntary_patient(plant, intention, reaction=0.0, capacity=capacity)
    reach = exo.trajectory.min_jerk(a, b, t0=0.1, duration=0.8)
    res = exo.simulate(plant, "computed_torque", reach, duration=1.0, disturbance=patient)
    assert res.ok, res.summary()
    human = plant.human_model
    k = np.asarray(coupled.HUMAN_PATIENT_STIFFNESS)
    d = np.asarray(coupled.HUMAN_PATIENT_DAMPING)
    limit = capacity * np.asarray(coupled.HUMAN_PATIENT_STRENGTH)
    for i in (0, 250, 500, 999):
        t = res.t[i]
        qi, qdi, qddi = (np.asarray(x) for x in intention.sample(t))
        drive = (
            human.inverse_dynamics(qi, qdi, qddi) + k * (qi - res.human_q[i]) + d * (qdi - res.human_qd[i])
        )
        want = np.clip(capacity * drive, -limit, limit)
        np.testing.assert_allclose(res.patient_torque[i], want, rtol=1e-6, atol=1e-6, err_msg=f"t = {t}")
    assert np.abs(res.patient_torque).max() > 1.0


# --- "Shown by": transparency on the coupled plant ---------------------------------------------


def test_transparent_mode_on_the_coupled_plant(plant: exo.CoupledPlant) -> None:
    """The voluntary reach inside the coupled plant: RMS interaction (cuff) torque per device
    joint, device unpowered / gravity-only / Transparent (docs/modes.md "On the coupled plant")."""
    a = scenarios.transparency_assessment(plant)
    print(
        f"coupled: unpowered {a.unpowered}, gravity-only {a.gravity_only}, transparent {a.transparent}, "
        f"ratio {a.ratio}, effort error {a.effort_rms_error}, tau_h RMS {a.patient_rms}"
    )
    assert np.all(a.transparent < a.gravity_only), (a.transparent, a.gravity_only)
    assert np.all(a.ratio >= 5.0), a.ratio
    # The patient-effort estimate against the true τ_h on the human joint each device joint
    # drives: below a quarter of τ_h's RMS on every joint (as on the lumped arm).
    assert np.all(a.effort_rms_error < 0.25 * a.patient_rms), (a.effort_rms_error, a.patient_rms)


# --- MCAP of a coupled run ---------------------------------------------------------------------


def test_a_coupled_run_records_the_human_arm_and_the_cuffs(tmp_path, plant: exo.CoupledPlant) -> None:
    path = tmp_path / "coupled.mcap"
    res = exo.simulate(plant, "computed_torque", duration=0.2, record=path)
    assert res.ok
    back = exo.read_mcap(path)
    np.testing.assert_array_equal(back.q, res.q)
    np.testing.assert_array_equal(back.disturbance_true, res.disturbance_true)
    extra = back.meta["extra"]
    assert set(coupled.COUPLED_CHANNELS) <= set(extra)
    np.testing.assert_array_equal(np.asarray(extra["human_q"]), res.human_q)
    np.testing.assert_array_equal(np.asarray(extra["cuff_force_upper_arm"]), res.cuff_force[:, 0, :])
    np.testing.assert_array_equal(np.asarray(extra["cuff_torque_hand"]), res.cuff_torque[:, 2, :])
    assert np.abs(res.cuff_force).max() > 0.1


# --- tune with a mode --------------------------------------------------------------------------


def test_tune_refuses_what_a_mode_does_not_use() -> None:
    pytest.importorskip("cma")
    with pytest.raises(exo.ValidationError, match="hardware: not used when tuning a mode"):
        exo.tune(mode=exo.Transparent(), hardware="typical")
    with pytest.raises(exo.ValidationError, match="controller: expected 'rbfnn_dob' with a mode"):
        exo.tune(controller="pid", mode=exo.Transparent())
    with pytest.raises(exo.ValidationError, match="device: only used with a mode"):
        exo.tune(device=modes.device_arm(), budget=1)
    with pytest.raises(exo.ValidationError, match="inertia_compensation: expected a start from 0 to"):
        exo.tune(mode=exo.Transparent(inertia_compensation=0.9))


def test_tuning_transparent_lowers_the_interaction_torque() -> None:
    pytest.importorskip("cma")
    r = exo.tune(mode=exo.Transparent(), budget=13, seed=3)
    print(f"transparent: start {r.initial_objective:.4f} -> {r.objective:.4f} with {r.mode}")
    assert isinstance(r, mode_tuning.ModeTuneResult) and r.initial_objective == 1.0
    assert r.objective < 0.95 * r.initial_objective
    assert isinstance(r.mode, exo.Transparent) and r.mode.inertia_compensation > 0.0
    # The objective is what it says: the best mode's run, scored again, gives the same number.
    raw0, per0 = mode_tuning.mode_objective(exo.ArmModel(), exo.Transparent())
    raw, per = mode_tuning.mode_objective(exo.ArmModel(), r.mode)
    np.testing.assert_allclose(np.mean(per / per0), r.objective, rtol=1e-12)
    assert r.controller.mode == r.mode


def test_tuning_transparent_on_the_coupled_plant_stays_below_its_oscillation(plant: exo.CoupledPlant) -> None:
    pytest.importorskip("cma")
    r = exo.tune(arm=plant, mode=exo.Transparent(), budget=13, seed=3)
    print(f"coupled transparent: start {r.initial_objective:.4f} -> {r.objective:.4f} with {r.mode}")
    assert r.objective < 0.95 * r.initial_objective
    # c_I = 0.2 oscillates on the coupled plant (docs/modes.md): the search stays below it.
    assert 0.0 < r.mode.inertia_compensation < 0.2


def test_tuning_impedance_renders_the_target_spring_more_closely() -> None:
    pytest.importorskip("cma")
    target = exo.Impedance(stiffness=[40.0, 40.0, 20.0, 2.0], damping=[4.0, 4.0, 2.0, 0.2])
    r = exo.tune(mode=target, budget=30, seed=2)
    print(f"impedance: start {r.initial_objective:.4f} -> {r.objective:.4f} with {r.mode}")
    assert r.objective < 0.8 * r.initial_objective
    assert r.start is target and not np.array_equal(r.mode.damping, target.damping)
    # The spring stays the target's; the objective is the best mode's own run, scored again.
    np.testing.assert_array_equal(r.mode.stiffness, target.stiffness)
    _, per0 = mode_tuning.mode_objective(exo.ArmModel(), target)
    _, per = mode_tuning.mode_objective(exo.ArmModel(), r.mode, target=target)
    np.testing.assert_allclose(np.mean(per / per0), r.objective, rtol=1e-12)


def test_tuning_assist_as_needed_lowers_share_plus_time_outside() -> None:
    pytest.importorskip("cma")
    start = exo.AssistAsNeeded(forgetting=0.3, tunnel=0.05, bound=[30.0, 30.0, 15.0, 5.0])
    r = exo.tune(mode=start, budget=13, seed=1)
    print(f"aan: start {r.initial_objective:.4f} -> {r.objective:.4f} with {r.mode}")
    assert r.objective < r.initial_objective
    raw, (share, outside) = mode_tuning.mode_objective(exo.ArmModel(), r.mode)
    np.testing.assert_allclose(raw, r.objective, rtol=1e-12)
    assert 0.0 <= share <= 1.0 and 0.0 <= outside <= 1.0


# --- simulate_batch with coupled configs -------------------------------------------------------


def test_a_batch_runs_coupled_configs_beside_lumped_ones_as_simulate_does() -> None:
    misaligned = {"misalignment": {"shoulder": [0.0, 0.0, 0.02]}}
    configs = [
        {"coupled": True, "controller": "computed_torque", "duration": 0.3},
        {"controller": "computed_torque", "duration": 0.3},
        {"coupled": misaligned, "controller": "rbfnn_dob", "duration": 0.3, "disturbance": "none"},
    ]
    out = exo.simulate_batch(configs, workers=2)
    assert isinstance(out[0], exo.CoupledResult) and isinstance(out[2], exo.CoupledResult)
    assert not isinstance(out[1], exo.CoupledResult)
    alone = exo.simulate(exo.CoupledPlant(), "computed_torque", exo.trajectory.periodic(), duration=0.3)
    for name in ("q", "tau", "disturbance_true", "human_q", "cuff_force", "patient_torque"):
        np.testing.assert_array_equal(getattr(out[0], name), getattr(alone, name), err_msg=name)
    np.testing.assert_array_equal(out[1].q, exo.simulate(exo.ArmModel(), "computed_torque", duration=0.3).q)
    moved = exo.CoupledPlant(misalignment={"shoulder": (0.0, 0.0, 0.02)})
    ref = exo.simulate(moved, "rbfnn_dob", exo.trajectory.periodic(), duration=0.3, disturbance="none")
    np.testing.assert_array_equal(out[2].cuff_force, ref.cuff_force)
    assert out[2].misalignment["shoulder"] == [0.0, 0.0, 0.02]
    assert np.abs(out[2].cuff_force[:, 0]).max() > np.abs(out[0].cuff_force[:, 0]).max()
    # A mode in a coupled config: its column is recorded.
    (modal,) = exo.simulate_batch(
        [{"coupled": True, "mode": "transparent", "duration": 0.2, "disturbance": "none"}]
    )
    assert np.all(np.asarray(modal.mode) == 1) and np.asarray(modal.effort).shape == (200, 4)


@pytest.mark.parametrize(
    ("config", "match"),
    [
        ({"coupled": True, "scenario": "periodic"}, r"configs\[0\]: scenario: not available with coupled"),
        ({"coupled": True, "mass_scale": 1.3}, r"configs\[0\]: mass_scale: not available with coupled"),
        ({"coupled": {"stiffness": 2.0}}, r"configs\[0\]: coupled: 'stiffness': unknown key"),
        ({"coupled": "yes"}, r"configs\[0\]: coupled: expected None, True, an exo.CoupledPlant"),
        ({"coupled": True, "disturbance": "tremor"}, r"configs\[0\]: disturbance: expected one of passive"),
    ],
)
def test_bad_coupled_configs_are_refused_naming_the_key(config: dict, match: str) -> None:
    with pytest.raises(exo.ValidationError, match=match):
        exo.simulate_batch([config])


# --- the report's coupled section --------------------------------------------------------------


def test_the_coupled_study_writes_its_section(tmp_path) -> None:
    from exo.paper import coupled_study

    path = coupled_study.write_coupled_study(tmp_path, duration=0.5)
    text = path.read_text(encoding="utf-8")
    assert text.startswith("## The patient inside the device")
    for row in ("device RMS error, aligned", "human RMS error, shoulder +2 cm", "shoulder +2 cm, peak"):
        assert f"| {row}" in text, row
    ratio = next(line for line in text.splitlines() if line.startswith("| unpowered / Transparent"))
    assert min(float(c.strip().rstrip("×")) for c in ratio.strip("|").split("|")[1:]) >= 5.0
