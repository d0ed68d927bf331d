"""The patient inside the device from Python (issue 32, docs/coupled.md): exo.HumanArm, exo.Cuff,
exo.CoupledPlant run by exo.simulate, the coupled metrics, the errors and ``exo run --human``."""

from __future__ import annotations

import json

import exo
import numpy as np
import pytest
from exo import cli
from exo.coupled import CUFF_NAMES, HUMAN_JOINT_NAMES, HUMAN_OF_DEVICE, PATIENTS

#: Very stiff cuffs: 1000 × the published stiffness, 30 × the damping (exo-core's equivalence test).
STIFF = exo.Cuff().scaled(stiffness=1000.0, damping=30.0)
#: Measured: the coupled device within 6.5e-6 rad of the lumped run over 10 s with no patient
#: (exo-core's test, the same numbers through Python); 1e-4 rad is the issue's bound.
LUMPED_TOLERANCE = 1e-4


def _ctc() -> exo.Controller:
    return exo.ComputedTorqueController(exo.ArmModel())


@pytest.mark.parametrize("patient", ["none", "paper"])
def test_stiff_aligned_cuffs_agree_with_the_lumped_arm(patient: str) -> None:
    """Very stiff cuffs and no misalignment: the device follows the lumped ArmModel() run of the
    same controller to within 1e-4 rad on every joint over 10 s of the periodic scenario — with
    no patient, and with the paper's τ_h − F_ext on the human joints against it on the lumped
    arm's joints (so "paper" acts where the lumped arm puts it)."""
    ref = exo.trajectory.periodic()
    lumped = exo.simulate(exo.ArmModel(), _ctc(), ref, 10.0, disturbance=patient)
    coupled = exo.simulate(exo.CoupledPlant(cuffs=STIFF), _ctc(), ref, 10.0, disturbance=patient)
    assert isinstance(coupled, exo.CoupledResult) and coupled.ok and lumped.ok
    assert coupled.q.shape == lumped.q.shape == (10_000, 4)
    gap = np.abs(coupled.q - lumped.q).max(axis=0)
    print(f"patient {patient}: max |q_coupled - q_lumped| per joint {gap}")
    assert np.all(gap < LUMPED_TOLERANCE), gap
    # The human arm moves with the device; the joints it lacks stay near 0.
    human = coupled.human_q[:, list(HUMAN_OF_DEVICE)]
    assert np.abs(human - coupled.q).max() < 1e-3
    assert np.allclose(coupled.human_rms_error(), coupled.rms_error(), atol=1e-4)
    # The device's disturbance_true is the cuffs' torque on its joints: with stiff cuffs, the
    # human arm's dynamics plus the patient, well above zero.
    assert np.sqrt(np.mean(coupled.disturbance_true**2, axis=0)).min() > 0.01
    if patient == "paper":
        tau_h = coupled.patient_torque[:, list(HUMAN_OF_DEVICE)]
        assert np.abs(tau_h - lumped.disturbance_true).max() < 1e-2 * np.abs(tau_h).max()
        assert np.all(coupled.patient_torque[:, [2, 4, 6]] == 0.0)
    else:
        assert np.all(coupled.patient_torque == 0.0)
    assert coupled.substeps.max() > 1  # the stiff cuffs ask for sub-steps


def test_a_2cm_shoulder_offset_gives_the_cited_cuff_forces() -> None:
    """docs/coupled.md: a 2 cm shoulder offset (published stiffness, computed torque, no patient)
    raises the upper-arm cuff's peak force from 13.5 N to 20–52 N (x, y, z); asserted: a rise of
    more than 5 N, below the ≈ 90 N of the whole offset on the stiffest measured direction
    (4.5 N/mm × 20 mm, Schiebl et al. 2025)."""
    ref = exo.trajectory.periodic()
    aligned = exo.simulate(exo.CoupledPlant(), _ctc(), ref, 10.0, disturbance="none")
    peak0 = aligned.cuff_force_stats()["upper_arm"][0]
    assert 5.0 < peak0 < 30.0, peak0
    peaks = []
    for axis in range(3):
        offset = [0.0, 0.0, 0.0]
        offset[axis] = 0.02
        res = exo.simulate(
            exo.CoupledPlant(misalignment={"shoulder": offset}), _ctc(), ref, 10.0, disturbance="none"
        )
        assert res.ok
        peak = res.cuff_force_stats()["upper_arm"][0]
        peaks.append(peak)
        assert peak0 + 5.0 < peak < 90.0, (axis, peak0, peak)
        assert res.misalignment["shoulder"] == offset
    print(f"upper-arm cuff peak force: aligned {peak0:.1f} N, 2 cm along x/y/z {np.round(peaks, 1)} N")


