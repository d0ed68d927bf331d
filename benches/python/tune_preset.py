"""The shipped tuned preset: exo.tune of rbfnn_dob on the default arm at 1 kHz over the Table 2
periodic scenario and the four rehabilitation scenarios, plants ×0.7/×1.0/×1.3; then a comparison
of the tuned gains with the paper's gains, the tuned PID and computed torque, per scenario and
joint (RMS error, torque sign reversals at the limit), on every plant.

    python benches/python/tune_preset.py [--budget 120] [--out python/exo/data/tuned_gains.json]
    python benches/python/tune_preset.py --hardware ideal,typical --seeds 0   # robust to hardware too
    python benches/python/tune_preset.py --compare-only      # the table for the shipped preset
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import exo
import numpy as np
from exo import metrics, tuning

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_OUT = ROOT / "python" / "exo" / "data" / "tuned_gains.json"
PLANTS = (0.7, 1.0, 1.3)


def _hardware_arg(text: str) -> list:
    """``ideal,typical`` → [None, "typical"] (ideal = no hardware model)."""
    out = []
    for name in text.split(","):
        if name not in ("ideal", "typical"):
            raise SystemExit(f"--hardware: expected ideal and/or typical, comma-separated, got {name!r}")
        out.append(None if name == "ideal" else name)
    return out


def compare(gains: dict, hardware: str | None = None, seed: int = 0) -> str:
    """A markdown table: per scenario and plant, each controller's RMS per joint (mrad), chatter %
    (largest per joint) and status; under ``hardware`` (None: ideal) with noise seed ``seed``. The
    tuned gains run with their delay compensation set to the hardware's actuation delay."""
    arm = exo.ArmModel()
    lower, upper = arm.position_limits
    delay = exo.hardware.actuation_delay(hardware)
    rows = [
        ("rbfnn_dob tuned", {"controller": "rbfnn_dob", "gains": {**gains, "delay_compensation": delay}}),
        ("rbfnn_dob paper", {"controller": "rbfnn_dob"}),
        ("pid_tuned", {"controller": "pid_tuned"}),
        ("computed_torque", {"controller": "computed_torque"}),
    ]
    cases = [(s, p, name, cfg) for s in tuning.PRESET_SCENARIOS for p in PLANTS for name, cfg in rows]
    hw = {} if hardware is None else {"hardware": hardware, "seed": seed}
    results = exo.simulate_batch([{**cfg, **hw, "scenario": s, "mass_scale": p} for s, p, _, cfg in cases])
    names = arm.joint_names
    out = [
        "| scenario | plant | controller | "
        + " | ".join(f"RMS {n} (mrad)" for n in names)
        + " | reversals at limit % (worst joint) | status |",
        "|---|---|---|" + "---|" * len(names) + "---|---|",
    ]
    for (s, p, name, _), res in zip(cases, results):
        sc = metrics.scores(res, arm.effort_limits, lower, upper)
        rms = " | ".join(f"{1e3 * v:.3f}" for v in sc["rms"])
        out.append(f"| {s} | {p} | {name} | {rms} | {100 * np.max(sc['chatter']):.2f} | {sc['status']} |")
    return "\n".join(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--budget", type=int, default=120, help="evaluations (each 15 runs)")
    ap.add_argument("--per-joint", default="", help="gains tuned per joint, comma-separated (default none)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--sigma0", type=float, default=2.0, help="initial CMA-ES step (log-gain range = 10)")
    ap.add_argument("--start-from", type=Path, default=None, help="start at the gains of this preset file")
    ap.add_argument("--hardware", default="ideal", help="hardware settings of the objective: ideal,typical")
    ap.add_argument("--plants", default="0.7,1.0,1.3", help="plant mass scales of the objective")
    ap.add_argument("--hardware-plants", default=None, help="plant mass scales of the runs with hardware")
    ap.add_argument("--seeds", default="0", help="noise seeds of the runs with hardware, comma-separated")
    ap.add_argument("--workers", type=int, default=None, help="threads of each batch (default: every core)")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--figure", default=None, help="stem of the convergence figure")
    ap.add_argument("--compare-only", action="store_true", help="only print the table for --out's preset")
    args = ap.parse_args()
    if not args.compare_only:
        per = [g for g in args.per_joint.split(",") if g]
        initial = None
        if args.start_from is not None:
            initial = json.loads(args.start_from.read_text(encoding="utf-8"))["presets"]["rbfnn_dob"]["gains"]
        hardware = _hardware_arg(args.hardware)
        seeds = [int(k) for k in args.seeds.split(",") if k]
        t0 = time.perf_counter()
        res = exo.tune(
            exo.ArmModel(),
            "rbfnn_dob",
            scenarios=tuning.PRESET_SCENARIOS,
            dt=1e-3,
            plants=[float(p) for p in args.plants.split(",")],
            budget=args.budget,
            per_joint=per,
            seed=args.seed,
            sigma0=args.sigma0,
            initial=initial,
            hardware=hardware,
            seeds=seeds,
            hardware_plants=None
            if args.hardware_plants is None
            else [float(p) for p in args.hardware_plants.split(",")],
            workers=args.workers,
            start="paper",  # the preset's search: from the paper's gains, absolute bounds
        )
        wall = time.perf_counter() - t0
        command = f"python benches/python/tune_preset.py --budget {args.budget} --seed {args.seed} --sigma0 {args.sigma0}"
        if per:
            command += f" --per-joint {','.join(per)}"
        if args.plants != "0.7,1.0,1.3":
            command += f" --plants {args.plants}"
        if args.hardware != "ideal":
            command += f" --hardware {args.hardware} --seeds {args.seeds}"
            if args.hardware_plants is not None:
                command += f" --hardware-plants {args.hardware_plants}"
        if initial is not None:
            command += f" --start-from {args.start_from.name} (its gains: {json.dumps(initial)})"
        data = {
            "about": "Tuned gains for the default arm (height 1.75 m, mass 75 kg), keyword arguments of "
            "exo.RbfnnDobController, found by exo.tune; reproduce with `command`.",
            "presets": {
                "rbfnn_dob": {
                    "gains": res.gains,
                    "objective": res.objective,
                    "initial_objective": res.initial_objective,
                    "infeasible_candidates": res.infeasible,
                    "settings": res.settings,
                    "command": command,
                }
            },
        }
        args.out.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
        if args.figure:
            res.plot(args.figure)
        best = res.history.loc[res.history["objective"].idxmin()]
        print(
            f"wrote {args.out} in {wall:.0f} s: objective {res.objective:.4g} (start {res.initial_objective:.4g})"
        )
        print(
            f"worst run of the best: {best['worst_scenario']} x{best['worst_plant']}; infeasible candidates {res.infeasible}"
        )
        print(f"gains {res.gains}")
        gains = res.gains
    else:
        gains = json.loads(args.out.read_text(encoding="utf-8"))["presets"]["rbfnn_dob"]["gains"]
    print(compare(gains))
    print()
    print("Under exo.hardware.typical(), seed 0:")
    print(compare(gains, "typical", 0))


if __name__ == "__main__":
    main()
