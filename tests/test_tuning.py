"""exo.tune: CMA-ES improves on the initial gains under the documented objective, which the history
reproduces; every built-in controller is tunable; infeasible candidates are marked and counted;
tuning under hardware scores every plant × hardware setting × seed × scenario; bad arguments and a
missing extra raise clear errors; the shipped preset meets the issue's criteria. Budgets stay small (≤ 13
evaluations of runs ≤ 2 s)."""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import exo
import exo.cli
import numpy as np
import pytest
from exo import metrics, tuning

pytest.importorskip("cma", reason="needs the tune extra")
pytest.importorskip("pandas", reason="needs the tune extra")


@pytest.fixture(scope="module")
def rbfnn_result():
    # The paper's gains chatter on the wrist at 1 kHz: there is something to gain.
    return exo.tune(
        controller="rbfnn_dob",
        scenarios=["periodic"],
        plants=(0.7, 1.3),
        duration=2.0,
        budget=13,
        popsize=4,
        start="paper",
    )


def test_tuned_objective_beats_the_paper_gains(rbfnn_result):
    r = rbfnn_result
    assert r.initial_gains == {k: v[2] for k, v in tuning.TUNABLE["rbfnn_dob"].items()}
    assert r.objective < r.initial_objective
    assert len(r.history) == 13
    assert list(r.history["generation"]) == [0] + [1] * 4 + [2] * 4 + [3] * 4
    assert r.objective == r.history["objective"].min()
    assert r.history.loc[0, "objective"] == r.initial_objective
    for name, (lo, hi, _, _) in tuning.TUNABLE["rbfnn_dob"].items():
        assert lo <= r.gains[name] <= hi
    assert isinstance(r.controller, exo.RbfnnDobController)
    assert r.controller.gains["lam"][0] == pytest.approx(r.gains["lam"])


def test_objective_is_the_documented_worst_case(rbfnn_result):
    """Recompute the best candidate's objective from fresh runs with the formula of the docstring."""
    r = rbfnn_result
    arm = exo.ArmModel()
    lower, upper = arm.position_limits
    scores = []
    for scale in (0.7, 1.3):
        res = exo.simulate_batch(
            [{"scenario": "periodic", "duration": 2.0, "mass_scale": scale, "gains": r.gains}]
        )[0]
        sc = metrics.scores(res, arm.effort_limits, lower, upper)
        assert sc["status"] == "ok"
        scores.append(
            np.mean(sc["rms"])
            + tuning.EFFORT_WEIGHT * np.mean(sc["effort"])
            + tuning.CHATTER_WEIGHT * np.max(sc["chatter"])
        )
    assert r.objective == pytest.approx(max(scores), rel=1e-12)


def test_convergence_figure(rbfnn_result, tmp_path):
    fig = rbfnn_result.plot(tmp_path / "conv")
    assert (tmp_path / "conv.png").stat().st_size > 0
    best_line = fig.axes[0].lines[0].get_ydata()
    assert np.all(np.diff(best_line) <= 0)
    assert best_line[-1] == rbfnn_result.objective


@pytest.mark.parametrize("controller", ["pid", "computed_torque"])
def test_every_builtin_controller_is_tunable(controller):
    r = exo.tune(controller=controller, plants=(1.0,), duration=1.0, budget=5, popsize=4, start="paper")
    assert len(r.history) == 5
    assert set(r.gains) == set(tuning.TUNABLE[controller])
    assert r.objective <= r.initial_objective
    assert r.controller.step(0.0, *([np.zeros(4)] * 5), 1e-3).shape == (4,)


def test_infeasible_candidates_are_marked_and_counted():
    # At a 20 ms control period any Λ in [3000, 5000] 1/s makes the discrete loop unstable.
    r = exo.tune(
        scenarios=["periodic"],
        plants=(1.0,),
        dt=2e-2,
        duration=2.0,
        budget=5,
        popsize=4,
        bounds={"lam": (3000.0, 5000.0)},
        initial={"lam": 4000.0},
        start="paper",
    )
    h = r.history
    assert r.infeasible == int((~h["feasible"]).sum()) > 0
    bad = h[~h["feasible"]]
    assert (bad["objective"] >= tuning.INFEASIBLE).all()
    assert np.isfinite(bad["objective"]).all()
    assert (bad["failed_runs"] == 1).all()
    assert bad["worst_scenario"].isna().all()


