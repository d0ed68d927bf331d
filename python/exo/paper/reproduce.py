"""The paper's periodic experiment (Fig. 7, Table 2): every controller on the periodic reference,
RMS tracking error per joint beside the paper's published numbers."""

from __future__ import annotations

import json
import math
import platform
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from .._validate import positive
from ..controllers import PAPER_PID_GAINS, ComputedTorqueController, PidController, RbfnnDobController
from ..errors import StabilityWarning, ValidationError
from ..model import ArmModel
from ..result import SimResult
from ..simulation import simulate
from ..trajectory import periodic

__all__ = [
    "PAPER_TABLE2",
    "Row",
    "table2_controllers",
    "run_table2",
    "table2_markdown",
    "write_table2",
    "who_wins",
    "PROPOSED_ROWS",
    "BASELINE_ROW",
]

#: Table 2 of the paper as published: RMS tracking error (rad) for SR, SP, EP, WY (None = "NA").
PAPER_TABLE2: dict[str, list[float | None]] = {
    "Adaptive neural network controller": [0.022, 0.026, 0.024, 0.019],
    "Conventional PID": [0.073, 0.084, 0.067, 0.070],
    "NFAC (Wu et al. [22])": [0.037, None, 0.027, 0.022],
    "AFC (Huang et al. [27])": [0.1209, 0.0992, 0.1319, 0.0929],
}


@dataclass(frozen=True)
class Row:
    """One of our rows of Table 2."""

    #: Key in ``table2.json``.
    key: str
    #: Label in ``table2.md``.
    label: str
    #: The paper's row it corresponds to, if any.
    paper_row: str | None
    #: Builds the controller from the nominal model and the control period (s).
    build: Callable[[ArmModel, float], Any]
    #: The control period is the run's dt divided by this.
    rate_multiplier: int = 1


def table2_controllers() -> list[Row]:
    """The controllers of ``exo reproduce``, in table order. Each ``build(nominal, dt)`` makes the
    controller from the nominal model and its control period (s; the fitted PID uses it)."""
    return [
        Row(
            "rbfnn_dob",
            "Adaptive NN controller + observer, paper gains",
            "Adaptive neural network controller",
            lambda m, dt: RbfnnDobController(m),
        ),
        Row(
            "rbfnn_dob_2x",
            "Adaptive NN controller + observer, paper gains, control rate ×2",
            None,
            lambda m, dt: RbfnnDobController(m),
            rate_multiplier=2,
        ),
        Row(
            "rbfnn_dob_tuned",
            'Adaptive NN controller + observer, tuned preset (gains="tuned")',
            None,
            lambda m, dt: RbfnnDobController(m, gains="tuned"),
        ),
        Row(
            "pid_paper",
            "PID, paper gains (Kp {kp:g}, Ki {ki:g}, Kd {kd:g})".format(**PAPER_PID_GAINS),
            "Conventional PID",
            lambda m, dt: PidController(m),
        ),
        Row(
            "pid_tuned",
            f"PID, tuned (pole placement, ω = {_core.TUNED_OMEGA:g} rad/s)",
            None,
            lambda m, dt: PidController.tuned(m),
        ),
        Row(
            "pid_fit",
            "PID, fitted to the arm (for_arm: the strongest PID exo fits, margin ≥ 2)",
            None,
            lambda m, dt: PidController.for_arm(m, dt),
        ),
        Row(
            "computed_torque",
            f"Computed torque + integral, nominal model (ω = {_core.CTC_OMEGA:g} rad/s)",
            None,
            lambda m, dt: ComputedTorqueController(m),
        ),
        Row(
            "rbfnn_only",
            "Ablation: RBF network, no observer",
            None,
            lambda m, dt: RbfnnDobController(m, use_observer=False),
        ),
        Row(
            "observer_only",
            "Ablation: observer, no RBF network",
            None,
            lambda m, dt: RbfnnDobController(m, use_rbf=False),
        ),
    ]


#: The rows of the paper's controller that :func:`who_wins` sets against :data:`BASELINE_ROW`
#: (at the run's control rate: the ×2-rate row is left out).
PROPOSED_ROWS: tuple[str, ...] = ("rbfnn_dob", "rbfnn_dob_tuned")
#: The strongest baseline: the PID exo fits to the arm (``PidController.for_arm``).
BASELINE_ROW = "pid_fit"


