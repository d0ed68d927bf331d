"""Figures of a run (matplotlib): the paper's Figs. 4–7 and the terms of the Lyapunov function V2.

Every ``fig_*`` function returns a :class:`matplotlib.figure.Figure` of a fixed size and, given a
path stem ``path`` (``"out/tracking"``), also writes ``path.png`` and ``path.svg`` (see
:func:`save`). The figures are built without :mod:`matplotlib.pyplot` — no window opens, no GUI
backend is needed, and nothing is kept alive by pyplot's figure registry, so figures are freed
when dropped. In Jupyter a returned figure displays itself; in a script save it (``path=`` or
``fig.savefig``).

- :func:`fig_tracking` — Fig. 4: q and q_d, and the error e = q − q_d, per joint;
- :func:`fig_torque` — Fig. 5: the controller torque per joint, with the effort limits;
- :func:`fig_disturbance` — Fig. 6: the observer's Q̂ against the true external torque τ_h − F_ext;
- :func:`fig_compare` — Fig. 7: several runs overlaid per joint;
- :func:`fig_stability` — ‖z‖, ‖Q̃‖, ‖ω̂‖ over time, the terms of V2 (eq. (60)).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import ValidationError

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from .coupled import CoupledResult
    from .model import ArmModel
    from .result import SimResult

__all__ = [
    "KINDS",
    "fig_tracking",
    "fig_torque",
    "fig_disturbance",
    "fig_compare",
    "fig_stability",
    "fig_coupled",
    "save_coupled_figure",
    "plot",
    "run_figure_kinds",
    "save",
    "save_run_figures",
]

#: Resolution of the PNG files, dots per inch.
DPI: int = 120
#: Size of every figure, inches (width, height): the PNG is 1200 × 960 pixels at :data:`DPI`.
FIGSIZE: tuple[float, float] = (10.0, 8.0)
#: A line is drawn with at most about this many points (min/max per bucket, so that chatter and
#: peaks survive the thinning).
MAX_POINTS: int = 2000
#: The formats :func:`save` writes by default.
FORMATS: tuple[str, ...] = ("png", "svg")

_COLORS = ("C0", "C3", "C2", "C1", "C4", "C5", "C6", "C7")


def _figure(nrows: int, ncols: int, sharex: bool = True) -> tuple[Figure, np.ndarray]:
    from matplotlib.figure import Figure

    # Fixed margins rather than a constrained layout: the layout engine doubles the rendering time.
    fig = Figure(figsize=FIGSIZE, dpi=DPI)
    axes = fig.subplots(nrows, ncols, sharex=sharex, squeeze=False)
    fig.subplots_adjust(left=0.08, right=0.985, bottom=0.065, top=0.925, hspace=0.18, wspace=0.24)
    return fig, axes


def _thin(t: np.ndarray, y: np.ndarray, max_points: int = MAX_POINTS) -> tuple[np.ndarray, np.ndarray]:
    """At most ~``max_points`` points of (t, y): each bucket keeps its minimum and its maximum in
    time order, so the envelope of a chattering signal is drawn as it is (plain striding could
    alias a ±limit chatter into a constant)."""
    n = len(t)
    if n <= max_points:
        return t, y
    size = int(np.ceil(n / (max_points // 2)))
    m = n // size
    head_t = t[: m * size].reshape(m, size)
    head_y = y[: m * size].reshape(m, size)
    i_min = np.argmin(head_y, axis=1)
    i_max = np.argmax(head_y, axis=1)
    lo = np.minimum(i_min, i_max)
    hi = np.maximum(i_min, i_max)
    rows = np.arange(m)
    tt = np.stack([head_t[rows, lo], head_t[rows, hi]], axis=1).ravel()
    yy = np.stack([head_y[rows, lo], head_y[rows, hi]], axis=1).ravel()
    if tt[-1] != t[-1]:  # always end at the last sample
        tt = np.append(tt, t[-1])
        yy = np.append(yy, y[-1])
    return tt, yy


def _line(ax: Axes, t: np.ndarray, y: np.ndarray, **kw: Any) -> None:
    tt, yy = _thin(np.asarray(t, dtype=float), np.asarray(y, dtype=float))
    ax.plot(tt, yy, **kw)


#: What a figure reads of a run: an :class:`exo.SimResult` (checked by shape, not by class, so that
#: this module does not import :mod:`exo.result`, whose ``SimResult.plot`` calls into it).
_RESULT_FIELDS = ("t", "q", "q_ref", "qd", "tau", "tau_raw", "status", "diverged_at", "joint_names", "meta")


def _check_result(where: str, res: Any) -> SimResult:
    if not all(hasattr(res, f) for f in _RESULT_FIELDS):
        raise ValidationError(f"{where}: expected an exo.SimResult, got {type(res).__name__}")
    return res


def _describe(res: SimResult) -> str:
    scenario = res.meta.get("scenario")
    head = f"{res.controller}" + (f", scenario {scenario}" if scenario else "")
    return head + (f" — {_status(res)}" if not res.ok else "")


def _status(res: SimResult) -> str:
    if res.ok:
        return "ok"
    at = res.diverged_at if res.diverged_at is not None else (res.t[-1] if len(res.t) else 0.0)
    return f"{res.status} at t = {at:.3f} s"


def _mark_divergence(axes: Sequence[Axes], res: SimResult, color: str = "k") -> None:
    if res.ok or res.diverged_at is None:
        return
    for ax in axes:
        ax.axvline(res.diverged_at, color=color, linestyle=":", linewidth=1.0)


#: Longest joint name written into a y label; a longer one (a URDF's "left_shoulder_abduction")
#: goes into the axes' title so that the labels of stacked rows do not overlap.
_SHORT_NAME = 6


def _joint_label(ax: Axes, name: str, quantity: str) -> None:
    """Names the joint of a row: in the y label beside ``quantity`` when short, else in the title."""
    if len(name) <= _SHORT_NAME:
        ax.set_ylabel(f"{name}  {quantity}")
    else:
        ax.set_ylabel(quantity)
        ax.set_title(name, loc="left", fontsize="small", pad=2)


def _joint_names(res: SimResult) -> list[str]:
    names = list(res.joint_names)
    return names if len(names) == res.q.shape[1] else [f"joint {i + 1}" for i in range(res.q.shape[1])]


def _xlim(axes: np.ndarray, t_end: float) -> None:
    if t_end > 0:
        for ax in axes.ravel():
            ax.set_xlim(0.0, t_end)


def _ylim(ax: Axes, series: list[np.ndarray]) -> None:
    lo = min(float(np.min(y)) for y in series)
    hi = max(float(np.max(y)) for y in series)
    pad = 0.06 * (hi - lo) if hi > lo else max(abs(hi), 1e-6) * 0.1
    ax.set_ylim(lo - pad, hi + pad)


def _log_ylim(ax: Axes, y: np.ndarray) -> None:
    """A log axis that starts near the smallest values the run really reaches (the 1st percentile
    of the positive values), not at a zero of the first step. Non-finite values (a norm that
    overflowed as a run diverged) and limits beyond the float range are left out."""
    pos = y[(y > 0) & np.isfinite(y)]
    if len(pos):
        lo = float(np.percentile(pos, 1.0))
        hi = float(np.max(pos))
        bottom, top = np.floor(np.log10(lo)), min(np.ceil(np.log10(hi) + 1e-12), 300.0)
        ax.set_ylim(10.0**bottom, 10.0 ** max(top, bottom + 1))


def save(fig: Figure, stem: str | os.PathLike[str], formats: Sequence[str] = FORMATS) -> list[Path]:
    """Write ``fig`` to ``stem.png`` (:data:`DPI`, the fixed :data:`FIGSIZE`, so the pixel size is
    known in advance) and ``stem.svg`` — or the ``formats`` given; creates the parent directory.
    Returns the paths written."""
    stem = Path(stem)
    unknown = [f for f in formats if f not in ("png", "svg", "pdf")]
    if unknown or not formats:
        raise ValidationError(f"formats: expected some of 'png', 'svg', 'pdf', got {list(formats)!r}")
    stem.parent.mkdir(parents=True, exist_ok=True)
    written = []
    for fmt in formats:
        path = stem.with_name(stem.name + "." + fmt)
        fig.savefig(path, format=fmt, dpi=DPI, metadata={"Date": None} if fmt == "svg" else None)
        written.append(path)
    return written


def _finish(fig: Figure, path: str | os.PathLike[str] | None, formats: Sequence[str]) -> Figure:
    if path is not None:
        save(fig, path, formats)
    return fig


def fig_tracking(
    res: SimResult, path: str | os.PathLike[str] | None = None, formats: Sequence[str] = FORMATS
) -> Figure:
    """The paper's Fig. 4: per joint, the angle q and the reference q_d (left, rad) and the error
    e = q − q_d (right, rad) against time (s). A diverged run is drawn up to its divergence, marked
    by a dotted line and "diverged at t = …" in the title."""
    res = _check_result("fig_tracking", res)
    fig, axes = _figure(res.q.shape[1], 2)
    t = res.t
    for i, name in enumerate(_joint_names(res)):
        ax, ax_e = axes[i]
        _line(ax, t, res.q_ref[:, i], color="k", linestyle="--", linewidth=1.0, label="q_d (reference)")
        _line(ax, t, res.q[:, i], color="C0", linewidth=1.2, label="q (joint angle)")
        _joint_label(ax, name, "q (rad)")
        _line(ax_e, t, res.error[:, i], color="C3", linewidth=1.0, label="e = q − q_d")
        ax_e.axhline(0.0, color="0.6", linewidth=0.6)
        _joint_label(ax_e, name, "e (rad)")
        _mark_divergence((ax, ax_e), res)
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[0, 1].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    _xlim(axes, float(res.meta.get("duration", t[-1] if len(t) else 0.0)))
    fig.suptitle(f"Tracking (Fig. 4): {_describe(res)}")
    return _finish(fig, path, formats)


def _effort(res: SimResult, model: ArmModel | None, limits: Any) -> np.ndarray | None:
    if limits is None and model is not None:
        limits = model.params()["effort"]
    if limits is None:
        limits = res.meta.get("effort")
    if limits is None:
        return None
    n = res.q.shape[1]
    try:
        lim = np.broadcast_to(np.asarray(limits, dtype=float), (n,))
    except (TypeError, ValueError):
        raise ValidationError(f"limits: expected a number or {n} numbers (N·m), got {limits!r}") from None
    if not np.all(np.isfinite(lim)) or np.any(lim <= 0):
        raise ValidationError(f"limits: expected finite numbers > 0 (N·m), got {limits!r}")
    return lim


def fig_torque(
    res: SimResult,
    path: str | os.PathLike[str] | None = None,
    formats: Sequence[str] = FORMATS,
    *,
    model: ArmModel | None = None,
    limits: Any = None,
) -> Figure:
    """The paper's Fig. 5: the applied torque τ_c per joint (N·m) against time (s); the controller's
    raw output where saturation changed it; the effort limits ±τ_max as dashed lines when known —
    from ``limits`` (N·m, scalar or per joint), the ``model``'s effort limits, or the plant's limits
    that :func:`exo.simulate` records in ``res.meta["effort"]``."""
    res = _check_result("fig_torque", res)
    lim = _effort(res, model, limits)
    fig, axes = _figure(res.q.shape[1], 1)
    t = res.t
    clipped = np.abs(res.tau_raw - res.tau) > 1e-9 * (1.0 + np.abs(res.tau))
    for i, name in enumerate(_joint_names(res)):
        ax = axes[i, 0]
        if clipped[:, i].any():
            _line(ax, t, res.tau_raw[:, i], color="0.65", linewidth=0.8, label="τ raw (before saturation)")
        _line(ax, t, res.tau[:, i], color="C0", linewidth=1.0, label="τ applied")
        if lim is not None:
            for sign in (1.0, -1.0):
                ax.axhline(
                    sign * lim[i],
                    color="C3",
                    linestyle="--",
                    linewidth=0.9,
                    label="effort limit ±τ_max" if sign > 0 else None,
                )
        _joint_label(ax, name, "τ (N·m)")
        ax.legend(loc="upper right", fontsize="small")
        _mark_divergence((ax,), res)
    axes[-1, 0].set_xlabel("t (s)")
    _xlim(axes, float(res.meta.get("duration", t[-1] if len(t) else 0.0)))
    fig.suptitle(f"Controller torque (Fig. 5): {_describe(res)}")
    return _finish(fig, path, formats)


def _has_observer(res: SimResult) -> bool:
    est = res.disturbance_estimate
    return est is not None and bool(np.any(est != 0.0))


def fig_disturbance(
    res: SimResult, path: str | os.PathLike[str] | None = None, formats: Sequence[str] = FORMATS
) -> Figure:
    """The paper's Fig. 6: the observer's estimate Q̂ (eq. (54), N·m) against the true external
    torque τ_h − F_ext acting on the plant (N·m), per joint. Q̂ estimates the lumped Q, which also
    holds the model terms the network has not learnt, so the two need not coincide. For a controller
    without observer the title says so and only the true torque is drawn."""
    res = _check_result("fig_disturbance", res)
    observer = _has_observer(res)
    fig, axes = _figure(res.q.shape[1], 1)
    t = res.t
    for i, name in enumerate(_joint_names(res)):
        ax = axes[i, 0]
        _line(ax, t, res.disturbance_true[:, i], color="k", linewidth=1.0, label="true τ_h − F_ext")
        if observer and res.disturbance_estimate is not None:
            _line(ax, t, res.disturbance_estimate[:, i], color="C1", linewidth=1.0, label="estimate Q̂")
        _joint_label(ax, name, "(N·m)")
        ax.legend(loc="upper right", fontsize="small")
        _mark_divergence((ax,), res)
    axes[-1, 0].set_xlabel("t (s)")
    _xlim(axes, float(res.meta.get("duration", t[-1] if len(t) else 0.0)))
    what = "Q̂ vs true" if observer else "no observer in this controller — true torque only"
    fig.suptitle(f"Disturbance (Fig. 6), {what}: {_describe(res)}")
    return _finish(fig, path, formats)


def fig_compare(
    results: Sequence[SimResult],
    path: str | os.PathLike[str] | None = None,
    formats: Sequence[str] = FORMATS,
    *,
    labels: Sequence[str] | None = None,
) -> Figure:
    """The paper's Fig. 7: several runs on the same reference (e.g. the proposed controller and
    PID), per joint: the reference q_d (of the first run) and each run's q (left, rad), and each
    run's error e = q − q_d (right, rad), against time (s). A diverged run is drawn up to its
    divergence and its legend entry says "diverged at t = …". ``labels`` default to the
    controllers' names."""
    results = list(results) if not isinstance(results, (str, bytes)) else []
    if not results:
        raise ValidationError("results: expected a non-empty sequence of exo.SimResult, got none")
    for k, r in enumerate(results):
        _check_result(f"results[{k}]", r)
    if labels is None:
        labels = [r.controller for r in results]
    elif len(labels) != len(results):
        raise ValidationError(f"labels: expected {len(results)} labels (one per result), got {len(labels)}")
    first = results[0]
    fig, axes = _figure(first.q.shape[1], 2)
    t_end = max(float(r.meta.get("duration", r.t[-1] if len(r.t) else 0.0)) for r in results)
    longest = max(results, key=lambda r: len(r.t))
    for i, name in enumerate(_joint_names(first)):
        ax, ax_e = axes[i]
        _line(ax, longest.t, longest.q_ref[:, i], color="k", linestyle="--", linewidth=1.0, label="q_d")
        for k, (r, label) in enumerate(zip(results, labels)):
            color = _COLORS[k % len(_COLORS)]
            tag = label if r.ok else f"{label} ({_status(r)})"
            _line(ax, r.t, r.q[:, i], color=color, linewidth=1.0, label=tag)
            _line(ax_e, r.t, r.error[:, i], color=color, linewidth=1.0, label=tag)
            if not r.ok and r.diverged_at is not None:
                for a in (ax, ax_e):
                    a.axvline(r.diverged_at, color=color, linestyle=":", linewidth=1.0)
        _joint_label(ax, name, "q (rad)")
        ax_e.axhline(0.0, color="0.6", linewidth=0.6)
        _joint_label(ax_e, name, "e (rad)")
        ok = [r for r in results if r.ok and len(r.t)]
        if ok and len(ok) < len(results):
            # Scale to the completed runs: a diverging run's last steps would flatten them.
            _ylim(ax, [r.q[:, i] for r in ok] + [longest.q_ref[:, i]])
            _ylim(ax_e, [r.error[:, i] for r in ok])
    axes[0, 0].legend(loc="upper right", fontsize="x-small")
    axes[0, 1].legend(loc="upper right", fontsize="x-small")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    _xlim(axes, t_end)
    scenario = first.meta.get("scenario")
    failed = [f"{label} {_status(r)}" for r, label in zip(results, labels) if not r.ok]
    fig.suptitle(
        "Comparison (Fig. 7)"
        + (f": scenario {scenario}" if scenario else "")
        + (f"; {', '.join(failed)}" if failed else "")
    )
    return _finish(fig, path, formats)


