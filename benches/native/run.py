"""Driver of benches/native/run.sh: one run, one table of exo beside native pinocchio and MuJoCo.

Order: the native program (pinocchio ABA/RNEA/CRBA, MuJoCo RK4 mj_step), exo's criterion groups
for the same operations, the native program again, exo's ``ctrl.step`` from Python. Prints each
native median of both native runs, exo's criterion medians, their ratios, and the largest
difference between exo's M(q) and each library's at the same q (the arm is the same arm).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time
from pathlib import Path

import exo
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
#: exo's criterion benchmarks (benches/benches/core.rs) beside each native anchor.
CRITERION = {
    "rbfnn_dob_step": "controller/rbfnn_dob_step",
    "forward_dynamics": "dynamics/forward_dynamics",
    "inverse_dynamics": "dynamics/inverse_dynamics",
    "mass_matrix": "dynamics/mass_matrix",
    "step_rk4": "closed_loop/step_rk4",
}
#: (exo row, native anchor, goals of issue 16: exo ≤ x µs, and anchor / exo ≥ r).
ROWS = [
    ("rbfnn_dob_step", None, 0.5, None),
    ("forward_dynamics", "pin_aba_ns", 0.3, 3.0),
    ("inverse_dynamics", "pin_rnea_ns", 0.16, 3.0),
    ("mass_matrix", "pin_crba_ns", 0.13, 1.5),
    ("step_rk4", "mj_step_rk4_ns", 2.0, 3.0),
]


def native(binary: str, model: Path, urdf: Path, reps: int, calls: int) -> tuple[dict, dict]:
    """Times (ns) and M matrices printed by the native program."""
    out = subprocess.run(
        [binary, str(model), str(urdf), str(reps), str(calls)], check=True, capture_output=True, text=True
    ).stdout
    times, mats = {}, {"pin": {}, "mj": {}}
    for line in out.splitlines():
        f = line.split()
        if f[0] == "time":
            times[f[1]] = float(f[2])
        elif f[0] == "M":
            mats[f[1]][int(f[2]), int(f[3])] = float(f[4])
        else:
            print("  " + line)
    return times, {k: np.array([[v[i, j] for j in range(4)] for i in range(4)]) for k, v in mats.items()}


def criterion(quick: bool) -> dict[str, float]:
    """exo's criterion medians (ns) of the rows, run now."""
    pattern = "^(" + "|".join(CRITERION.values()) + ")$"
    extra = ["--warm-up-time", "1", "--measurement-time", "2"] if quick else []
    subprocess.run(
        ["cargo", "bench", "-q", "-p", "exo-benches", "--bench", "core", "--", pattern, *extra],
        check=True,
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
    )
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    res = {}
    for row, name in CRITERION.items():
        est = json.loads((target / "criterion" / name / "new" / "estimates.json").read_text())
        res[row] = est["median"]["point_estimate"]
    return res


def ctrl_step_python(calls: int, reps: int) -> float:
    """Median over ``reps`` of µs per ``ctrl.step`` call from Python on seeded numpy states."""
    ctrl = exo.RbfnnDobController(exo.ArmModel())
    rng = np.random.default_rng(2026)
    q, qd, qr, qdr, qddr = (rng.uniform(-0.5, 0.5, (256, 4)) for _ in range(5))
    rows = [(q[k], qd[k], qr[k], qdr[k], qddr[k]) for k in range(256)]
    per = []
    for _ in range(reps):
        t0 = time.perf_counter()
        for k in range(calls):
            a, b, c, d, e = rows[k & 255]
            ctrl.step(k * 1e-3, a, b, c, d, e, 1e-3)
        per.append((time.perf_counter() - t0) / calls * 1e6)
    return statistics.median(per)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--native", required=True, help="the native program built by run.sh")
    parser.add_argument("--quick", action="store_true", help="shorter runs (a check, not a measurement)")
    args = parser.parse_args()
    reps, calls = (7, 20000) if args.quick else (31, 100000)
    import pinocchio as pin

    print(f"exo {exo.__version__} from {Path(exo.__file__).parent}")
    urdf_text = exo.ArmModel().to_urdf()
    with tempfile.TemporaryDirectory() as tmp:
        urdf, model = Path(tmp) / "arm.urdf", Path(tmp) / "arm_pinocchio.txt"
        urdf.write_text(urdf_text)
        pin.buildModelFromXML(urdf_text).saveToText(str(model))
        print(f"native run 1 ({time.strftime('%H:%M:%S', time.gmtime())} UTC):")
        t1, mats = native(args.native, model, urdf, reps, calls)
        print("exo criterion ...")
        ex = criterion(args.quick)
        print(f"native run 2 ({time.strftime('%H:%M:%S', time.gmtime())} UTC):")
        t2, _ = native(args.native, model, urdf, reps, calls)
    py = ctrl_step_python(calls // 5, reps)

    q0 = np.array([0.3 - 0.2 * j for j in range(4)])
    m_exo = exo.ArmModel().mass_matrix(q0)
    for lib, m in mats.items():
        print(
            f"M(q) agreement at q = {q0.tolist()}: max |M_exo − M_{lib}| = {np.abs(m_exo - m).max():.2e} "
            f"(max |M| {np.abs(m_exo).max():.3f})"
        )
    print(f"load average {os.getloadavg()[0]:.2f}")
    print()
    print("| what | exo (µs) | native anchor (µs), run 1 / run 2 | anchor / exo | goal | met |")
    print("|---|---|---|---|---|---|")
    for row, anchor, goal, ratio_goal in ROWS:
        e = ex[row] / 1e3
        met = "yes" if e <= goal else "no"
        if anchor is None:
            a_txt, r_txt, g_txt = "—", "—", f"≤ {goal} µs"
        else:
            a1, a2 = t1[anchor] / 1e3, t2[anchor] / 1e3
            ratio = (a1 + a2) / 2 / e
            a_txt, r_txt = f"{anchor.removesuffix('_ns')} {a1:.3f} / {a2:.3f}", f"{ratio:.2f}×"
            g_txt = f"≤ {goal} µs, ≥ {ratio_goal}×"
            met += " / " + ("yes" if ratio >= ratio_goal else "no")
        print(f"| {row} | {e:.3f} | {a_txt} | {r_txt} | {g_txt} | {met} |")
    print(f"| ctrl.step from Python | {py:.3f} | — | — | ≤ 1.5 µs | {'yes' if py <= 1.5 else 'no'} |")


if __name__ == "__main__":
    main()