def who_wins(data: dict[str, Any], scale: str | None = None) -> str:
    """Sentences from the numbers of ``data`` (:func:`run_table2`) on the plant ``scale``
    (default: the first, the main table): for each row of the paper's controller
    (:data:`PROPOSED_ROWS`: paper gains, tuned preset), the joints where it beats the fitted PID
    (:data:`BASELINE_ROW`) and those where the fitted PID wins, with both RMS errors in mrad."""
    scale = next(iter(data["runs"])) if scale is None else scale
    block = data["runs"][scale]
    base = block.get(BASELINE_ROW)
    if base is None:
        return "The fitted PID was not run."
    head = (
        f"**Against the strongest baseline**, the PID exo fits to the arm (`PidController.for_arm(arm, dt)`), "
        f"plant × {scale}, RMS error in mrad (RBFNN-DOB vs fitted PID):"
    )
    parts = []
    for key in PROPOSED_ROWS:
        row = block.get(key)
        if row is None:
            continue
        label = data["controllers"][key]["label"]
        if row["status"] != "ok" and base["status"] != "ok":
            parts.append(f"{label} and the fitted PID both diverged")
        elif row["status"] != "ok":
            parts.append(
                f"{label} diverged (t = {row['diverged_at']:.3f} s): the fitted PID wins on every joint"
            )
        elif base["status"] != "ok":
            parts.append(
                f"the fitted PID diverged (t = {base['diverged_at']:.3f} s): {label} wins on every joint"
            )
        else:
            nn_wins: list[str] = []
            pid_wins: list[str] = []
            for j, joint in enumerate(data["joints"]):
                nn, pid = 1e3 * row["rms"][j], 1e3 * base["rms"][j]
                (pid_wins if pid < nn else nn_wins).append(f"{joint} ({nn:.3g} vs {pid:.3g})")
            if not pid_wins:
                verdict = "wins on every joint: " + ", ".join(nn_wins)
            elif not nn_wins:
                verdict = "loses on every joint to the fitted PID: " + ", ".join(pid_wins)
            else:
                verdict = f"wins on {', '.join(nn_wins)}; the fitted PID wins on {', '.join(pid_wins)}"
            parts.append(f"{label} {verdict}")
    return head + " " + "; ".join(p[0].upper() + p[1:] if p else p for p in parts) + "."


def _row(res: SimResult) -> dict[str, Any]:
    row: dict[str, Any] = {"status": res.status, "steps": len(res.t)}
    if res.ok:
        row["rms"] = [float(x) for x in res.rms_error()]
        row["max_abs_torque"] = [float(x) for x in res.max_abs_torque()]
    else:
        row["diverged_at"] = res.diverged_at
        row["reason"] = res.reason
    return row