def fig_stability(
    res: SimResult, path: str | os.PathLike[str] | None = None, formats: Sequence[str] = FORMATS
) -> Figure:
    """The terms of the Lyapunov function V2 (eq. (60)) over time (s), log scale: ‖z‖ (rad/s,
    z = Λe + ė, eq. (15)); ‖Q̃‖ (N·m), measured as ‖Q̂ − (τ_h − F_ext)‖ against the external torque
    only — the lumped Q of the paper also holds model terms, so this is an upper view of the
    observer error, not Q̃ itself; and ‖ω̂‖ (Frobenius norm of the weights). Only runs of the RBFNN
    controller record these; other runs raise :class:`exo.ValidationError`."""
    res = _check_result("fig_stability", res)
    if res.z is None or res.weight_norm is None:
        raise ValidationError(
            f"fig_stability: the run of {res.controller!r} records no z, Q̂ or ω̂ "
            "(only the RBFNN controller has them)"
        )
    fig, axes = _figure(3, 1)
    t = res.t
    tiny = 1e-12
    ax = axes[0, 0]
    z_norm = np.maximum(np.linalg.norm(res.z, axis=1), tiny)
    _line(ax, t, z_norm, color="C0", label="‖z‖, z = Λe + ė")
    ax.set_yscale("log")
    _log_ylim(ax, z_norm)
    ax.set_ylabel("‖z‖ (rad/s)")
    ax = axes[1, 0]
    if _has_observer(res) and res.disturbance_estimate is not None:
        q_err = np.maximum(np.linalg.norm(res.disturbance_estimate - res.disturbance_true, axis=1), tiny)
        _line(
            ax,
            t,
            q_err,
            color="C1",
            label="‖Q̃‖ measured as ‖Q̂ − (τ_h − F_ext)‖ (external torque only; Q also holds model terms)",
        )
        ax.set_yscale("log")
        _log_ylim(ax, q_err)
    else:
        ax.text(0.5, 0.5, "no observer in this controller", ha="center", va="center", transform=ax.transAxes)
    ax.set_ylabel("‖Q̃‖ (N·m)")
    ax = axes[2, 0]
    _line(ax, t, res.weight_norm, color="C2", label="‖ω̂‖ (Frobenius)")
    ax.set_ylabel("‖ω̂‖")
    ax.set_xlabel("t (s)")
    for a in axes[:, 0]:
        if a.get_legend_handles_labels()[0]:
            a.legend(loc="upper right", fontsize="small")
    _mark_divergence(list(axes[:, 0]), res)
    _xlim(axes, float(res.meta.get("duration", t[-1] if len(t) else 0.0)))
    fig.suptitle(f"Terms of V2, eq. (60): {_describe(res)}")
    return _finish(fig, path, formats)


