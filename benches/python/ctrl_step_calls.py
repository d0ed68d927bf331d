"""``ctrl.step`` called from Python ``count`` times, for instruction counts per call (issue 16):

    for n in 20000 0; do
      valgrind --tool=callgrind --callgrind-out-file=/dev/null \\
        python benches/python/ctrl_step_calls.py $n 2>&1 | awk '/Collected/ {print $4}'
    done   # instructions per call: (Ir(20000) − Ir(0)) / 20000

The controller is the paper's RBFNN-DOB on the default arm; the inputs cycle through 256 seeded
float64 (4,) arrays, as benches/native/run.py's timing of the same call. ``--inner`` calls the
binding's method ``ctrl._inner.step`` instead, the floor of the Python call path.
"""

from __future__ import annotations

import argparse

import exo
import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("count", type=int, help="number of ctrl.step calls (0: set-up only)")
    parser.add_argument("--inner", action="store_true", help="call ctrl._inner.step")
    args = parser.parse_args()
    ctrl = exo.RbfnnDobController(exo.ArmModel())
    rng = np.random.default_rng(2026)
    q, qd, qr, qdr, qddr = (rng.uniform(-0.5, 0.5, (256, 4)) for _ in range(5))
    rows = [(q[k], qd[k], qr[k], qdr[k], qddr[k]) for k in range(256)]
    if args.inner:
        inner = ctrl._inner
        for k in range(args.count):
            a, b, c, d, e = rows[k & 255]
            inner.step(k * 1e-3, a, b, c, d, e, 1e-3)
    else:  # the user's form: the attribute looked up on every call
        for k in range(args.count):
            a, b, c, d, e = rows[k & 255]
            ctrl.step(k * 1e-3, a, b, c, d, e, 1e-3)


if __name__ == "__main__":
    main()