def test_the_paper_controller_with_the_patient_inside_reports_the_metrics() -> None:
    """The paper's controller with the default patient (the relaxed one): every metric of issue
    32 is there, finite, of the right shape and consistent with the arrays."""
    with pytest.warns(exo.StabilityWarning):  # the paper's gains on the default arm's EP and WY
        res = exo.simulate(exo.CoupledPlant(), "rbfnn_dob", duration=3.0)
    assert res.ok and res.controller == "rbfnn_dob" and res.meta["disturbance"] == "passive"
    assert np.abs(res.patient_torque).max() > 0
    assert res.human_q.shape == res.human_qd.shape == res.patient_torque.shape == (3000, 7)
    assert res.cuff_force.shape == res.cuff_torque.shape == res.cuff_deflection.shape == (3000, 3, 3)
    m = res.coupled_metrics()
    assert list(m["human_rms_error_rad"]) == [HUMAN_JOINT_NAMES[h] for h in HUMAN_OF_DEVICE]
    assert list(m["cuff_force_n"]) == list(CUFF_NAMES)
    for name, stats in m["cuff_force_n"].items():
        f = np.linalg.norm(res.cuff_force[:, CUFF_NAMES.index(name)], axis=1)
        assert stats["peak"] == pytest.approx(f.max()) and stats["rms"] == pytest.approx(
            np.sqrt(np.mean(f**2))
        )
        assert 0 < stats["rms"] <= stats["peak"]
    rom = res.human_range_of_motion()
    assert rom[HUMAN_OF_DEVICE[2]] > 0.5  # the elbow moves through most of its reference range
    share = res.patient_torque_recovered()
    assert share.shape == (4,) and np.all(np.isfinite(share)) and np.all(share <= 1.0)
    json.dumps(m)  # JSON-ready
    text = res.coupled_summary()
    assert "cuff force peak / RMS (N)" in text and "SH_FLEX" in text
    # Without an observer there is no share to report.
    pid = exo.simulate(exo.CoupledPlant(), "pid", duration=0.5)
    assert np.all(np.isnan(pid.patient_torque_recovered()))


def test_the_paper_patient_on_the_human_wrist_diverges_and_is_named() -> None:
    """The paper's τ_h has negative damping (docs/paper-notes.md, reading 9): on the human wrist
    alone, held by the published hand cuff, it drives the hand unstable at once; the reason names
    the human joint."""
    res = exo.simulate(exo.CoupledPlant(), _ctc(), duration=1.0, disturbance="paper")
    assert res.status == "diverged" and res.diverged_at < 0.1
    assert "joint human WR_DEV" in res.reason, res.reason


