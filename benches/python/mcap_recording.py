"""The cost of MCAP recording per control step: exo.simulate with and without ``record=``, the
same runs interleaved, medians (docs/performance.md, "MCAP recording"). Three clocks: the control
loop's thread CPU time (what recording costs the loop: it only queues each step), the process CPU
time (also the writer thread's encoding, zstd and I/O) and the wall time. Every run records
every channel, /tf at 100 Hz and the scene included; protobuf (the default), protobuf at float32
(``precision="float32"``) and JSON side by side.

    cargo build --release -p exo-py && cp target/release/lib_core.so python/exo/_core.abi3.so
    PYTHONPATH=$PWD/python python benches/python/mcap_recording.py [--repeats 9] [--duration 20]
"""

from __future__ import annotations

import argparse
import os
import statistics
import tempfile
import time

import exo


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=9)
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    args = ap.parse_args()
    arm = exo.ArmModel()
    steps = round(args.duration / args.dt)
    clocks = (time.thread_time, time.process_time, time.perf_counter)
    # label → (encoding, precision)
    variants = {
        "protobuf": ("protobuf", "float64"),
        "pb float32": ("protobuf", "float32"),
        "json": ("json", "float64"),
    }
    encodings = tuple(variants)
    times: dict[str | None, list[tuple[float, ...]]] = {None: [], **{e: [] for e in encodings}}
    sizes: dict[str, int] = {}
    with tempfile.TemporaryDirectory() as d:
        for _ in range(args.repeats):
            for enc in times:
                record = (
                    None
                    if enc is None
                    else exo.McapRecorder(
                        os.path.join(d, f"{enc}.mcap"), encoding=variants[enc][0], precision=variants[enc][1]
                    )
                )
                ctrl = exo.RbfnnDobController(arm)
                t0 = [c() for c in clocks]
                exo.simulate(arm, ctrl, duration=args.duration, dt=args.dt, record=record)
                times[enc].append(tuple(c() - s for c, s in zip(clocks, t0)))
        sizes = {e: os.path.getsize(os.path.join(d, f"{e}.mcap")) for e in encodings}
    print(
        f"{steps} control steps (dt = {args.dt * 1e3:g} ms), {args.repeats} interleaved repeats, medians, µs/step:"
    )
    print(f"  {'clock':<22}{'simulate':>10}" + "".join(f"{'+ ' + e:>14}{'cost':>8}" for e in encodings))
    for i, name in enumerate(("loop thread CPU", "process CPU (all)", "wall")):
        a = statistics.median(x[i] for x in times[None]) / steps * 1e6
        row = f"  {name:<22}{a:10.2f}"
        for e in encodings:
            b = statistics.median(x[i] for x in times[e]) / steps * 1e6
            row += f"{b:14.2f}{b - a:8.2f}"
        print(row)
    for e in encodings:
        size = sizes[e]
        print(f"  {e} file: {size / 1e6:.2f} MB ({size / steps:.0f} bytes/step, zstd level 1)")


if __name__ == "__main__":
    main()