def run_table2(
    duration: float = 20.0,
    dt: float = 1e-3,
    plant_mass_scales: tuple[float, ...] = (1.0, 0.8, 1.2),
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Run every controller of :func:`table2_controllers` on the periodic reference with the paper's
    disturbance, on the default arm as nominal model and plants whose link masses and inertias are
    scaled by each of ``plant_mass_scales`` (the first is the main table). Returns a JSON-ready dict.
    """
    # duration and dt are checked by exo.simulate at the first run, before any work is done.
    if isinstance(plant_mass_scales, (str, bytes)) or not len(plant_mass_scales):
        raise ValidationError(
            f"plant_mass_scales: expected a non-empty tuple of numbers > 0, got {plant_mass_scales!r}"
        )
    plant_mass_scales = tuple(positive("plant_mass_scales", s) for s in plant_mass_scales)
    if progress is not None and not callable(progress):
        raise ValidationError(f"progress: expected a callable or None, got {type(progress).__name__}")
    nominal = ArmModel()
    runs: dict[str, dict[str, Any]] = {}
    for scale in plant_mass_scales:
        plant = nominal if scale == 1.0 else nominal.with_mass_scale(scale)
        block: dict[str, Any] = {}
        for row in table2_controllers():
            if progress:
                progress(f"plant mass ×{scale:g}: {row.label}")
            run_dt = dt / row.rate_multiplier
            with warnings.catch_warnings():
                # Table 2 runs the paper's gains as published, on purpose: their StabilityWarning
                # (the wrist past its 1 kHz limit, docs/own-arm.md §3) is said once in the report.
                warnings.simplefilter("ignore", StabilityWarning)
                res = simulate(
                    plant,
                    row.build(nominal, run_dt),
                    periodic(),
                    duration=duration,
                    dt=run_dt,
                    disturbance="paper",
                )
            block[row.key] = {**_row(res), "dt_s": run_dt}
        runs[f"{scale:g}"] = block
    return {
        "exo_version": _core.__version__,
        "python": platform.python_version(),
        "setup": {
            "reference": "exo.trajectory.periodic() (docs/paper-notes.md: the paper's trajectory is not published)",
            "disturbance": "paper: tau_h of eq. (73) and F_ext of eq. (74)",
            "nominal_model": "exo.ArmModel() — 1.75 m, 75 kg subject (docs/model.md)",
            "plant_mass_scales": list(plant_mass_scales),
            "duration_s": duration,
            "dt_s": dt,
            "integrator": "RK4, 1 substep, torque saturated at the effort limits",
            "metric": "RMS of e = q - q_d over the whole run, rad",
        },
        "joints": nominal.joint_names,
        "controllers": {r.key: {"label": r.label, "paper_row": r.paper_row} for r in table2_controllers()},
        "runs": runs,
        "paper": {k: v for k, v in PAPER_TABLE2.items()},
    }


def _cells(row: dict[str, Any]) -> list[str]:
    if row["status"] == "ok":
        return [f"{x:.4f}" if x >= 1e-3 else f"{x:.1e}" for x in row["rms"]]
    return [f"diverged at t = {row['diverged_at']:.3f} s", "", "", ""]


def table2_markdown(data: dict[str, Any]) -> str:
    """Our Table 2 beside the paper's, as Markdown."""
    joints = data["joints"]
    main = next(iter(data["runs"]))
    lines = [
        "# Table 2 — RMS tracking error (rad), periodic reference",
        "",
        f"exo {data['exo_version']}; reference {data['setup']['reference']}; disturbance {data['setup']['disturbance']};",
        f"nominal model {data['setup']['nominal_model']}; plant = nominal × {main} mass;",
        f"{data['setup']['duration_s']:g} s at dt = {data['setup']['dt_s'] * 1e3:g} ms; metric: {data['setup']['metric']}.",
        "",
        "| Controller | " + " | ".join(joints) + " | Source |",
        "|---|" + "---|" * len(joints) + "---|",
    ]
    paper = data["paper"]
    shown_paper: set[str] = set()
    for key, info in data["controllers"].items():
        pr = info["paper_row"]
        if pr and pr in paper:
            vals = ["NA" if v is None else f"{v:g}" for v in paper[pr]]
            lines.append(f"| {pr} | " + " | ".join(vals) + " | paper, Table 2 |")
            shown_paper.add(pr)
        lines.append(
            f"| {info['label']} | " + " | ".join(_cells(data["runs"][main][key])) + " | exo (this run) |"
        )
    for name, vals in paper.items():
        if name not in shown_paper:
            cells = ["NA" if v is None else f"{v:g}" for v in vals]
            lines.append(f"| {name} | " + " | ".join(cells) + " | paper, as published — not reproduced |")
    lines += ["", who_wins(data, main)]
    others = [s for s in data["runs"] if s != main]
    if others:
        lines += ["", "## Robustness: plant masses and inertias scaled against the nominal model", ""]
        lines.append("| Controller | plant mass × | " + " | ".join(joints) + " |")
        lines.append("|---|---|" + "---|" * len(joints))
        for key, info in data["controllers"].items():
            for s in others:
                lines.append(f"| {info['label']} | {s} | " + " | ".join(_cells(data["runs"][s][key])) + " |")
    lines += [
        "",
        "Why ours differ from the paper's: the paper publishes neither its arm's masses and lengths nor its",
        "trajectory, so the plant (docs/model.md) and the periodic reference are ours; the absolute numbers",
        "cannot match. The paper-gain PID diverges on a realistic arm because τ_h (eq. 73) is negative",
        "damping that Kd = 0.1 cannot dominate (docs/paper-notes.md). With the paper's gains at 1 kHz the",
        "light wrist (M_k,44 ≈ 0.004 kg·m²) is at the discrete-time stability limit of the observer and",
        "feedback loops and chatters against its 10 N·m limit; at twice the rate the same gains track it",
        "cleanly (reading 7). NFAC and AFC come from other papers and other devices; they are printed as",
        "published and not reproduced.",
        "",
    ]
    return "\n".join(lines)


def write_table2(data: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """Write ``table2.md`` and ``table2.json`` into ``out``; returns their paths."""
    out.mkdir(parents=True, exist_ok=True)
    md = out / "table2.md"
    js = out / "table2.json"
    md.write_text(table2_markdown(data), encoding="utf-8")

    def clean(x: Any) -> Any:
        if isinstance(x, float) and not math.isfinite(x):
            return None
        if isinstance(x, dict):
            return {k: clean(v) for k, v in x.items()}
        if isinstance(x, list):
            return [clean(v) for v in x]
        if isinstance(x, np.generic):
            return x.item()
        return x

    js.write_text(json.dumps(clean(data), indent=2) + "\n", encoding="utf-8")
    return md, js
