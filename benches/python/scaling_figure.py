"""Figure of the step cost over the joint count N and the hidden units H (docs/performance.md).

Reads either callgrind instruction counts per call (a text file of "op count" lines, as
written by the loop in docs/performance.md over `exo-profile step_n_N`, `step_h_H`,
`fd_aba_N`, `fd_crba_N`; the default, stable on a shared machine) or the criterion medians of
the `scaling_fd` and `scaling_step` groups (`--criterion target/criterion`, after
`cargo bench -p exo-benches --bench core -- scaling`), and fits

* the RbfnnDob step: t = a + b·N·H + c·N (the network is O(N·H), M_k and the rest O(N));
* forward dynamics: ABA t = a + b·N (O(N)); CRBA + Cholesky t = a + b·N + c·N² + d·N³;

then draws both against the measurements into docs/scaling.svg (and prints the fits).

    python benches/python/scaling_figure.py [--counts docs/scaling-instructions.txt]
        [--criterion target/criterion] [--out docs/scaling.svg]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

NS = list(range(1, 9))
HS = [32, 64, 128, 256, 512, 1024]


def median_us(root: Path, group: str, bench: str) -> float:
    """Criterion's median point estimate of one benchmark, µs."""
    path = root / group / bench / "new" / "estimates.json"
    data = json.loads(path.read_text())
    return float(data["median"]["point_estimate"]) / 1000.0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--counts", type=Path, default=Path("docs/scaling-instructions.txt"))
    parser.add_argument("--criterion", type=Path, default=None)
    parser.add_argument("--out", type=Path, default=Path("docs/scaling.svg"))
    args = parser.parse_args()

    if args.criterion is not None:
        root = args.criterion
        unit = "µs"

        def get(group: str, bench: str) -> float:
            return median_us(root, group, bench)

    else:
        counts = dict(line.split() for line in args.counts.read_text().splitlines() if line.strip())
        unit = "k instructions"

        def get(group: str, bench: str) -> float:
            op = {"scaling_fd": "fd_", "scaling_step": "step_"}[group] + bench
            return float(counts[op]) / 1000.0

    aba = np.array([get("scaling_fd", f"aba_{n}") for n in NS])
    crba = np.array([get("scaling_fd", f"crba_{n}") for n in NS])
    step_n = np.array([get("scaling_step", f"n_{n}") for n in NS])
    step_h = np.array([get("scaling_step", "n_4" if h == 128 else f"h_{h}") for h in HS])

    # Step model over both sweeps: t = a + b·N·H + c·N.
    n_all = np.array(NS + [4] * len(HS), dtype=float)
    h_all = np.array([128] * len(NS) + HS, dtype=float)
    t_all = np.concatenate([step_n, step_h])
    # Fitted on H ≤ 256: at H ≥ 512 the measured cost jumps above the model (docs/performance.md).
    fit = h_all <= 256
    design = np.column_stack([np.ones_like(n_all), n_all * h_all, n_all])
    (a, b, c), *_ = np.linalg.lstsq(design[fit], t_all[fit], rcond=None)
    print(f"step ≈ {a:.3f} + {b * 1e3:.3f}e-3·N·H + {c:.3f}·N {unit}")

    n = np.array(NS, dtype=float)
    aba_fit = np.polyfit(n, aba, 1)
    crba_fit = np.polyfit(n, crba, 3)
    print(f"ABA ≈ {aba_fit[1]:.3f} + {aba_fit[0]:.3f}·N {unit}")
    print(
        "CRBA + Cholesky ≈ " + " + ".join(f"{v:.4f}·N^{3 - i}" for i, v in enumerate(crba_fit)) + f" {unit}"
    )

    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    ax = axes[0]
    ax.plot(NS, step_n, "o", label="measured (H = 128)")
    ax.plot(NS, a + b * n * 128 + c * n, "-", label="fit a + b·N·H + c·N")
    ax.set(xlabel="joints N", ylabel=f"{unit} per step", title="RbfnnDob step over N")
    ax.legend()
    ax = axes[1]
    hs = np.array(HS, dtype=float)
    ax.plot(HS, step_h, "o", label="measured (N = 4)")
    ax.plot(HS, a + b * 4 * hs + c * 4, "-", label="fit a + b·N·H + c·N (H ≤ 256)")
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="hidden units H",
        ylabel=f"{unit} per step",
        title="RbfnnDob step over H",
    )
    ax.legend()
    ax = axes[2]
    ax.plot(NS, aba, "o", label="ABA, measured")
    ax.plot(NS, np.polyval(aba_fit, n), "-", label="ABA fit a + b·N")
    ax.plot(NS, crba, "s", label="CRBA + Cholesky, measured")
    ax.plot(NS, np.polyval(crba_fit, n), "--", label="CRBA fit, cubic in N")
    ax.set(xlabel="joints N", ylabel=f"{unit} per call", title="forward dynamics over N")
    ax.legend()
    fig.tight_layout()
    fig.savefig(args.out)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
