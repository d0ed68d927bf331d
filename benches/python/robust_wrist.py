"""Stage 5 of the shipped tuned preset: the wrist's Λ and K_l chosen so that its runs under
exo.hardware.typical() complete on plants near ×1.0 and ×1.3, not only on those two plants.

Why (docs/sweeps.md, "The tuned preset"): stage 3 (tune_under_delay.py) required every typical run
on the plants ×1.0 and ×1.3 to complete, each one run. Those runs are chaotic near the edge. With
stage 4's gains the passive scenario on ×1.0 saturated the wrist at ±10 N·m twice and still
completed. On plants within 1e-12 of ×1.0 it diverged in 9 of 10 runs. A change of floating-point
rounding in the dynamics (one ulp in the friction's tanh) turned that one run into a divergence as
well.

The search: a grid over the wrist's Λ and K_l, every other gain kept at the preset's. A candidate
is **robust** when every run under typical hardware (the five preset scenarios on plants ×1.0 and
×1.3, each also scaled by 1 + ε for every ε of ``PERTURBATIONS``; delay compensation = the
actuator's delay) completes. It is **feasible** when on ideal hardware every joint tracks below
the tuned PID in the 15 runs of issue 13 (five scenarios × plants ×0.7, ×1.0, ×1.3), with
reversals at the limit below 1 % of the steps. The chosen point is robust and feasible, and so
is each of its grid neighbours, so it does not sit on the edge of either. Among such points it is
the one with the smallest worst ideal-hardware ratio of the wrist's RMS to the tuned PID's.

    python benches/python/robust_wrist.py            # print the grid and the choice
    python benches/python/robust_wrist.py --write    # and record it as stage 5 of the preset file
"""

from __future__ import annotations

import argparse
import itertools
import json
import time

import exo
import numpy as np
from exo import metrics, tuning
from exo.batch import score_batch, simulate_batch
from preset_file import PRESET_FILE, record_stage

STAGE = 5
WRIST = 3
#: Relative changes of the plant mass around each typical plant. The tiny ones catch runs that
#: complete by chance; 1–3 % are the spread of a real device's identified masses.
PERTURBATIONS = (0.0, 1e-12, -1e-12, 1e-9, -1e-9, 1e-6, -1e-6, 1e-3, -1e-3, 0.01, -0.01, 0.03, -0.03)
TYPICAL_PLANTS = (1.0, 1.3)
IDEAL_PLANTS = (0.7, 1.0, 1.3)
#: The grid: Λ (1/s) and K_l (N·m·s/rad) of the wrist.
LAM = (8.0, 10.0, 12.0, 14.0, 16.0)
K_L = (0.9, 1.0, 1.1, 1.2, 1.3, 1.4)


def with_wrist(base: dict, lam: float, k_l: float) -> dict:
    gains = {k: (list(v) if isinstance(v, list) else v) for k, v in base.items()}
    gains["lam"][WRIST] = lam
    gains["k_l"][WRIST] = k_l
    return gains


def typical_completions(gains: dict, scorer: metrics.Scorer, delay: int) -> dict[str, int]:
    """Per scenario and plant, how many of the perturbed typical runs complete."""
    keys, configs = [], []
    for s, p, e in itertools.product(tuning.PRESET_SCENARIOS, TYPICAL_PLANTS, PERTURBATIONS):
        keys.append(f"{s} x{p}")
        configs.append(
            {
                "scenario": s,
                "mass_scale": p * (1.0 + e),
                "hardware": "typical",
                "seed": 0,
                "gains": {**gains, "delay_compensation": delay},
            }
        )
    done: dict[str, int] = {}
    for k, r in zip(keys, score_batch(configs, scorer)):
        done[k] = done.get(k, 0) + (r["status"] == "ok")
    return done