#: The kinds of :func:`plot` (and :meth:`exo.SimResult.plot`).
KINDS: dict[str, Any] = {
    "tracking": fig_tracking,
    "torque": fig_torque,
    "disturbance": fig_disturbance,
    "stability": fig_stability,
}


def plot(
    res: SimResult,
    kind: str = "tracking",
    path: str | os.PathLike[str] | None = None,
    **kwargs: Any,
) -> Figure:
    """The figure ``kind`` (a key of :data:`KINDS`) of one run; see :meth:`exo.SimResult.plot`."""
    try:
        make = KINDS[kind]
    except (KeyError, TypeError):
        raise ValidationError(f"kind: unknown figure {kind!r}; expected one of {', '.join(KINDS)}") from None
    return make(res, path, **kwargs)


def run_figure_kinds(res: SimResult) -> list[str]:
    """The figures of one run that ``exo run`` and ``exo report`` write, as :data:`KINDS` names
    (also the file stems): every kind, ``"stability"`` only when the run has the RBFNN
    controller's internals (the terms of V2)."""
    _check_result("res", res)
    return [k for k in KINDS if k != "stability" or res.z is not None]


def save_run_figures(
    res: SimResult,
    out: str | os.PathLike[str],
    *,
    model: ArmModel | None = None,
    before: Any = None,
) -> list[Path]:
    """Write the figures of :func:`run_figure_kinds` into the directory ``out`` as
    ``<kind>.png`` and ``<kind>.svg``; ``model`` gives the torque figure its effort limits
    (default: the plant's limits recorded in the run). ``before(kind)``, if given, is called
    before each figure (a progress bar). Returns the paths written."""
    written: list[Path] = []
    for kind in run_figure_kinds(res):
        if before is not None:
            before(kind)
        kw: dict[str, Any] = {"model": model} if kind == "torque" and model is not None else {}
        written += save(plot(res, kind, **kw), Path(out) / kind)
    return written