def test_per_joint_gains():
    r = exo.tune(plants=(1.0,), duration=0.5, budget=3, popsize=2, per_joint=["lam"], start="paper")
    assert isinstance(r.gains["lam"], list) and len(r.gains["lam"]) == 4
    assert {"lam[SR]", "lam[WY]"} <= set(r.history.columns)
    with pytest.raises(exo.ValidationError, match="per_joint: 'sigma' cannot be tuned per joint"):
        exo.tune(per_joint=["sigma"], budget=1)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"hardware": "perfect"}, "hardware: expected None, one of ideal, typical"),
        ({"hardware": [None, "noisy"]}, r"hardware\[1\]: expected None"),
        ({"hardware": []}, "hardware: expected None, a hardware spec or a non-empty list"),
        ({"seeds": [0, -1]}, r"seeds\[1\]: expected an integer in \[0, 2\*\*64\)"),
        ({"seeds": 3}, "seeds: expected None or a non-empty list of integers"),
        ({"quantile": 0.0}, r"quantile: expected a number in \(0, 1\]"),
        ({"hardware_plants": []}, "hardware_plants: expected None or a non-empty list"),
        ({"hardware_plants": [1.0, 0.0]}, r"hardware_plants\[1\]"),
        ({"controller": "lqr"}, "controller: expected one of rbfnn_dob, pid, computed_torque"),
        ({"scenarios": ["sleeping"]}, "scenarios: unknown name 'sleeping'"),
        ({"plants": (1.0, -1.0)}, r"plants\[1\]"),
        ({"budget": 0}, "budget: expected an integer >= 1"),
        ({"bounds": {"lam": (10.0, 1.0)}, "start": "paper"}, "bounds: lam: expected lower < upper"),
        (
            {"bounds": {"lam": (2.0, 4.0)}},
            r"bounds: lam: expected factors on the start with lower <= 1 <= upper",
        ),
        ({"bounds": {"alpha": (0.5, 2.0)}}, "bounds: 'alpha' is not a tunable gain of rbfnn_dob"),
        ({"initial": {"k_l": [1.0, 2.0]}}, "initial: k_l: expected a scalar or 4 values"),
        ({"initial": {"k_l": -1.0}}, "initial: k_l: expected values > 0"),
        ({"start": "pid"}, "start: expected 'fit'"),
        ({"span": 1.0}, r"span: expected a factor > 1"),
        ({"min_margin": -1.0}, "min_margin: expected >= 0"),
        ({"max_saturation": 0.0}, r"max_saturation: expected None or a share in \(0, 1\]"),
        ({"initial": {"lam": 1e4}, "start": "paper"}, r"initial: lam: expected a value in \[5.0, 500.0\]"),
        ({"seed": 0}, "seed: expected an integer >= 1"),
        (
            {"initial": {"lam": [100.0, 200.0, 150.0, 100.0]}, "start": "paper"},
            "initial: lam: 4 different values per joint, but lam is searched as one value",
        ),
        ({"delay_compensation": "auto"}, "delay_compensation: expected an integer or 'hardware'"),
        ({"delay_compensation": 17}, "delay_compensation: expected an integer from 0 to 16"),
        (
            {"controller": "pid", "hardware": "typical", "delay_compensation": 1},
            "delay_compensation: only the rbfnn_dob controller",
        ),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(exo.ValidationError, match=message):
        exo.tune(**kwargs)


def test_missing_cma_names_the_extra(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "cma", None)
    with pytest.raises(ImportError, match=r'pip install "exo-rehab\[tune\]"'):
        exo.tune(budget=1)


def test_shipped_preset_builds_a_controller():
    gains = tuning.preset("rbfnn_dob")
    assert set(gains) == set(tuning.TUNABLE["rbfnn_dob"])
    # Each value inside the bounds of the search that found it last: exo.tune's (stages 1, 2),
    # or a later stage's (benches/python/tune_under_delay.py) for the joints it searched.
    names = exo.ArmModel().joint_names
    bounds = {}
    for stage in exo.gain_sets.preset_data()["presets"]["rbfnn_dob"]["stages"][2:]:
        for joint in stage["settings"]["joints"]:
            for name, lo_hi in stage["settings"]["bounds"].items():
                bounds[(name, names.index(joint))] = lo_hi
    for name, (lo, hi, _, _) in tuning.TUNABLE["rbfnn_dob"].items():
        values = np.broadcast_to(np.asarray(gains[name], dtype=float), (4,))
        for j, v in enumerate(values):
            j_lo, j_hi = bounds.get((name, j), (lo, hi))
            assert j_lo <= v <= j_hi, (name, names[j])
    ctrl = exo.RbfnnDobController(exo.ArmModel(), **gains)
    assert all(math.isfinite(v) for v in ctrl.step(0.0, *([np.zeros(4)] * 5), 1e-3))
    with pytest.raises(exo.ValidationError, match="no tuned preset for 'pid'"):
        tuning.preset("pid")


