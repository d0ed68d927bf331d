"""Stages 3 and 4 of the shipped tuned preset: gains of some joints re-tuned so that the preset
also runs under exo.hardware.typical() at 1 kHz, with the controller's delay compensation set to
the hardware's actuation delay, while it keeps the ideal-hardware criteria of issue 13.

Why (docs/sweeps.md, "The tuned preset"): the paper's τ_h (eq. 73) is ≈ 1.1 N·m·s/rad of negative
damping on a wrist of ≈ 4 g·m², and one sample of actuation delay plus the velocity estimator's
lag leave no stabilising wrist gains that also track better than the tuned PID. With
``delay_compensation`` = the delay such gains exist (stage 3, the wrist). Stage 4 then re-tunes SP
and EP, whose stage-2 gains reverse the torque at the limit on 1.6 % of the steps under typical
hardware.

The search: CMA-ES (``cma``) over the log of K_l, Λ, K and Ξ of the joints ``--joints``, the other
gains kept at the start's. A candidate scores

    r = max over ideal runs and the searched joints of RMS / RMS(tuned PID)     (smaller is better)
    + 10 per failed run + 10 · (r − 1)⁺ + 10 · (the other joints' largest ratio − 1)⁺
    + 1000 · (reversals at the limit on ideal hardware − 0.5 %)⁺
    + 100 · (reversals at the limit under typical hardware − ``--typical-reversals``)⁺  (if given)

over the five preset scenarios on plants ×0.7, ×1.0, ×1.3 with ideal hardware (delay
compensation 0: nothing is delayed) and, as constraints, the same scenarios on plants ×1.0 and
×1.3 under typical hardware (delay compensation = the typical actuator's delay) for each of
``--seeds`` (typical hardware has no random part: every seed is the same run). Each candidate is
one exo batch per hardware setting.

    python benches/python/tune_under_delay.py --stage 3 --joints WY --generations 30 --start-from stage2.json
    python benches/python/tune_under_delay.py --stage 4 --joints SP,EP --start current --sigma0 0.3 \\
        --popsize 10 --seeds 0 --typical-reversals 0.009 --generations 25

``--start-from`` is a preset file with the starting gains (``tune_preset.py ... --out stage2.json``
for stage 3); without it the gains recorded for stage N − 1 in ``--out`` are used. The result
replaces the gains of ``--out`` and is recorded there as stage N (later stages are dropped).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import cma
import exo
import numpy as np
from exo import tuning
from exo.batch import score_batch
from exo.metrics import Scorer
from preset_file import PRESET_FILE, record_stage

DEFAULT_OUT = PRESET_FILE
PLANTS = (0.7, 1.0, 1.3)
TYPICAL_PLANTS = (1.0, 1.3)
#: The searched gains of each joint, the fixed start (``--start fixed``) and the bounds (K_l
#: N·m·s/rad, Λ 1/s, K N·m·s/rad, Ξ).
NAMES = ("k_l", "lam", "k_obs", "xi")
START = (1.5, 20.0, 0.3, 0.05)
LOWER = (0.2, 0.5, 0.005, 1e-4)
UPPER = (8.0, 300.0, 5.0, 50.0)


def column(gains: dict, name: str) -> list[float]:
    """A gain as a per-joint list of the 4 joints."""
    return [float(v) for v in np.broadcast_to(np.asarray(gains[name], dtype=float), (4,))]


def with_joints(base: dict, joints: list[int], values: np.ndarray) -> dict:
    """``base`` with K_l, Λ, K, Ξ of ``joints`` replaced by ``values`` (joint-major); per-joint lists."""
    gains = dict(base)
    per = values.reshape(len(joints), len(NAMES))
    for k, name in enumerate(NAMES):
        col = column(base, name)
        for i, j in enumerate(joints):
            col[j] = float(per[i, k])
        gains[name] = col
    return gains


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--stage", type=int, default=3, help="the stage number to record (3 or more)")
    ap.add_argument("--joints", default="WY", help="joint names whose K_l, Λ, K, Ξ are searched")
    ap.add_argument(
        "--start", choices=("fixed", "current"), default="fixed", help="x0: START or the start gains"
    )
    ap.add_argument("--generations", type=int, default=40)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--sigma0", type=float, default=1.0, help="initial CMA-ES step, in log-gain")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--seeds", default="0,1,2", help="noise seeds of the typical-hardware runs")
    ap.add_argument(
        "--typical-reversals", type=float, default=None, help="largest reversal share under typical"
    )
    ap.add_argument("--start-from", type=Path, default=None, help="a preset file with the starting gains")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args()

    arm = exo.ArmModel()
    names = arm.joint_names
    joints = [names.index(j) for j in args.joints.split(",")]
    others = [j for j in range(len(names)) if j not in joints]
    seeds = [int(s) for s in args.seeds.split(",")]
    data = json.loads(args.out.read_text(encoding="utf-8"))
    preset = data["presets"]["rbfnn_dob"]
    if args.stage < 3:
        raise SystemExit("--stage: stages 1 and 2 are exo.tune's (tune_preset.py); expected 3 or more")
    if args.start_from is not None:
        start = json.loads(args.start_from.read_text(encoding="utf-8"))["presets"]["rbfnn_dob"]["gains"]
    else:
        start = preset["stages"][args.stage - 2]["gains"]
    x0 = np.log(
        np.tile(START, len(joints))
        if args.start == "fixed"
        else [column(start, n)[j] for j in joints for n in NAMES]
    )
    delay = exo.hardware.actuation_delay("typical")
    scorer = Scorer(arm.effort_limits, *arm.position_limits)
    ideal_cases = [(p, s) for p in PLANTS for s in tuning.PRESET_SCENARIOS]
    pid = score_batch(
        [{"controller": "pid_tuned", "scenario": s, "mass_scale": p} for p, s in ideal_cases], scorer
    )
    pid_rms = [np.asarray(r["rms"]) for r in pid]

    def evaluate(x: np.ndarray) -> tuple[float, int, float, float, float, float]:
        gains = with_joints(start, joints, np.exp(x))
        ideal = score_batch(
            [
                {"controller": "rbfnn_dob", "gains": gains, "scenario": s, "mass_scale": p}
                for p, s in ideal_cases
            ],
            scorer,
        )
        typical = score_batch(
            [
                {
                    "controller": "rbfnn_dob",
                    "gains": {**gains, "delay_compensation": delay},
                    "scenario": s,
                    "mass_scale": p,
                    "hardware": "typical",
                    "seed": seed,
                }
                for p in TYPICAL_PLANTS
                for s in tuning.PRESET_SCENARIOS
                for seed in seeds
            ],
            scorer,
        )
        fails = sum(r["status"] != "ok" for r in ideal + typical)
        searched = other = chatter = 0.0
        for r, ref in zip(ideal, pid_rms):
            if r["status"] != "ok":
                continue
            ratio = np.asarray(r["rms"]) / ref
            searched = max(searched, float(ratio[joints].max()))
            other = max(other, float(ratio[others].max()))
            chatter = max(chatter, float(np.max(r["chatter"])))
        typical_chatter = max(
            (float(np.max(r["chatter"])) for r in typical if r["status"] == "ok"), default=1.0
        )
        score = (
            searched
            + 10.0 * fails
            + 10.0 * max(0.0, other - 1.0)
            + 10.0 * max(0.0, searched - 1.0)
            + 1000.0 * max(0.0, chatter - 0.005)
        )
        if args.typical_reversals is not None:
            score += 100.0 * max(0.0, typical_chatter - args.typical_reversals)
        return score, fails, searched, other, chatter, typical_chatter

    es = cma.CMAEvolutionStrategy(
        x0,
        args.sigma0,
        {
            "seed": args.seed,
            "popsize": args.popsize,
            "bounds": [list(np.log(np.tile(LOWER, len(joints)))), list(np.log(np.tile(UPPER, len(joints))))],
            "verbose": -9,
        },
    )
    best: tuple[float, np.ndarray, tuple] = (float("inf"), x0, ())
    t0 = time.perf_counter()
    evaluations = 0
    for generation in range(args.generations):
        xs = es.ask()
        scores = []
        for x in xs:
            result = evaluate(np.asarray(x))
            evaluations += 1
            scores.append(result[0])
            if result[0] < best[0]:
                best = (result[0], np.asarray(x), result)
                found = {
                    f"{n}[{names[j]}]": round(float(v), 5)
                    for (j, n), v in zip([(j, n) for j in joints for n in NAMES], np.exp(x))
                }
                print(
                    f"{time.perf_counter() - t0:6.0f} s gen {generation}: score {result[0]:.4f} (failed runs "
                    f"{result[1]}, searched/PID {result[2]:.3f}, others/PID {result[3]:.3f}, reversals "
                    f"ideal {100 * result[4]:.2f} % typical {100 * result[5]:.2f} %) {found}",
                    flush=True,
                )
        es.tell(xs, scores)
    score, x, (_, fails, searched, other, chatter, typical_chatter) = best
    if fails or searched >= 1.0 or other >= 1.0:
        raise SystemExit(
            f"no candidate met the criteria (best score {score:.4f}); the preset file is unchanged"
        )
    gains = with_joints(start, joints, np.exp(x))
    command = (
        f"python benches/python/tune_under_delay.py --stage {args.stage} --joints {args.joints} "
        f"--generations {args.generations} --seed {args.seed}"
    )
    for flag, value, default in (
        ("--start", args.start, "fixed"),
        ("--popsize", args.popsize, 8),
        ("--sigma0", args.sigma0, 1.0),
        ("--seeds", args.seeds, "0,1,2"),
        ("--typical-reversals", args.typical_reversals, None),
    ):
        if value != default:
            command += f" {flag} {value}"
    if args.start_from is not None:
        command += f" --start-from {args.start_from.name}"
    stage = {
        "command": command,
        "objective": score,
        "gains": gains,
        "searched": {
            f"{n}[{names[j]}]": float(v)
            for (j, n), v in zip([(j, n) for j in joints for n in NAMES], np.exp(x))
        },
        "ideal_worst_ratio_to_tuned_pid": {"searched joints": searched, "other joints": other},
        "worst_reversals_at_limit": {"ideal": chatter, "typical": typical_chatter},
        "settings": {
            "joints": args.joints.split(","),
            "scenarios": list(tuning.PRESET_SCENARIOS),
            "plants": list(PLANTS),
            "typical_plants": list(TYPICAL_PLANTS),
            "typical_seeds": seeds,
            "typical_reversals_bound": args.typical_reversals,
            "delay_compensation_under_typical": delay,
            "generations": args.generations,
            "popsize": args.popsize,
            "sigma0": args.sigma0,
            "evaluations": evaluations,
            "seed": args.seed,
            "start": args.start,
            "bounds": {n: [lo, hi] for n, lo, hi in zip(NAMES, LOWER, UPPER)},
        },
    }
    preset["stages"][args.stage - 2]["gains"] = start
    record_stage(
        args.out, data, args.stage, stage, "worst ideal-hardware RMS of its joints over the tuned PID's"
    )
    print(f"wrote {args.out} after {evaluations} evaluations in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
