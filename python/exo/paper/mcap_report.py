"""``exo report run.mcap --out DIR``: the summary, the arrays and the figures of a recorded run."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from ..recording import STEP_FIELDS
from ..result import SimResult

__all__ = ["write_report"]

_ARRAYS = ("t", *STEP_FIELDS)


def _finite_list(a: np.ndarray) -> list[float | None]:
    return [float(x) if math.isfinite(x) else None for x in np.asarray(a, dtype=float).ravel()]


def summary(res: SimResult) -> dict[str, Any]:
    """Status, steps and per-joint metrics of a run, JSON-ready."""
    steps = len(res.t)
    return {
        "controller": res.controller,
        "status": res.status,
        "reason": res.reason,
        "diverged_at": res.diverged_at,
        "steps": steps,
        "dt_s": res.dt,
        "duration_s": float(res.t[-1] + res.dt) if steps else 0.0,
        "joints": res.joint_names,
        "rms_error_rad": _finite_list(res.rms_error()) if steps else None,
        "max_abs_error_rad": _finite_list(np.max(np.abs(res.error), axis=0)) if steps else None,
        "max_abs_torque_nm": _finite_list(res.max_abs_torque()) if steps else None,
        "config": res.meta.get("config", {}),
    }


def _figures(res: SimResult, out: Path) -> list[Path]:
    """Figures from ``exo.plots`` when it exists, else a few plain ones drawn here."""
    plots: Any
    try:
        from .. import plots  # type: ignore[attr-defined,no-redef]
    except ImportError:
        plots = None
    for name in ("report_figures", "plot_result", "plot_run"):
        fn = getattr(plots, name, None) if plots is not None else None
        if callable(fn):
            made = fn(res, out)
            return [Path(p) for p in made] if isinstance(made, (list, tuple)) else []
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = []
    panels: list[tuple[str, list[tuple[str, np.ndarray | None, str]], str]] = [
        ("tracking", [("q", res.q, "-"), ("q_d", res.q_ref, "--")], "rad"),
        ("error", [("e = q − q_d", res.error, "-")], "rad"),
        ("torque", [("applied", res.tau, "-"), ("raw", res.tau_raw, ":")], "N·m"),
        (
            "observer",
            [("Q̂", res.disturbance_estimate, "-"), ("τ_h − F_ext", res.disturbance_true, "--")],
            "N·m",
        ),
    ]
    for name, series, unit in panels:
        if all(s is None for _, s, _ in series):
            continue
        fig, axes = plt.subplots(len(res.joint_names), 1, sharex=True, figsize=(8, 7))
        for j, ax in enumerate(np.atleast_1d(axes)):
            for label, s, style in series:
                if s is not None:
                    ax.plot(res.t, s[:, j], style, label=label, lw=1)
            ax.set_ylabel(f"{res.joint_names[j]} ({unit})")
            ax.grid(alpha=0.3)
        np.atleast_1d(axes)[0].legend(loc="upper right", fontsize=8)
        np.atleast_1d(axes)[-1].set_xlabel("t (s)")
        fig.suptitle(f"{res.controller}: {name} ({res.status})")
        fig.tight_layout()
        path = out / f"{name}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths


def write_report(res: SimResult, out: Path) -> list[Path]:
    """Write ``summary.json``, ``arrays.npz`` and the figures of ``res`` into ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    written = []
    s = out / "summary.json"
    s.write_text(json.dumps(summary(res), indent=2) + "\n", encoding="utf-8")
    written.append(s)
    arrays = {k: getattr(res, k) for k in _ARRAYS if getattr(res, k) is not None}
    a = out / "arrays.npz"
    np.savez_compressed(a, **arrays)
    written.append(a)
    if len(res.t):
        written += _figures(res, out)
    return written