def test_shipped_preset_removes_the_wrist_chatter_of_the_paper_gains():
    # 2 s of the Table 2 run at 1 kHz: the paper's gains switch the wrist between the limits on a
    # fifth of the steps; the preset (tuned over 20 s runs) does not, and tracks SR, SP and WY
    # better. EP is within 10 % of the paper's gains (0.555 vs 0.519 mrad here): stage 4 of the
    # preset lowered EP's Λ for typical hardware (docs/sweeps.md), which its criterion, the tuned
    # PID, does not see (EP 0.16-0.22x the PID's on every scenario).
    arm = exo.ArmModel()
    paper, tuned = exo.simulate_batch(
        [{"scenario": "periodic", "duration": 2.0, "gains": g} for g in ({}, tuning.preset())]
    )
    assert metrics.chatter_fraction(paper, arm.effort_limits)[3] > 0.1
    assert np.all(metrics.chatter_fraction(tuned, arm.effort_limits) < 0.01)
    assert np.all(tuned.rms_error()[[0, 1, 3]] < paper.rms_error()[[0, 1, 3]])
    assert tuned.rms_error()[2] < 1.1 * paper.rms_error()[2]


def test_shipped_preset_beats_the_tuned_pid_everywhere():
    # The criterion, on the runs the preset was tuned for (full durations, 1 kHz): on every
    # scenario and plant, < 1 % of steps reverse at the limit, no divergence, and every joint's RMS
    # error below the tuned PID's.
    arm = exo.ArmModel()
    lower, upper = arm.position_limits
    cases = [(s, p) for s in tuning.PRESET_SCENARIOS for p in (0.7, 1.0, 1.3)]
    configs = [
        {"scenario": s, "mass_scale": p, **c}
        for s, p in cases
        for c in ({"gains": tuning.preset()}, {"controller": "pid_tuned"})
    ]
    results = exo.simulate_batch(configs)
    for i, (s, p) in enumerate(cases):
        tuned = metrics.scores(results[2 * i], arm.effort_limits, lower, upper)
        pid = metrics.scores(results[2 * i + 1], arm.effort_limits, lower, upper)
        assert tuned["status"] == "ok", (s, p)
        assert np.all(tuned["chatter"] < 0.01), (s, p, tuned["chatter"])
        assert np.all(tuned["rms"] < pid["rms"]), (s, p, tuned["rms"], pid["rms"])


def test_tuning_under_hardware_is_the_worst_case_over_hardware_and_seeds():
    """hardware=[None, noisy], seeds=(0, 1): each candidate runs once on ideal hardware and once
    per seed on the noisy hardware; the objective is the worst of those, recomputed here."""
    # typical() has no random part (quantisation, a tracker, a delay); noise makes the seeds count.
    noisy = {"sensor": {"bits": 14, "noise": 1e-4}, "estimator": {"name": "low_pass", "param": 200.0}}
    kw = dict(scenarios=["periodic"], plants=(1.0,), duration=0.5, budget=3, popsize=2, start="paper")
    r = exo.tune(hardware=[None, noisy], seeds=(0, 1), **kw)
    assert r.settings["hardware"] == [None, noisy] and r.settings["seeds"] == [0, 1]
    arm = exo.ArmModel()
    scorer = metrics.Scorer(arm.effort_limits, *arm.position_limits)
    configs = [
        {"scenario": "periodic", "duration": 0.5, "gains": r.gains, **hw}
        for hw in ({}, {"hardware": noisy, "seed": 0}, {"hardware": noisy, "seed": 1})
    ]
    js = []
    for sc in exo.batch.score_batch(configs, scorer):
        assert sc["status"] == "ok"
        js.append(
            np.mean(sc["rms"])
            + tuning.EFFORT_WEIGHT * np.mean(sc["effort"])
            + tuning.CHATTER_WEIGHT * np.max(sc["chatter"])
        )
    # The two seeds' noise differs, so the typical runs differ from each other and from ideal.
    assert len(set(js)) == 3
    assert r.objective == pytest.approx(max(js), rel=1e-12)
    best = r.history.loc[r.history["objective"].idxmin()]
    assert best["worst_hardware"] is None or best["worst_hardware"] == noisy
    # A quantile below 1 scores the same runs, lower or equal to their worst.
    q = exo.tune(hardware=[None, noisy], seeds=(0, 1), quantile=0.5, **kw)
    assert q.history.loc[0, "objective"] <= r.history.loc[0, "objective"]
    assert q.settings["quantile"] == 0.5


def test_hardware_plants_restrict_the_runs_with_hardware():
    r = exo.tune(
        scenarios=["periodic"],
        plants=(0.7, 1.0),
        hardware=[None, "typical"],
        hardware_plants=(1.0,),
        seeds=(0,),
        duration=0.2,
        budget=1,
        start="paper",
    )
    assert r.settings["plants"] == [0.7, 1.0] and r.settings["hardware_plants"] == [1.0]
    # The paper's gains (evaluation 0) under typical hardware diverge on ×0.7 (t = 0.027 s) and
    # ×1.0 (0.074 s), and are fine on ideal hardware: 1 failed run of 3 shows that typical ran on
    # ×1.0 only.
    assert r.history.loc[0, "failed_runs"] == 1


