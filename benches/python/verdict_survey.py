"""The verdicts of `exo check` over the project's description files (issue 29's "Shown by": the
share of arms on which the fitted RBFNN-DOB and the fitted PID each get ``runs`` under a hardware
preset at 1 kHz). Prints one line per arm and controller and the shares; `--json FILE` keeps them.

    python benches/python/verdict_survey.py --hardware typical
"""

from __future__ import annotations

import argparse
import json
import sys
import time
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests"))

import exo  # noqa: E402
import lab_arms  # noqa: E402
from own_arms import ARMS  # noqa: E402

DATA = ROOT / "tests" / "data" / "urdf"


def arms() -> dict[str, exo.ArmModel]:
    out: dict[str, exo.ArmModel] = {}
    for name in lab_arms.LAB_ARMS:
        out[f"lab:{name}"] = lab_arms.load(name)
    for name, (file, options, _n) in ARMS.items():
        out[f"own:{name}"] = exo.ArmModel.from_urdf(DATA / file, **options)
    for path in sorted(DATA.glob("lab_*.urdf")):
        try:
            out[f"file:{path.stem}"] = exo.ArmModel.from_urdf(path)
        except exo.ExoError as e:
            print(f"skip {path.name}: {e}", file=sys.stderr)
    return out


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--hardware", default="typical")
    p.add_argument("--dt", type=float, default=1e-3)
    p.add_argument("--json", default=None)
    args = p.parse_args()
    hw = None if args.hardware == "ideal" else args.hardware
    rows = []
    for name, arm in arms().items():
        t = time.perf_counter()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            a = exo.assess(arm, controller=["rbfnn_dob", "pid"], hardware=hw, dt=args.dt)
        took = time.perf_counter() - t
        for c in a.controllers.values():
            rows.append(
                {
                    "arm": name,
                    "joints": arm.n_joints,
                    "controller": c.name,
                    "verdict": c.verdict,
                    "reasons": c.reasons[:3],
                    "arm_verdict": a.verdict,
                    "seconds": took,
                }
            )
            print(
                f"{name:32s} {arm.n_joints} {c.name:10s} {c.verdict:9s} {took:6.1f} s  {'; '.join(c.reasons[:2])}"
            )
    for ctrl in ("rbfnn_dob", "pid"):
        mine = [r for r in rows if r["controller"] == ctrl]
        runs = sum(r["verdict"] == "runs" for r in mine)
        print(f"{ctrl}: runs on {runs} of {len(mine)} arms ({args.hardware}, dt = {args.dt:g} s)")
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