def test_a_callable_patient_and_the_passive_one_act_on_the_human_joints() -> None:
    seen = []

    def patient(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        seen.append(q.shape)
        return np.full(7, 0.5)

    res = exo.simulate(exo.CoupledPlant(), _ctc(), duration=0.05, disturbance=patient, disturbance_scale=2.0)
    assert res.ok and seen and seen[0] == (7,)
    assert np.all(res.patient_torque == 1.0)
    passive = exo.simulate(exo.CoupledPlant(), _ctc(), duration=0.2, disturbance="passive")
    assert passive.ok and np.abs(passive.patient_torque).max() > 0

    def broken(t: float, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        raise KeyError("patient failed")

    with pytest.raises(KeyError, match="patient failed"):
        exo.simulate(exo.CoupledPlant(), _ctc(), duration=0.05, disturbance=broken)


def test_a_run_the_cuffs_cannot_integrate_diverges() -> None:
    """Cuffs 1e10 × the published stiffness ask for more than MAX_CUFF_SUBSTEPS: the run stops as
    diverged (not a wrong result)."""
    res = exo.simulate(
        exo.CoupledPlant(cuffs=exo.Cuff().scaled(1e10)), _ctc(), duration=0.1, disturbance="none"
    )
    assert res.status == "diverged" and "Substeps" in res.reason, res.reason
    assert np.all(np.isnan(res.human_rms_error()))


@pytest.mark.parametrize(
    ("build", "match"),
    [
        (lambda: exo.HumanArm(height=0.2), "height: expected a subject height"),
        (lambda: exo.HumanArm(mass="heavy"), "mass: expected a number"),
        (lambda: exo.HumanArm(side="left"), "side: expected 'right'.*got 'left'"),
        (lambda: exo.Cuff(stiffness=-1.0), r"stiffness: expected values >= 0 N/m, got \[-1.0, -1.0, -1.0\]"),
        (lambda: exo.Cuff(damping=[1.0, 2.0]), r"damping: expected a number or three .* got shape \(2,\)"),
        (lambda: exo.Cuff(rotational_stiffness=float("nan")), "rotational_stiffness: expected finite"),
        (lambda: exo.Cuff(force_limit=0.0), "force_limit: expected a number > 0 N, got 0.0"),
        (lambda: exo.Cuff().scaled(-2.0), "stiffness, damping: expected factors >= 0"),
        (lambda: exo.CoupledPlant(human="tall"), "human: expected an exo.HumanArm, got str"),
        (lambda: exo.CoupledPlant(device=exo.ArmModel(1.9)), r"device: expected None or the default arm"),
        (lambda: exo.CoupledPlant(cuffs=[exo.Cuff()]), "cuffs: expected 3 exo.Cuff"),
        (lambda: exo.CoupledPlant(cuffs={"knee": exo.Cuff()}), "cuffs: expected a dict of exo.Cuff by"),
        (
            lambda: exo.CoupledPlant(misalignment={"knee": (0, 0, 0)}),
            "misalignment: expected keys among shoulder",
        ),
        (
            lambda: exo.CoupledPlant(misalignment={"elbow": (0, 0)}),
            r"misalignment\['elbow'\]: expected three",
        ),
        (
            lambda: exo.CoupledPlant(misalignment={"wrist": (0.5, 0, 0)}),
            r"misalignment: expected every component within ±0.1 m",
        ),
        (lambda: exo.CoupledPlant(tilt=np.zeros(3)), r"tilt: expected a dict .* got shape \(3,\)"),
    ],
)
def test_bad_model_input_is_refused_naming_the_argument(build, match) -> None:
    with pytest.raises(exo.ValidationError, match=match):
        build()


def test_bad_run_input_is_refused_naming_the_argument() -> None:
    plant = exo.CoupledPlant()
    with pytest.raises(exo.ValidationError, match="disturbance: expected one of passive, paper, none"):
        exo.simulate(plant, _ctc(), duration=0.01, disturbance="tremor")
    with pytest.raises(exo.ValidationError, match="record: expected a file path for an exo.CoupledPlant"):
        exo.simulate(plant, _ctc(), duration=0.01, record=object())
    with pytest.raises(exo.ValidationError, match="record: the directory"):
        exo.simulate(plant, _ctc(), duration=0.01, record="/no/such/dir/x.mcap")
    with pytest.raises(exo.ValidationError, match="hardware: not available"):
        exo.simulate(plant, _ctc(), duration=0.01, hardware="typical")
    with pytest.raises(exo.ValidationError, match="reference: expected an exo.trajectory trajectory"):
        exo.simulate(plant, _ctc(), lambda t: (np.zeros(4),) * 3, duration=0.01)
    with pytest.raises(exo.ValidationError, match="q0: expected shape"):
        exo.simulate(plant, _ctc(), duration=0.01, q0=np.zeros(3))
    with pytest.raises(exo.ValidationError, match="controller: expected an exo controller"):
        exo.simulate(plant, object(), duration=0.01)
    with pytest.raises(exo.ValidationError, match="duration: expected duration >= dt"):
        exo.simulate(plant, _ctc(), duration=1e-4)
    assert set(PATIENTS) == {"paper", "passive", "none"}


def test_the_cli_runs_the_patient_inside_and_prints_the_metrics(tmp_path, capsys) -> None:
    out = tmp_path / "run"
    argv = ["run", "--human", "--scenario", "periodic", "--duration", "1", "--quiet", "--out", str(out)]
    code = cli.main([*argv, "--cuff-stiffness", "2", "--misalignment", "shoulder=0,0,0.02"])
    text = capsys.readouterr().out
    assert code == 0, text
    assert "patient inside the device (cuff stiffness ×2, misalignment shoulder (0.0, 0.0, 0.02) m)" in text
    for line in ("RMS error (rad), device / human", "cuff force peak / RMS (N)", "patient torque recovered"):
        assert line in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["human"] is True and summary["cuff_stiffness_scale"] == 2.0
    assert summary["coupled"]["misalignment_m"]["shoulder"] == [0.0, 0.0, 0.02]
    assert summary["coupled"]["cuff_force_n"]["upper_arm"]["peak"] > 0
    assert (out / "coupled.png").exists() and (out / "coupled.svg").exists()
    # --mcap records the run with the human arm and the cuffs as channels.
    path = tmp_path / "human.mcap"
    assert cli.main([*argv, "--duration", "0.2", "--out", str(tmp_path / "m"), "--mcap", str(path)]) == 0
    back = exo.read_mcap(path)
    assert np.asarray(back.meta["extra"]["human_q"]).shape == (200, 7)
    assert json.loads((tmp_path / "m" / "summary.json").read_text())["mcap"] == str(path)
    # A run that diverges exits non-zero, like exo run.
    code = cli.main([*argv, "--cuff-stiffness", "1e10", "--duration", "0.05", "--out", str(tmp_path / "d")])
    assert code == cli.EXIT_DIVERGED, capsys.readouterr().out
    # Bad arguments: a clear message and the error exit.
    assert cli.main([*argv, "--misalignment", "knee=0,0,1"]) == cli.EXIT_ERROR
    assert cli.main([*argv, "--misalignment", "elbow=0,0"]) == cli.EXIT_ERROR
    assert cli.main([*argv, "--hardware", "typical"]) == cli.EXIT_ERROR
    err = capsys.readouterr().err
    assert "--misalignment: expected a centre among shoulder, elbow, wrist, got 'knee'" in err
    assert "--misalignment elbow=...: expected three numbers X,Y,Z in m" in err
    assert "--hardware: not available with --human yet" in err


def test_the_stiffness_misalignment_map() -> None:
    """A 2 × 2 map (docs/coupled.md has the 3 × 3 one): stiffer cuffs carry the patient's joints
    closer to the therapy, and a 2 cm shoulder offset raises the upper-arm force at the doubled
    stiffness; every row names its inputs."""
    from exo.coupled_map import stiffness_misalignment_map

    rows = stiffness_misalignment_map((0.5, 2.0), (0.0, 0.02), duration=5.0)
    assert [(r["stiffness_scale"], r["offset_m"]) for r in rows] == [
        (0.5, 0.0),
        (0.5, 0.02),
        (2.0, 0.0),
        (2.0, 0.02),
    ]
    assert all(r["status"] == "ok" for r in rows)
    soft, _, stiff, stiff_off = rows
    assert stiff["human_rms_rad"] < soft["human_rms_rad"]
    assert stiff_off["upper_arm_peak_n"] > stiff["upper_arm_peak_n"] + 10.0
    assert stiff_off["human_rms_rad"] > stiff["human_rms_rad"]
    with pytest.raises(exo.ValidationError, match="centre: expected one of shoulder, elbow, wrist"):
        stiffness_misalignment_map(centre="hip")


def test_the_binding_refuses_a_bad_cuff_naming_it() -> None:
    """Past the Python checks (the binding called directly), exo-core's refusal of a cuff is a
    ValidationError naming the cuff and the parameter."""
    good = exo.Cuff()._args()
    bad = ((-1.0, 1.0, 1.0), *good[1:])
    with pytest.raises(exo.ValidationError, match=r"cuffs\[1\]: expected stiffness \(finite, >= 0 N/m\)"):
        exo._core.simulate_coupled(
            height=1.75,
            mass=75.0,
            offsets=[[0.0] * 3] * 3,
            tilts=[[0.0] * 3] * 3,
            cuffs=[good, bad, good],
            controller=_ctc()._inner,
            reference=exo.trajectory.periodic(),
            patient="none",
            patient_scale=1.0,
            duration=0.01,
            dt=1e-3,
            substeps=1,
            speed_bound=50.0,
        )


def test_the_scenarios_run_with_the_patient_inside() -> None:
    """A scenario on a CoupledPlant: its patient acts on the human joints the device drives
    (exo.coupled.on_human_joints); the ones whose patient has the paper's τ_h (periodic, passive)
    diverge at the human wrist, as the paper's patient alone does."""
    ctrl = exo.make_controller("computed_torque", exo.ArmModel())
    res = exo.scenarios.get("resistive").run(ctrl, plant=exo.CoupledPlant(), duration=2.0)
    assert isinstance(res, exo.CoupledResult) and res.ok and res.meta["scenario"] == "resistive"
    tau = res.patient_torque
    assert np.abs(tau[:, list(HUMAN_OF_DEVICE)]).max() > 0.1 and np.all(tau[:, [2, 4, 6]] == 0.0)
    bad = exo.scenarios.get("periodic").run(ctrl, plant=exo.CoupledPlant(), duration=1.0)
    assert bad.status == "diverged" and "human WR_DEV" in bad.reason
    with pytest.raises(exo.ValidationError, match=r"must return \(4,\)"):
        exo.simulate(
            exo.CoupledPlant(),
            ctrl,
            duration=0.01,
            disturbance=exo.coupled.on_human_joints(lambda t, q, qd: [0.0]),
        )
