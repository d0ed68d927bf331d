"""Stage 3 of the shipped tuned preset: the wrist (WY) gains that keep the preset stable under
exo.hardware.typical() at 1 kHz, with the controller's delay compensation set to the hardware's
actuation delay, while it keeps the ideal-hardware criteria of issue 13.

Why a stage of its own (docs/sweeps.md, "The tuned preset under typical hardware"): the paper's τ_h
(eq. 73) is ≈ 1.1 N·m·s/rad of negative damping on a wrist of ≈ 4 g·m², and one sample of
actuation delay plus the velocity estimator's lag leave no stabilising wrist gains that also track
better than the tuned PID. With ``delay_compensation`` = the delay such gains exist.

The search: CMA-ES (``cma``) over the log of WY's K_l, Λ, K and Ξ, the other joints' gains kept at
stage 2's. A candidate scores

    max over ideal runs of RMS_WY / RMS_WY(tuned PID)                 (smaller is better)
    + 10 per failed run + 10 · excess over 1 of another joint's ratio + 1000 · reversals over 0.5 %

over the five preset scenarios on plants ×0.7, ×1.0, ×1.3 with ideal hardware (delay
compensation 0: nothing is delayed) and, as constraints, the same scenarios on plants ×1.0 and
×1.3 under typical hardware with noise seeds 0, 1, 2 (delay compensation = the typical actuator's
delay). Each candidate is 45 full-length runs in one exo batch per hardware setting.

    python benches/python/tune_wrist_delay.py [--generations 40] [--start-from stage2.json]

``--start-from`` is a preset file of stage 2 (``tune_preset.py ... --out stage2.json``); without it
the stage-2 gains recorded in ``--out`` are used. The result replaces the gains of ``--out`` and
is recorded there as stage 3.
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

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_OUT = ROOT / "python" / "exo" / "data" / "tuned_gains.json"
PLANTS = (0.7, 1.0, 1.3)
TYPICAL_PLANTS = (1.0, 1.3)
SEEDS = (0, 1, 2)
WRIST = 3
#: The searched WY gains, their start and their bounds (K_l N·m·s/rad, Λ 1/s, K N·m·s/rad, Ξ).
NAMES = ("k_l", "lam", "k_obs", "xi")
START = (1.5, 20.0, 0.3, 0.05)
LOWER = (0.2, 0.5, 0.005, 1e-4)
UPPER = (8.0, 300.0, 5.0, 50.0)


def with_wrist(base: dict, values: np.ndarray) -> dict:
    """``base`` (stage 2's gains) with WY's K_l, Λ, K, Ξ replaced; per-joint lists."""
    gains = dict(base)
    for name, v in zip(NAMES, values):
        column = list(np.broadcast_to(np.asarray(base[name], dtype=float), (4,)))
        column[WRIST] = float(v)
        gains[name] = column
    return gains


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--generations", type=int, default=40)
    ap.add_argument("--popsize", type=int, default=8)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--start-from", type=Path, default=None, help="stage 2's preset file")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    args = ap.parse_args()

    data = json.loads(args.out.read_text(encoding="utf-8"))
    preset = data["presets"]["rbfnn_dob"]
    if args.start_from is not None:
        stage2 = json.loads(args.start_from.read_text(encoding="utf-8"))["presets"]["rbfnn_dob"]["gains"]
    else:
        stage2 = preset["stages"][1]["gains"]
    delay = exo.hardware.typical().actuator.delay
    arm = exo.ArmModel()
    scorer = Scorer(arm.effort_limits, *arm.position_limits)
    ideal_cases = [(p, s) for p in PLANTS for s in tuning.PRESET_SCENARIOS]
    pid = score_batch(
        [{"controller": "pid_tuned", "scenario": s, "mass_scale": p} for p, s in ideal_cases], scorer
    )
    pid_rms = [np.asarray(r["rms"]) for r in pid]

    def evaluate(x: np.ndarray) -> tuple[float, int, float, float, float]:
        gains = with_wrist(stage2, np.exp(x))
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
                for seed in SEEDS
            ],
            scorer,
        )
        fails = sum(r["status"] != "ok" for r in ideal + typical)
        wy = other = chatter = 0.0
        for r, ref in zip(ideal, pid_rms):
            if r["status"] != "ok":
                continue
            ratio = np.asarray(r["rms"]) / ref
            wy = max(wy, float(ratio[WRIST]))
            other = max(other, float(np.delete(ratio, WRIST).max()))
            chatter = max(chatter, float(np.max(r["chatter"])))
        score = (
            wy
            + 10.0 * fails
            + 10.0 * max(0.0, other - 1.0)
            + 10.0 * max(0.0, wy - 1.0)
            + 1000.0 * max(0.0, chatter - 0.005)
        )
        return score, fails, wy, other, chatter

    es = cma.CMAEvolutionStrategy(
        np.log(START),
        1.0,
        {
            "seed": args.seed,
            "popsize": args.popsize,
            "bounds": [list(np.log(LOWER)), list(np.log(UPPER))],
            "verbose": -9,
        },
    )
    best: tuple[float, np.ndarray, tuple] = (float("inf"), np.log(START), ())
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
                print(
                    f"{time.perf_counter() - t0:6.0f} s gen {generation}: score {result[0]:.4f} "
                    f"(failed runs {result[1]}, WY/PID {result[2]:.3f}, others/PID {result[3]:.3f}) "
                    f"WY {dict(zip(NAMES, np.exp(x).round(5).tolist()))}",
                    flush=True,
                )
        es.tell(xs, scores)
    score, x, (_, fails, wy, other, chatter) = best
    if fails or wy >= 1.0 or other >= 1.0:
        raise SystemExit(
            f"no candidate met the criteria (best score {score:.4f}); the preset file is unchanged"
        )
    gains = with_wrist(stage2, np.exp(x))
    command = f"python benches/python/tune_wrist_delay.py --generations {args.generations} --seed {args.seed}"
    if args.popsize != 8:
        command += f" --popsize {args.popsize}"
    if args.start_from is not None:
        command += f" --start-from {args.start_from.name}"
    stage = {
        "command": command,
        "objective": score,
        "gains": gains,
        "searched": {f"{n}[WY]": float(v) for n, v in zip(NAMES, np.exp(x))},
        "ideal_worst_ratio_to_tuned_pid": {"WY": wy, "other joints": other},
        "worst_reversals_at_limit_ideal": chatter,
        "settings": {
            "scenarios": list(tuning.PRESET_SCENARIOS),
            "plants": list(PLANTS),
            "typical_plants": list(TYPICAL_PLANTS),
            "typical_seeds": list(SEEDS),
            "delay_compensation_under_typical": delay,
            "generations": args.generations,
            "popsize": args.popsize,
            "evaluations": evaluations,
            "seed": args.seed,
            "start": dict(zip(NAMES, START)),
            "bounds": {n: [lo, hi] for n, lo, hi in zip(NAMES, LOWER, UPPER)},
        },
    }
    preset["stages"] = preset["stages"][:2] + [stage]
    preset["stages"][1]["gains"] = stage2
    preset["gains"] = gains
    preset["objective"] = score
    preset["objective_meaning"] = (
        "stage 3's: worst ideal-hardware wrist RMS over the tuned PID's (stages 1-2: exo.tune's objective, "
        "in their entries)"
    )
    preset["command"] = " && ".join(s["command"] for s in preset["stages"])
    args.out.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    print(f"wrote {args.out} after {evaluations} evaluations in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