def fig_coupled(
    res: CoupledResult, path: str | os.PathLike[str] | None = None, formats: Sequence[str] = FORMATS
) -> Figure:
    """The patient inside the device (``docs/coupled.md``): per device joint (left) the reference
    q_d, the device's joint q and the human joint it drives (rad); right, each cuff's interaction
    force magnitude (N) and, below, the human joints the device lacks (humeral rotation,
    pronation, wrist flexion, rad), against time (s)."""
    if not hasattr(res, "human_q"):
        raise ValidationError(
            f"res: expected an exo.CoupledResult (exo.simulate on an exo.CoupledPlant), got {type(res).__name__}"
        )
    n = res.q.shape[1]
    fig, axes = _figure(n, 2)
    t = res.t
    human = res.human_joint_names
    for i, name in enumerate(_joint_names(res)):
        ax = axes[i, 0]
        h = res.human_of_device[i]
        _line(ax, t, res.q_ref[:, i], color="k", linestyle="--", linewidth=1.0, label="q_d (reference)")
        _line(ax, t, res.q[:, i], color="C0", linewidth=1.2, label="device joint")
        _line(ax, t, res.human_q[:, h], color="C3", linewidth=1.0, label="human joint")
        _joint_label(ax, f"{name} / {human[h]}", "q (rad)")
        _mark_divergence((ax,), res)
    force = np.linalg.norm(res.cuff_force, axis=2) if len(t) else np.zeros((0, 3))
    panels = [axes[i, 1] for i in range(n)]
    ax = panels[0]
    for c, cuff in enumerate(res.cuff_names):
        _line(ax, t, force[:, c], color=_COLORS[c], linewidth=1.0, label=cuff)
    _joint_label(ax, "cuffs", "|f| (N)")
    ax.legend(loc="upper right", fontsize="small")
    others = [h for h in range(len(human)) if h not in res.human_of_device]
    for k, h in enumerate(others[: n - 1]):
        ax = panels[k + 1]
        _line(ax, t, res.human_q[:, h], color="C3", linewidth=1.0)
        _joint_label(ax, human[h], "q (rad)")
    for ax in panels[len(others) + 1 :]:
        ax.set_visible(False)
    axes[0, 0].legend(loc="upper right", fontsize="small")
    axes[-1, 0].set_xlabel("t (s)")
    axes[-1, 1].set_xlabel("t (s)")
    _xlim(axes, float(res.meta.get("duration", t[-1] if len(t) else 0.0)))
    fig.suptitle(f"The patient inside the device: {_describe(res)}")
    return _finish(fig, path, formats)


def save_coupled_figure(res: CoupledResult, out: str | os.PathLike[str]) -> list[Path]:
    """Write :func:`fig_coupled` of ``res`` to ``out/coupled.png`` and ``.svg``; the paths written."""
    return save(fig_coupled(res), Path(out) / "coupled")
