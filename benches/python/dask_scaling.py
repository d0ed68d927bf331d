"""exo.simulate_batch on a Dask LocalCluster: the same batch on 1 and on 2 worker processes (one
thread each) over loopback, next to the local rayon pool with 1 and 2 threads, in one run; and
the same batch scored on the workers (exo.batch.score_batch: only the scores come back, as in
exo.tune and exo.sweep).

    python benches/python/dask_scaling.py [--runs 32] [--duration 5] [--repeat 3]

Prints the median wall time and runs/s of each. The cluster start-up is not timed; each timed
call includes the pickling of configs and results and the scheduler's round trips. On a shared
machine the scaling is bounded by the cores actually free: the load (``uptime``) is printed too.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import exo


def timed(fn, repeat: int) -> float:
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def main() -> None:
    from distributed import Client, LocalCluster

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=32, help="configs in the batch")
    ap.add_argument("--duration", type=float, default=5.0, help="simulated seconds per run")
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    configs = [{"duration": args.duration, "mass_scale": 0.7 + 0.6 * i / args.runs} for i in range(args.runs)]
    exo.simulate_batch(configs[:1])  # warm-up
    arm = exo.ArmModel()
    scorer = exo.metrics.Scorer(arm.effort_limits, *arm.position_limits)
    rows = []
    for w in (1, 2):
        rows.append(
            (
                f"local rayon pool, {w} thread(s)",
                timed(lambda w=w: exo.simulate_batch(configs, workers=w), args.repeat),
            )
        )
    for w in (1, 2):
        rows.append(
            (
                f"local, scored, {w} thread(s)",
                timed(lambda w=w: exo.batch.score_batch(configs, scorer, workers=w), args.repeat),
            )
        )
    for n in (1, 2):
        with (
            LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1", dashboard_address=None
            ) as cluster,
            Client(cluster) as client,
        ):
            exo.simulate_batch(configs[:1], client=client, workers=1)  # warm-up: imports on the workers
            rows.append(
                (
                    f"LocalCluster, {n} worker(s), whole results",
                    timed(lambda c=client: exo.simulate_batch(configs, client=c, workers=1), args.repeat),
                )
            )
            rows.append(
                (
                    f"LocalCluster, {n} worker(s), scores",
                    timed(
                        lambda c=client: exo.batch.score_batch(configs, scorer, client=c, workers=1),
                        args.repeat,
                    ),
                )
            )
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    print(
        f"{args.runs} runs of {args.duration} s at 1 kHz, median of {args.repeat}; load average {load:.1f} on {os.cpu_count()} cores"
    )
    for name, t in rows:
        print(f"{name:44s} {t:7.3f} s  {args.runs / t:7.1f} runs/s")


if __name__ == "__main__":
    main()
