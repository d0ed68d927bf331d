"""Batches on a Dask cluster: :func:`simulate_batch` sends plain config dicts (no exo object
crosses the wire) in chunks to the workers of a ``dask.distributed.Client``; each worker runs its
chunk with the local :func:`exo.simulate_batch` (its own rayon pool) and the results come back in
order, equal bit for bit to a local run. Needs the ``dask`` extra (``pip install
"exo-rehab[dask]"``); see ``docs/sweeps.md`` for a multi-machine cluster."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from ._extras import require
from .errors import ValidationError
from .result import SimResult

__all__ = ["simulate_batch", "run_chunk", "chunks"]


def run_chunk(
    configs: list[dict[str, Any]],
    run_local: Callable[..., list[SimResult]],
    threads: int | None = None,
    reduce: Sequence[Callable[[SimResult], Any]] | None = None,
) -> list[Any]:
    """Runs one chunk on a worker: ``run_local`` (the local :func:`exo.simulate_batch`, pickled by
    reference, so the worker imports it from its own exo) of the configs on ``threads`` threads.
    With ``reduce`` (one picklable callable per config) the worker returns ``reduce[i](result_i)``
    instead of the whole result (e.g. the scores of :class:`exo.metrics.Scorer`)."""
    results = run_local(configs, workers=threads)
    if reduce is None:
        return results
    return [f(r) for f, r in zip(reduce, results)]


def chunks(n: int, n_workers: int, chunk_size: int | None = None) -> list[range]:
    """Index ranges splitting ``n`` configs: ``chunk_size`` each, or by default about two chunks
    per worker (so a slow chunk does not leave the other workers idle at the end)."""
    if chunk_size is None:
        chunk_size = max(1, math.ceil(n / (2 * max(1, n_workers))))
    return [range(i, min(i + chunk_size, n)) for i in range(0, n, chunk_size)]


def simulate_batch(
    configs: Sequence[Mapping[str, Any]],
    client: Any,
    *,
    prepare: Callable[[Any], Any],
    run_local: Callable[..., list[SimResult]],
    workers: int | None = None,
    chunk_size: int | None = None,
    reduce: Sequence[Callable[[SimResult], Any]] | None = None,
) -> list[Any]:
    """:func:`exo.simulate_batch` on a Dask cluster: the same results, bit for bit, in order.
    With ``reduce`` (one picklable callable per config, see :func:`run_chunk`) each result is
    reduced on its worker and only ``reduce[i](result_i)`` comes back (:func:`exo.batch.score_batch`).

    ``client`` is a ``dask.distributed.Client``; ``workers`` the threads each chunk runs on (None:
    every core of the worker's machine; give 1 when a machine runs one Dask worker per core);
    ``chunk_size`` the configs per task (default about two tasks per worker). Every config is
    validated here first, so a bad one raises :class:`exo.ValidationError` naming its index before
    anything is sent (``prepare``, the local validation; ``run_local``, the local batch: both
    passed in by :func:`exo.simulate_batch`, so that this module does not import it back).
    """
    dd = require("distributed", "dask", "simulate_batch(client=...)")
    if not isinstance(client, dd.Client):
        raise ValidationError(f"client: expected a dask.distributed.Client, got {type(client).__name__}")
    if chunk_size is not None and (
        isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1
    ):
        raise ValidationError(f"chunk_size: expected None or an integer >= 1, got {chunk_size!r}")
    if workers is not None and (
        isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1
    ):
        raise ValidationError(f"workers: expected None or an integer >= 1, got {workers!r}")
    prepare(configs)
    plain = [dict(c) for c in configs]
    if not plain:
        return []
    n_workers = len(client.scheduler_info().get("workers", {}))
    ranges = chunks(len(plain), n_workers, chunk_size)
    parts = [plain[r.start : r.stop] for r in ranges]
    if reduce is None:
        futures = client.map(run_chunk, parts, run_local=run_local, threads=workers, pure=False)
    else:
        if len(reduce) != len(plain):
            raise ValidationError(
                f"reduce: expected one callable per config ({len(plain)}), got {len(reduce)}"
            )
        reducers = [list(reduce[r.start : r.stop]) for r in ranges]
        futures = client.map(
            run_chunk, parts, [run_local] * len(parts), [workers] * len(parts), reducers, pure=False
        )
    results: list[Any] = []
    for part in client.gather(futures):
        results.extend(part)
    return results