def test_delay_compensation_reaches_the_runs_with_hardware_only():
    """delay_compensation="hardware": the typical runs predict across the typical actuator's 1
    sample, the ideal run across none; the objective is the worst of those runs, recomputed here
    with the same d per run, and the preset that diverges on typical hardware without it
    (test_hardware_plants_restrict_the_runs_with_hardware) completes every run with it."""
    kw = dict(
        scenarios=["periodic"],
        plants=(1.0,),
        hardware=[None, "typical"],
        seeds=(0,),
        duration=3.0,
        budget=1,
        initial=tuning.preset(),
        per_joint=True,
        bounds={"k_obs": (0.01, 50.0), "xi": (0.01, 100.0)},  # the preset's wrist is below the defaults
        start="paper",
    )
    r = exo.tune(delay_compensation="hardware", **kw)
    assert r.settings["delay_compensation"] == [0, 1]
    assert r.history.loc[0, "failed_runs"] == 0
    arm = exo.ArmModel()
    scorer = metrics.Scorer(arm.effort_limits, *arm.position_limits)
    configs = [
        {"scenario": "periodic", "duration": 3.0, "gains": r.initial_gains},
        {
            "scenario": "periodic",
            "duration": 3.0,
            "hardware": "typical",
            "seed": 0,
            "gains": {**r.initial_gains, "delay_compensation": 1},
        },
    ]
    js = [
        np.mean(sc["rms"])
        + tuning.EFFORT_WEIGHT * np.mean(sc["effort"])
        + tuning.CHATTER_WEIGHT * np.max(sc["chatter"])
        for sc in exo.batch.score_batch(configs, scorer)
    ]
    assert r.initial_objective == pytest.approx(max(js), rel=1e-12)
    # Without it, the same start fails on typical hardware; an integer applies to every hardware run.
    plain = exo.tune(**kw)
    assert plain.settings["delay_compensation"] == [0, 0] and plain.history.loc[0, "failed_runs"] == 1
    assert exo.tune(delay_compensation=2, **kw).settings["delay_compensation"] == [0, 2]
    # The start is the preset itself, joint by joint (not its first joint's values).
    assert r.initial_gains == tuning.preset()


def test_named_gain_sets():
    arm = exo.ArmModel()
    assert exo.gain_sets.gain_set_names("rbfnn_dob") == ("paper", "tuned")
    paper = exo.RbfnnDobController(arm)
    assert paper.gains["lam"][0] == exo.PAPER_GAINS["lam"]
    assert exo.RbfnnDobController(arm, gains="paper").gains["xi"][3] == exo.PAPER_GAINS["xi"]
    tuned = exo.RbfnnDobController(arm, gains="tuned")
    preset = tuning.preset()
    for name in ("lam", "k_obs", "k_l", "xi"):
        assert np.array_equal(tuned.gains[name], np.broadcast_to(preset[name], (4,))), name
    assert tuned.gains["alpha"][0] == exo.PAPER_GAINS["alpha"]  # not in the preset: the paper's
    # A keyword overrides the set's value; the rest stay the set's.
    mixed = exo.RbfnnDobController(arm, gains="tuned", lam=50.0)
    assert np.all(mixed.gains["lam"] == 50.0)
    assert np.array_equal(mixed.gains["k_l"], preset["k_l"])
    with pytest.raises(
        exo.ValidationError,
        match=r"gains: expected a gain set name of rbfnn_dob \('paper', 'tuned'\), got 'best'",
    ):
        exo.RbfnnDobController(arm, gains="best")
    # As plain config data: "gains": "tuned" is the same controller.
    a, b = exo.simulate_batch(
        [{"duration": 0.2, "gains": "tuned"}, {"duration": 0.2, "gains": tuning.preset()}]
    )
    assert a.q.tobytes() == b.q.tobytes()


