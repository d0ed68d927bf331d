"""``exo report run.mcap --out DIR``: the summary, the arrays and the figures of a recorded run —
the same ``summary.json`` keys (:data:`exo.result.SUMMARY_KEYS`) and figure names
(:func:`exo.plots.run_figure_kinds`) as ``exo run``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from .. import plots
from ..recording import STEP_FIELDS
from ..result import SimResult

__all__ = ["write_report", "summary"]

_ARRAYS = ("t", *STEP_FIELDS)


def summary(res: SimResult) -> dict[str, Any]:
    """:meth:`exo.SimResult.summary_dict` of the recorded run, with its configuration."""
    return {**res.summary_dict(), "config": res.meta.get("config", {})}


def write_report(res: SimResult, out: Path) -> list[Path]:
    """Write ``summary.json``, ``arrays.npz`` and the figures of ``res`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    figures = plots.save_run_figures(res, out) if len(res.t) else []
    s = out / "summary.json"
    data: dict[str, Any] = summary(res)
    data["figures"] = [p.name for p in figures]
    s.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    written.append(s)
    arrays = {k: getattr(res, k) for k in _ARRAYS if getattr(res, k) is not None}
    a = out / "arrays.npz"
    np.savez_compressed(a, **arrays)
    written.append(a)
    return written + figures