def ideal_ratios(gains: dict, arm: exo.ArmModel, pid_rms: np.ndarray) -> tuple[bool, float, float]:
    """(feasible, worst RMS ratio to the tuned PID over every joint, the wrist's worst ratio)."""
    lower, upper = arm.position_limits
    cases = list(itertools.product(tuning.PRESET_SCENARIOS, IDEAL_PLANTS))
    results = simulate_batch([{"scenario": s, "mass_scale": p, "gains": gains} for s, p in cases])
    feasible, ratios = True, []
    for r, pid in zip(results, pid_rms):
        sc = metrics.scores(r, arm.effort_limits, lower, upper)
        feasible &= sc["status"] == "ok" and bool(np.all(sc["chatter"] < 0.01))
        ratios.append(sc["rms"] / pid)
    ratio = np.array(ratios)
    return feasible and bool(np.all(ratio < 1.0)), float(ratio.max()), float(ratio[:, WRIST].max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--write", action="store_true", help="record the choice as stage 5 of the preset file"
    )
    args = parser.parse_args()
    t0 = time.perf_counter()
    arm = exo.ArmModel()
    scorer = metrics.Scorer(arm.effort_limits, *arm.position_limits)
    delay = exo.hardware.typical().actuator.delay
    data = json.loads(PRESET_FILE.read_text(encoding="utf-8"))
    preset = data["presets"]["rbfnn_dob"]
    start = preset["stages"][STAGE - 2]["gains"]
    cases = list(itertools.product(tuning.PRESET_SCENARIOS, IDEAL_PLANTS))
    pid = simulate_batch([{"scenario": s, "mass_scale": p, "controller": "pid_tuned"} for s, p in cases])
    pid_rms = np.array([r.rms_error() for r in pid])

    runs = len(tuning.PRESET_SCENARIOS) * len(TYPICAL_PLANTS) * len(PERTURBATIONS)
    print(f"start (stage {STAGE - 1}): typical runs completed of {runs}:")
    start_done = typical_completions(start, scorer, delay)
    print(f"  {sum(start_done.values())}", {k: v for k, v in start_done.items() if v < len(PERTURBATIONS)})
    grid = {}
    for lam, k_l in itertools.product(LAM, K_L):
        gains = with_wrist(start, lam, k_l)
        done = typical_completions(gains, scorer, delay)
        feasible, worst, wrist = ideal_ratios(gains, arm, pid_rms)
        robust = sum(done.values()) == runs
        grid[(lam, k_l)] = (robust and feasible, wrist)
        print(
            f"lam {lam:5.1f} k_l {k_l:5.2f}: typical {sum(done.values()):3d}/{runs}, ideal feasible {feasible},"
            f" worst ratio {worst:.3f}, wrist's {wrist:.3f}",
            flush=True,
        )

    def interior(i: int, j: int) -> bool:
        near = [(i + di, j + dj) for di in (-1, 0, 1) for dj in (-1, 0, 1)]
        inside = [(a, b) for a, b in near if 0 <= a < len(LAM) and 0 <= b < len(K_L)]
        return len(inside) == 9 and all(grid[(LAM[a], K_L[b])][0] for a, b in inside)

    choices = [
        (grid[(LAM[i], K_L[j])][1], LAM[i], K_L[j])
        for i in range(len(LAM))
        for j in range(len(K_L))
        if interior(i, j)
    ]
    if not choices:
        raise SystemExit("no grid point is robust and feasible with all its neighbours")
    wrist, lam, k_l = min(choices)
    print(f"chosen: lam {lam}, k_l {k_l} (wrist's worst ideal ratio to the tuned PID {wrist:.3f})")
    if not args.write:
        return
    gains = with_wrist(start, lam, k_l)
    feasible, worst, wrist = ideal_ratios(gains, arm, pid_rms)
    stage = {
        "command": "python benches/python/robust_wrist.py --write",
        "objective": worst,
        "gains": gains,
        "searched": {"lam[WY]": lam, "k_l[WY]": k_l},
        "ideal_worst_ratio_to_tuned_pid": {"all joints": worst, "WY": wrist},
        "typical_runs_completed": {"start": sum(start_done.values()), "chosen": runs, "of": runs},
        "settings": {
            "joints": ["WY"],
            "scenarios": list(tuning.PRESET_SCENARIOS),
            "ideal_plants": list(IDEAL_PLANTS),
            "typical_plants": list(TYPICAL_PLANTS),
            "perturbations": list(PERTURBATIONS),
            "delay_compensation_under_typical": delay,
            "grid": {"lam": list(LAM), "k_l": list(K_L)},
            "bounds": {"lam": [min(LAM), max(LAM)], "k_l": [min(K_L), max(K_L)]},
        },
    }
    record_stage(
        PRESET_FILE, data, STAGE, stage, "worst ideal-hardware RMS of every joint over the tuned PID's"
    )
    print(f"wrote {PRESET_FILE} in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