def test_shipped_preset_survives_typical_hardware_with_delay_compensation():
    """The issue's "does not diverge ... under typical hardware", at 1 kHz, every preset scenario
    over its whole duration (one noise seed: typical hardware has no random part), on the nominal
    plant and the one 30 % heavier, with the preset's delay compensation set to the typical actuator's delay (as a device with a
    1-sample bus delay is set up). Without it the same runs diverge on the periodic and passive
    scenarios: the preset tracks under typical hardware only with the compensation.

    Each plant is also run with its mass changed by 1e-12, 1e-6 and 1 % either way: near the edge
    these runs are chaotic, and stage 4's wrist completed the passive run on x1.0 by chance (it
    diverged on 9 of 10 plants within 1e-12 of it; benches/python/robust_wrist.py, stage 5)."""
    delay = exo.hardware.typical().actuator.delay
    assert delay == 1
    arm = exo.ArmModel()
    scorer = metrics.Scorer(arm.effort_limits, *arm.position_limits)
    near = (0.0, 1e-12, -1e-12, 1e-6, -1e-6, 0.01, -0.01)

    def statuses(extra: dict, changes: tuple[float, ...] = (0.0,)) -> dict:
        cases = [(s, p, e) for s in tuning.PRESET_SCENARIOS for p in (1.0, 1.3) for e in changes]
        configs = [
            {
                "scenario": s,
                "mass_scale": p * (1.0 + e),
                "hardware": "typical",
                "seed": 0,
                "gains": {"gains": "tuned", **extra},
            }
            for s, p, e in cases
        ]
        return {c: r["status"] for c, r in zip(cases, exo.batch.score_batch(configs, scorer))}

    compensated = statuses({"delay_compensation": delay}, near)
    assert set(compensated.values()) == {"ok"}, {c: v for c, v in compensated.items() if v != "ok"}
    plain = statuses({})
    assert {s for (s, _, _), v in plain.items() if v != "ok"} == {"periodic", "passive"}, plain


# ---------------------------------------------------------------------------------------------
# Tuning from the fit (issue 29, item 6), on the lab's light 4-joint arm, under typical hardware.

LIGHT_ARM = Path(__file__).parent / "data" / "urdf" / "lab_tune_4dof.urdf"
SIX_JOINTS = Path(__file__).parent / "data" / "urdf" / "lab_tune_6dof.urdf"


@pytest.fixture(scope="module")
def light_arm():
    return exo.ArmModel.from_urdf(LIGHT_ARM)


@pytest.fixture(scope="module")
def fit_result(light_arm):
    """A small budget under typical hardware, 3 noise seeds, 2 s runs (the 200-candidate
    measurement is in docs/sweeps.md)."""
    with pytest.warns(exo.TuningWarning, match="candidates infeasible"):
        return exo.tune(
            light_arm,
            scenarios=["within_limits"],
            hardware="typical",
            plants=(1.0,),
            duration=2.0,
            budget=13,
            popsize=6,
            delay_compensation="hardware",
        )


def test_tune_starts_from_the_fit(fit_result, light_arm):
    r = fit_result
    # The start is the fit through the hardware tuned for (for_arm(arm, dt, hardware)).
    fitted = exo.RbfnnDobController.for_arm(light_arm, 1e-3, hardware="typical").gains
    assert r.start == "fit" and r.settings["seeds"] == list(tuning.DEFAULT_SEEDS)
    for name in ("lam", "k_obs", "k_l", "xi"):
        assert r.initial_gains[name] == pytest.approx(list(fitted[name]), rel=1e-12), name
    assert r.initial_gains["sigma"] == pytest.approx(float(np.ravel(fitted["sigma"])[0]))
    # The fit's k_obs of the wrist (~1e-3) is far below the former absolute range [0.5, 50]:
    # starting there is no longer refused, and every candidate stays within x1/4 ... x4 of it.
    assert min(r.initial_gains["k_obs"]) < 0.5
    for name in ("lam", "k_obs", "k_l", "xi"):
        for j, jn in enumerate(light_arm.joint_names):
            ratio = r.history[f"{name}[{jn}]"] / r.initial_gains[name][j]
            assert ((ratio >= 0.25 * (1 - 1e-9)) & (ratio <= 4.0 * (1 + 1e-9))).all(), (name, jn)


def test_fit_result_is_feasible_no_worse_than_its_start_and_keeps_the_margin(fit_result, light_arm):
    r = fit_result
    assert r.feasible
    assert r.objective <= r.initial_objective
    assert r.required_margin == pytest.approx(1.0 / exo.stability.FIT_SAFETY)
    assert r.margin >= r.required_margin * (1 - tuning.MARGIN_TOLERANCE)
    report = exo.check_stability(r.controller, light_arm, 1e-3, hardware="typical")
    assert min(report.coupled_margin, *report.margins.values()) == pytest.approx(r.margin)
    # The returned controller, run again under the same hardware and seeds, does not diverge.
    ctrl = exo.make_controller(r.batch_controller, light_arm, **r.gains, delay_compensation=1)
    for seed in tuning.DEFAULT_SEEDS:
        res = exo.simulate(
            light_arm,
            ctrl,
            exo.trajectory.within_limits(light_arm),
            duration=2.0,
            hardware="typical",
            seed=seed,
            disturbance="none",
        )
        assert res.status == "ok" and not res.left_range, seed


def test_infeasible_candidates_are_counted_by_reason(fit_result):
    h = fit_result.history
    assert set(fit_result.infeasible_reasons) == set(tuning.REASONS)
    assert sum(fit_result.infeasible_reasons.values()) == fit_result.infeasible == int((~h["feasible"]).sum())
    for reason, count in fit_result.infeasible_reasons.items():
        assert int((h["reason"] == reason).sum()) == count
    assert h.loc[h["feasible"], "reason"].isna().all()
    # A candidate below the margin is not simulated: it has no runs, failed or not.
    low = h[h["reason"] == "unstable_margin"]
    assert (low["margin"] < fit_result.required_margin * (1 - tuning.MARGIN_TOLERANCE)).all()
    assert (low["failed_runs"] == 0).all() and (low["objective"] >= 2 * tuning.INFEASIBLE).all()
    ok = h[h["reason"] != "unstable_margin"]
    assert (ok["margin"] >= fit_result.required_margin * (1 - tuning.MARGIN_TOLERANCE)).all()


def test_no_feasible_candidate_is_said_and_flagged(light_arm):
    # A margin no gain can keep: every candidate is refused before it runs.
    with pytest.warns(exo.TuningWarning, match="no candidate was feasible, the start included"):
        r = exo.tune(
            light_arm,
            scenarios=["within_limits"],
            duration=0.2,
            plants=(1.0,),
            budget=3,
            popsize=2,
            min_margin=1e6,
        )
    assert not r.feasible
    assert r.infeasible_reasons["unstable_margin"] == r.infeasible == len(r.history)


def test_effort_constraint_and_saturation_score(light_arm):
    # At most 1e-9 of the steps at the effort limit: any candidate that touches the limit at all
    # is infeasible for "effort"; the share is the scorer's, recomputed here from a run.
    res = exo.simulate(
        light_arm,
        exo.PidController(light_arm, kp=50.0, kd=0.5, ki=0.0),
        exo.trajectory.within_limits(light_arm),
        duration=0.5,
        disturbance="none",
    )
    sc = tuning._TuneScorer(light_arm.effort_limits, *light_arm.position_limits)(res)
    tau = np.abs(res.tau) >= metrics.LIMIT_FRACTION * np.asarray(light_arm.effort_limits)
    assert sc["saturation"] == pytest.approx(float(np.max(tau.mean(axis=0))))
    assert sc["saturation"] > 0  # the wrist's 1 N·m is reached by these stiff gains
    r = exo.tune(
        light_arm,
        "pid",
        scenarios=["within_limits"],
        duration=0.5,
        plants=(1.0,),
        budget=1,
        initial={"kp": 50.0, "kd": 0.5, "ki": 1e-9},
        min_margin=0.0,
        max_saturation=1e-9,
    )
    assert r.history.loc[0, "reason"] == "effort"


def test_hardware_aware_helper_passes_hardware_only_where_taken():
    seen = {}

    def with_hw(*, arm, dt, hardware=None):
        seen["hw"] = hardware
        return "fit"

    def without_hw(*, arm, dt):
        return "plain"

    assert tuning._hardware_aware(with_hw, "typical", arm=1, dt=2) == "fit" and seen["hw"] == "typical"
    assert tuning._hardware_aware(without_hw, "typical", arm=1, dt=2) == "plain"


# ---------------------------------------------------------------------------------------------
# Gains files (item 6): one reader, validated as a schema.


@pytest.fixture()
def gains_file(tmp_path, light_arm):
    fitted = exo.RbfnnDobController.for_arm(light_arm, 1e-3).gains
    gains = {k: list(map(float, fitted[k])) for k in ("lam", "k_obs", "k_l", "xi")}
    gains["sigma"] = 0.5
    return exo.gain_sets.write_gains_file(
        tmp_path / "gains.json",
        controller="rbfnn_dob",
        gains=gains,
        arm=light_arm,
        dt=1e-3,
        hardware="typical",
        delay_compensation=1,
        score=0.01,
        margin=2.5,
        arm_file=LIGHT_ARM,
    )


def test_gains_file_round_trip(gains_file, light_arm):
    g = exo.gain_sets.read_gains_file(gains_file, arm=light_arm)
    data = json.loads(gains_file.read_text())
    assert data["format"] == "exo-gains" and data["exo_version"] == exo.__version__
    assert data["arm"]["file_sha256"] == hashlib.sha256(LIGHT_ARM.read_bytes()).hexdigest()
    assert g.controller == "rbfnn_dob" and g.dt == 1e-3 and g.hardware == "typical"
    assert g.delay_compensation == 1 and g.score == 0.01 and g.margin == 2.5
    assert g.joint_names == light_arm.joint_names
    ctrl = exo.RbfnnDobController(light_arm, gains=str(gains_file))
    assert np.array_equal(ctrl.gains["lam"], g.gains["lam"])
    assert np.all(ctrl.gains["sigma"] == 0.5)
    # A keyword overrides the file's value.
    assert np.all(exo.RbfnnDobController(light_arm, gains=gains_file, lam=10.0).gains["lam"] == 10.0)


def test_pid_and_computed_torque_read_gains_files(tmp_path, light_arm):
    pid = exo.PidController.for_arm(light_arm, 1e-3).gains
    path = exo.gain_sets.write_gains_file(
        tmp_path / "pid.json",
        controller="pid",
        gains={k: pid[k] for k in ("kp", "ki", "kd")},
        arm=light_arm,
        dt=1e-3,
    )
    ctrl = exo.PidController(light_arm, gains=path)
    for k in ("kp", "ki", "kd"):
        assert np.array_equal(ctrl.gains[k], pid[k]), k
    ct = exo.ComputedTorqueController.for_arm(light_arm, 1e-3).gains
    path = exo.gain_sets.write_gains_file(
        tmp_path / "ct.json",
        controller="computed_torque",
        gains={k: ct[k] for k in ("kp", "ki", "kd", "damping")},
        arm=light_arm,
        dt=1e-3,
    )
    assert np.array_equal(exo.ComputedTorqueController(light_arm, gains=path).gains["kp"], ct["kp"])
    with pytest.raises(exo.ModelError, match=r"key 'controller': expected gains of rbfnn_dob"):
        exo.RbfnnDobController(light_arm, gains=path)


def _damage(path, edit):
    data = json.loads(path.read_text())
    edit(data)
    path.write_text(json.dumps(data))
    return path


@pytest.mark.parametrize(
    "damage, key",
    [
        (lambda p: p.write_text('{"format": "exo-gains", "gains": {'), "not JSON"),
        (lambda p: p.write_text("[" * 100000 + "]" * 100000), "nested too deeply"),
        (lambda p: p.write_text("[1, 2]"), "expected a JSON object"),
        (lambda p: p.write_bytes(b"\xff\xfe\x00"), "cannot be read"),
        (lambda p: p.write_text('{"presets": {}}'), "key 'format'"),
        (lambda p: _damage(p, lambda d: d.update(version=99)), "key 'version'"),
        (lambda p: _damage(p, lambda d: d.update(controller="lqr")), "key 'controller'"),
        (lambda p: _damage(p, lambda d: d.pop("arm")), "key 'arm'"),
        (lambda p: _damage(p, lambda d: d["arm"].update(joint_names="SR")), "key 'arm.joint_names'"),
        (lambda p: _damage(p, lambda d: d["arm"].update(model_sha256=7)), "key 'arm.model_sha256'"),
        (lambda p: _damage(p, lambda d: d.update(gains=[1, 2])), "key 'gains'"),
        (lambda p: _damage(p, lambda d: d["gains"].pop("lam")), "key 'gains.lam': missing"),
        (
            lambda p: _damage(p, lambda d: d["gains"].update(lam=[1.0, 2.0])),
            "key 'gains.lam': expected 4 values",
        ),
        (
            lambda p: _damage(p, lambda d: d["gains"].update(lam="fast")),
            "key 'gains.lam': expected a finite number",
        ),
        (lambda p: _damage(p, lambda d: d["gains"]["k_l"].__setitem__(2, None)), r"key 'gains.k_l\[2\]'"),
        (lambda p: _damage(p, lambda d: d["gains"].update(sigma=[0.5])), "key 'gains.sigma'"),
        (lambda p: _damage(p, lambda d: d["gains"].update(xi=-1.0)), "key 'gains.xi': expected values >= 0"),
        (
            lambda p: _damage(p, lambda d: d["gains"].update(kp=1.0)),
            "key 'gains.kp': not a gain of rbfnn_dob",
        ),
        (lambda p: _damage(p, lambda d: d.update(dt=0)), "key 'dt'"),
        (lambda p: _damage(p, lambda d: d.update(hardware=3)), "key 'hardware'"),
        (lambda p: _damage(p, lambda d: d.update(delay_compensation=True)), "key 'delay_compensation'"),
        (lambda p: _damage(p, lambda d: d.update(score="good")), "key 'score'"),
        (lambda p: _damage(p, lambda d: d.update(margin=10**400)), "key 'margin'"),
        (lambda p: p.write_text(p.read_text().replace('"dt": 0.001', '"dt": NaN')), "key 'dt'"),
    ],
)
def test_a_damaged_or_foreign_gains_file_is_a_model_error_naming_file_and_key(
    gains_file, light_arm, damage, key
):
    damage(gains_file)
    with pytest.raises(exo.ModelError, match=key) as info:
        exo.gain_sets.read_gains_file(gains_file)
    assert str(gains_file) in str(info.value)
    with pytest.raises(exo.ModelError, match=key):
        exo.RbfnnDobController(light_arm, gains=gains_file)


def test_missing_gains_file_names_it(tmp_path, light_arm):
    with pytest.raises(exo.ModelError, match=r"gains file '.*nope.json': cannot be read"):
        exo.RbfnnDobController(light_arm, gains=str(tmp_path / "nope.json"))


def test_gains_for_another_arm_are_refused_or_warned(gains_file, light_arm):
    with pytest.raises(
        exo.ModelError, match=r"key 'arm.joint_names': the gains are for the joints \['base_yaw'"
    ):
        exo.RbfnnDobController(exo.ArmModel(), gains=gains_file)
    heavier = light_arm.with_mass_scale(1.2)
    with pytest.warns(exo.TuningWarning, match="tuned for another model of the joints"):
        exo.RbfnnDobController(heavier, gains=gains_file)


# ---------------------------------------------------------------------------------------------
# exo tune and exo run --gains FILE (item 6)


def test_exo_tune_writes_a_gains_file_that_exo_run_reads(tmp_path, capsys):
    out = tmp_path / "tune"
    argv = [
        "tune",
        "--urdf",
        str(SIX_JOINTS),
        "--hardware",
        "typical",
        "--budget",
        "7",
        "--duration",
        "1",
        "--out",
        str(out),
        "--quiet",
    ]
    assert exo.cli.main(argv) == 0
    text = capsys.readouterr().out
    assert "start (for_arm): objective" in text and "candidates in" in text
    g = exo.gain_sets.read_gains_file(out / "gains.json", arm=exo.ArmModel.from_urdf(SIX_JOINTS))
    assert g.controller == "rbfnn_dob" and g.hardware == "typical" and g.delay_compensation == 1
    assert g.arm_file == str(SIX_JOINTS) and len(g.joint_names) == 6
    tuning_data = g.data["tuning"]
    assert g.score <= tuning_data["start_score"]
    assert g.margin >= tuning_data["required_margin"] * (1 - tuning.MARGIN_TOLERANCE)
    assert (out / "history.csv").stat().st_size > 0 and (out / "convergence.png").stat().st_size > 0
    run = [
        "run",
        "--urdf",
        str(SIX_JOINTS),
        "--gains",
        str(out / "gains.json"),
        "--hardware",
        "typical",
        "--duration",
        "1",
        "--out",
        str(tmp_path / "run"),
        "--quiet",
    ]
    assert exo.cli.main(run) == 0
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "ok"
    # Gains of one arm are refused on another, exit 2 naming the key.
    bad = [
        "run",
        "--urdf",
        str(LIGHT_ARM),
        "--gains",
        str(out / "gains.json"),
        "--duration",
        "0.1",
        "--out",
        str(tmp_path / "bad"),
        "--quiet",
    ]
    assert exo.cli.main(bad) == 2
    assert "key 'arm.joint_names'" in capsys.readouterr().err


def test_exo_run_gains_argument_is_checked(tmp_path, capsys):
    with pytest.raises(SystemExit):
        exo.cli.main(["run", "--urdf", str(LIGHT_ARM), "--gains", "best", "--out", str(tmp_path)])
    assert "expected fit, paper, tuned or the path of a gains file" in capsys.readouterr().err
    (tmp_path / "x.json").write_text("{}")
    assert (
        exo.cli.main(
            [
                "run",
                "--urdf",
                str(LIGHT_ARM),
                "--gains",
                str(tmp_path / "x.json"),
                "--out",
                str(tmp_path / "o"),
                "--quiet",
            ]
        )
        == 2
    )
    assert "key 'format'" in capsys.readouterr().err


def test_exo_tune_hardware_file_and_no_feasible_gains(tmp_path, capsys):
    hw = tmp_path / "hw.json"
    hw.write_text('{"sensor": {"bits": 14, "noise": 1e-4}, "actuator": {"delay": 1}}')
    out = tmp_path / "t"
    # A light arm, a hardware file and a budget of 2: the command runs it, and without any
    # feasible candidate exits 5 with the history but no gains file (or 0 with one).
    argv = [
        "tune",
        "--urdf",
        str(LIGHT_ARM),
        "--controller",
        "pid",
        "--hardware",
        str(hw),
        "--budget",
        "2",
        "--duration",
        "0.3",
        "--out",
        str(out),
        "--quiet",
        "--seeds",
        "0,1",
    ]
    rc = exo.cli.main(argv)
    text = capsys.readouterr().out
    assert "seeds [0, 1]" in text and (out / "history.csv").is_file()
    if rc == 0:
        assert exo.gain_sets.read_gains_file(out / "gains.json").hardware == json.loads(hw.read_text())
    else:
        assert rc == exo.cli.EXIT_NO_FEASIBLE_GAINS and not (out / "gains.json").exists()
        assert "no gains.json (no feasible gains)" in text
    bad = tmp_path / "bad.json"
    bad.write_text('{"sensor": 3}')
    assert exo.cli.main([*argv[:6], str(bad), *argv[7:]]) == 2
    assert f"--hardware {bad}: hardware.sensor" in capsys.readouterr().err
    bad.write_text("{")
    assert exo.cli.main([*argv[:6], str(bad), *argv[7:]]) == 2
    assert "not a JSON hardware description" in capsys.readouterr().err
