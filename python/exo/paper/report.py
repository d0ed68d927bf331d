"""The reproduction report of ``exo reproduce``: every scenario of :data:`exo.scenarios.SCENARIOS`
with every built-in controller, their figures, the paper's Table 2 (via :mod:`exo.reproduce`) and
``report.md``, a readable page that embeds the figures and explains where and why our numbers
differ from the paper's.

Layout of the output directory::

    report.md  table2.md  table2.json  hardware.md  hardware.json  tuned.md  tuned.json  modes.md  coupled.md
    figures/hardware/stability_map.png|svg               the hardware study (exo.paper.hardware_study)
    figures/modes/assistance_vs_capacity.png|svg         the modes' study (exo.paper.modes_study)
    figures/<scenario>/compare.png|svg                   Fig. 7, every controller
    figures/<scenario>/<proposed>_tracking.png|svg       Fig. 4
    figures/<scenario>/<proposed>_torque.png|svg         Fig. 5
    figures/<scenario>/<proposed>_disturbance.png|svg    Fig. 6
    figures/<scenario>/<proposed>_stability.png|svg      terms of V2, eq. (60)
    figures/<scenario>/<baseline>_torque.png             Fig. 5 of each baseline

The key figures (the comparison and every figure of the proposed controller) are written as PNG
and SVG; the baselines' tracking is in the comparison, their torque figures are PNG only. Rendering
dominates the simulations: this keeps ``exo reproduce`` near 40 s of CPU for five scenarios.
"""

from __future__ import annotations

import os
import platform
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .. import _core, plots
from ..controllers import BUILTIN_CONTROLLERS, make_controller
from ..errors import StabilityWarning
from ..model import ArmModel
from ..result import SimResult
from ..scenarios import SCENARIOS, Scenario
from ..simulation import check_settings
from . import coupled_study, hardware_study, modes_study, reproduce, tuned_study

__all__ = ["PROPOSED", "ReportFiles", "write_report", "scenario_steps"]

#: The controller whose every figure is drawn (the paper's controller).
PROPOSED: str = "rbfnn_dob"

#: ``progress(message, index, total)``: called before each step of :func:`write_report`.
ProgressFn = Callable[[str, int, int], None]


@dataclass
class ReportFiles:
    """What :func:`write_report` wrote, and the runs behind it."""

    report: Path
    table2_md: Path
    table2_json: Path
    #: Every figure file written (PNG and SVG), in writing order.
    figures: list[Path] = field(default_factory=list)
    #: The Table 2 data of :func:`exo.reproduce.run_table2`.
    table2: dict[str, Any] = field(default_factory=dict)
    #: ``results[scenario][controller]``: every scenario run.
    results: dict[str, dict[str, SimResult]] = field(default_factory=dict)
    #: The hardware study (:mod:`exo.paper.hardware_study`): hardware.md, hardware.json and the
    #: stability map's figure files.
    hardware: list[Path] = field(default_factory=list)
    #: The tuned rows (:mod:`exo.paper.tuned_study`): tuned.md, tuned.json.
    tuned: list[Path] = field(default_factory=list)
    #: Their data (:func:`exo.paper.tuned_study.run_tuned_study`).
    tuned_data: dict[str, Any] = field(default_factory=dict)
    #: The rehabilitation modes' study (:mod:`exo.paper.modes_study`): modes.md (its figure is
    #: in ``figures``).
    modes: Path | None = None
    #: The coupled-plant study (:mod:`exo.paper.coupled_study`): coupled.md.
    coupled: Path | None = None


def _controller_names() -> list[str]:
    names = list(BUILTIN_CONTROLLERS)
    if PROPOSED in names:  # the proposed controller first
        names.remove(PROPOSED)
        names.insert(0, PROPOSED)
    return names


def _figure_plan(controllers: list[str]) -> list[tuple[str, str | None, str, tuple[str, ...]]]:
    """(stem, controller or None for the comparison, kind, formats) of one scenario's figures."""
    both = ("png", "svg")
    plan: list[tuple[str, str | None, str, tuple[str, ...]]] = [("compare", None, "compare", both)]
    for name in controllers:
        if name == PROPOSED:
            plan += [
                (f"{name}_{kind}", name, kind, both)
                for kind in ("tracking", "torque", "disturbance", "stability")
            ]
        else:  # the baselines' tracking is in the comparison; their torque only as PNG
            plan.append((f"{name}_torque", name, "torque", ("png",)))
    return plan


def scenario_steps(figures: bool = True) -> int:
    """The number of steps :func:`write_report` reports through ``progress`` (for a progress bar),
    with or without the figures."""
    controllers = _controller_names()
    table2 = 3 * len(reproduce.table2_controllers())
    per_scenario = len(controllers) + (len(_figure_plan(controllers)) if figures else 0)
    return table2 + HARDWARE_STEPS + TUNED_STEPS + MODES_STEPS + len(SCENARIOS) * per_scenario + 1


#: The progress steps of the hardware study.
HARDWARE_STEPS = 2
#: The progress steps of the modes' study.
MODES_STEPS = 1
#: The progress steps of the tuned rows.
TUNED_STEPS = 1


_CAPTIONS = {
    "compare": "Fig. 7 — every built-in controller: q_d and q per joint (left), error e = q − q_d (right)",
    "tracking": "Fig. 4 — q and q_d per joint (left), error e = q − q_d (right)",
    "torque": "Fig. 5 — applied torque per joint, raw output where saturated, effort limits dashed",
    "disturbance": "Fig. 6 — observer estimate Q̂ against the true external torque τ_h − F_ext; Q̂ estimates "
    "the lumped Q, which also holds the model terms the network has not learnt, so the two differ by them",
    "stability": "Terms of V2, eq. (60): ‖z‖, ‖Q̃‖ (against the external torque only), ‖ω̂‖",
}


def _fmt(x: float) -> str:
    return f"{x:.4f}" if abs(x) >= 1e-3 else f"{x:.1e}"


def _rms_cells(res: SimResult) -> list[str]:
    n = res.q.shape[1]
    if res.ok:
        return [_fmt(float(v)) for v in res.rms_error()]
    at = res.diverged_at if res.diverged_at is not None else float("nan")
    return [f"{res.status} at t = {at:.3f} s"] + [""] * (n - 1)


def _scenario_table(results: dict[str, SimResult], joints: list[str]) -> list[str]:
    lines = [
        "| Controller | " + " | ".join(f"RMS {j} (rad)" for j in joints) + " | max abs τ (N·m) | Status |",
        "|---|" + "---|" * (len(joints) + 2),
    ]
    for name, res in results.items():
        peak = "" if not len(res.t) else ", ".join(f"{v:.2g}" for v in res.max_abs_torque())
        status = res.status if res.ok else f"{res.status} at t = {res.diverged_at:.3f} s ({res.reason})"
        lines.append(f"| {name} | " + " | ".join(_rms_cells(res)) + f" | {peak} | {status} |")
    return lines


#: Where table2.md's own short explanation starts; the report replaces it by a longer one.
_TABLE2_NOTE = "Why ours differ from the paper's:"


def _demote(markdown: str) -> list[str]:
    """Table 2's Markdown as a section of the report: headings one level down, without its short
    closing explanation (:func:`_differences` gives the long one)."""
    lines = markdown.splitlines()
    cut = next((k for k, line in enumerate(lines) if line.startswith(_TABLE2_NOTE)), len(lines))
    return [("##" + line[1:]) if line.startswith("#") else line for line in lines[:cut]]


def _run_row(data: dict[str, Any], key: str) -> dict[str, Any] | None:
    main = next(iter(data["runs"]), None)
    return data["runs"].get(main, {}).get(key) if main is not None else None


def _ratio(ours: list[float], paper: list[float | None]) -> str:
    ratios = [p / o for o, p in zip(ours, paper) if p is not None and o > 0]
    if not ratios:
        return "no joint to compare"
    lo, hi = min(ratios), max(ratios)
    return (
        f"the paper's are {lo:.3g}–{hi:.3g} times ours" if lo >= 1 else f"ratios paper/ours {lo:.3g}–{hi:.3g}"
    )


def _differences(data: dict[str, Any]) -> list[str]:
    """Why our Table 2 differs from the paper's, with our numbers (docs/paper-notes.md)."""
    joints = data["joints"]
    lines = ["### Why our numbers differ from the paper's", ""]
    ours = _run_row(data, "rbfnn_dob")
    paper = data["paper"].get("Adaptive neural network controller")
    if ours and ours.get("status") == "ok" and paper:
        lines.append(
            "- **The plant is not published** (paper-notes, reading 8). The paper gives no masses, lengths "
            "or inertias and not its trajectory; exo's arm is anthropometric (docs/model.md) and its "
            "periodic reference is its own. Our proposed controller's RMS error is "
            + ", ".join(f"{j} {_fmt(v)}" for j, v in zip(joints, ours["rms"]))
            + " rad against the paper's "
            + ", ".join(f"{j} {v:g}" for j, v in zip(joints, paper) if v is not None)
            + f" rad ({_ratio(ours['rms'], paper)}). With another plant and another trajectory only the ranking "
            "of controllers on the same plant carries over, not the absolute values."
        )
    else:
        lines.append(
            "- **The plant is not published** (paper-notes, reading 8): exo's arm and reference are its "
            "own, so the absolute numbers cannot match the paper's."
        )
    pid = _run_row(data, "pid_paper")
    if pid and pid.get("status") != "ok":
        lines.append(
            f"- **The paper-gain PID diverges** (at t = {pid['diverged_at']:.3f} s here, reading 9). The "
            "interaction torque τ_h of eq. (73) is negative damping (+0.4 q̇₁, +1.2 q̇₂, +0.7 q̇₄ and the "
            "sin q̇ terms): on a realistic, light wrist it makes the open loop unstable, and Kd = 0.1 "
            "cannot dominate it. The paper's 0.07–0.08 rad for PID cannot be reproduced on this arm; "
            "the fitted PID (for_arm, the strongest PID exo fits), the tuned PID and computed-torque rows "
            "are exo's honest baselines."
        )
    elif pid:
        lines.append(
            "- The paper-gain PID completed on this run (reading 9 expects it to diverge on the wrist)."
        )
    two = _run_row(data, "rbfnn_dob_2x")
    if ours and two and ours.get("status") == "ok" and two.get("status") == "ok":
        wy = len(joints) - 1
        lines.append(
            f"- **Wrist chatter at 1 kHz** (reading 7). With the paper's gains the discrete loop is marginal "
            f"on the light wrist (dt·(M_kΛ + K_l + K)/M_k ≈ 2): its torque chatters between the limits and "
            f"its RMS error is {_fmt(ours['rms'][wy])} rad at 1 kHz against {_fmt(two['rms'][wy])} rad at "
            "2 kHz with the same gains. The chatter of the paper's Fig. 5 may be this; a light distal "
            "joint wants ≥ 2 kHz or lower K and K_l."
        )
    lines += [
        "- **NFAC and AFC are not reproduced** (reading 11): they come from other papers and other "
        "devices and are printed as published.",
        "- **Readings of the printed equations**: the observer uses the corrected sign of eq. (54) "
        "(the printed sign diverges, reading 1); Ω = M_k(Λė − q̈_d) (reading 3); gains printed with "
        "three entries are used on all four joints (reading 4). The RMS is over the whole run, "
        "transient included (reading 12).",
        "",
    ]
    return lines


def _figure_block(links: list[tuple[str, str, Path, list[Path]]], out: Path) -> list[str]:
    lines: list[str] = []
    for title, caption, png, extra in links:
        rel = png.relative_to(out).as_posix()
        more = ", ".join(f"[{p.suffix[1:].upper()}]({p.relative_to(out).as_posix()})" for p in extra)
        lines += [f"**{title}** — {caption}" + (f" ({more})" if more else ""), "", f"![{title}]({rel})", ""]
    return lines


def _run_scenario(
    scenario: Scenario,
    controllers: list[str],
    nominal: ArmModel,
    dt: float,
    duration: float | None,
    step: Callable[[str], None],
) -> dict[str, SimResult]:
    results: dict[str, SimResult] = {}
    for name in controllers:
        step(f"{scenario.name}: {name}")
        with warnings.catch_warnings():
            # The paper's gains, on purpose (the report says so once): no StabilityWarning per run.
            warnings.simplefilter("ignore", StabilityWarning)
            res = scenario.run(make_controller(name, nominal), nominal=nominal, dt=dt, duration=duration)
        res.meta.setdefault("scenario", scenario.name)
        results[name] = res
    return results


def write_report(
    out_dir: str | os.PathLike[str],
    *,
    duration: float | None = None,
    dt: float = 1e-3,
    progress: ProgressFn | None = None,
    figures: bool = True,
) -> ReportFiles:
    """Run everything and write the report into ``out_dir`` (created if needed).

    Args:
        out_dir: the output directory.
        duration: simulated seconds of every run (default: each scenario's own duration, and 20 s
            for Table 2).
        dt: control period, s (default 1 ms).
        progress: called as ``progress(message, index, total)`` before each step.
        figures: false: the same runs and numbers (report.md, the tables and their JSON) without
            drawing a figure (``exo reproduce --no-figures``; the figures are most of a short
            run's time).
    """
    # Before any work and before the directory is made: the settings exo.simulate will check.
    check_settings(duration=20.0 if duration is None else duration, dt=dt)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    total = scenario_steps(figures)
    counter = [0]

    def step(message: str) -> None:
        if progress is not None:
            progress(message, counter[0], total)
        counter[0] += 1

    table2 = reproduce.run_table2(duration=20.0 if duration is None else duration, dt=dt, progress=step)
    md, js = reproduce.write_table2(table2, out)
    hw_md, hw_js, hw_figs = hardware_study.write_hardware_study(
        out, duration=20.0 if duration is None else duration, dt=dt, step=step, figures=figures
    )

    nominal = ArmModel()
    controllers = _controller_names()
    files = ReportFiles(report=out / "report.md", table2_md=md, table2_json=js, table2=table2)
    files.hardware = [hw_md, hw_js, *hw_figs]
    tuned_md, tuned_js, files.tuned_data = tuned_study.write_tuned_study(
        out, duration=duration, dt=dt, step=step
    )
    files.tuned = [tuned_md, tuned_js]
    step("rehabilitation modes")
    files.modes = modes_study.write_modes_study(out, figures=figures)
    files.coupled = coupled_study.write_coupled_study(
        out,
        duration=coupled_study.DURATION if duration is None else min(duration, coupled_study.DURATION),
        dt=dt,
    )
    if figures:
        files.figures += sorted((out / "figures" / "modes").glob("assistance_vs_capacity.*"))
    sections: list[str] = []
    for scenario in SCENARIOS.values():
        results = _run_scenario(scenario, controllers, nominal, dt, duration, step)
        files.results[scenario.name] = results
        fig_dir = out / "figures" / scenario.name
        links: list[tuple[str, str, Path, list[Path]]] = []
        for stem, name, kind, formats in _figure_plan(controllers) if figures else []:
            step(f"{scenario.name}: figure {stem}")
            if name is None:
                fig = plots.fig_compare(list(results.values()))
                title = "Comparison"
            else:
                res = results[name]
                if kind == "stability" and res.z is None:
                    continue
                kw: dict[str, Any] = {"model": nominal} if kind == "torque" else {}
                fig = plots.plot(res, kind, **kw)
                title = f"{name}, {kind}"
            written = plots.save(fig, fig_dir / stem, formats)
            files.figures += written
            pngs = [p for p in written if p.suffix == ".png"]
            links.append((title, _CAPTIONS[kind], pngs[0], [p for p in written if p.suffix != ".png"]))
        d = duration if duration is not None else scenario.duration
        sections += [
            f"### {scenario.title} (`{scenario.name}`)",
            "",
            scenario.meaning,
            "",
            f"{d:g} s at dt = {dt * 1e3:g} ms, plant = nominal model (default arm). RMS of e = q − q_d "
            "over the whole run; a run that diverged gives the time instead. The controllers keep the "
            "paper's gains on purpose; the StabilityWarning they raise (the RBFNN-DOB's wrist margin 0.52 at "
            "1 kHz; the paper's PID's integral loop on SR, SP, EP; docs/own-arm.md §3-4) is filtered in "
            "these runs.",
            "",
            *_scenario_table(results, nominal.joint_names),
            "",
            *_figure_block(links, out),
        ]

    step("report.md")
    files.report.write_text(_report_markdown(table2, sections, files, dt, duration), encoding="utf-8")
    return files


def _hardware_section(files: ReportFiles) -> list[str]:
    md, _, *figs = files.hardware
    png = next((p for p in figs if p.suffix == ".png"), None)
    others = " ".join(f"[{p.suffix[1:]}]({p.relative_to(md.parent).as_posix()})" for p in figs if p != png)
    if png is None:  # written without figures: the map's numbers are in hardware.md
        return [
            "## Hardware in the loop",
            "",
            f"Table 2's proposed controller and tuned PID under `exo.hardware.typical()` beside ideal "
            f"hardware, with the reasons, and the stability map's numbers: [{md.name}]({md.name}) "
            f"([{files.hardware[1].name}]({files.hardware[1].name})).",
            "",
        ]
    return [
        "## Hardware in the loop",
        "",
        f"Table 2's proposed controller and tuned PID under `exo.hardware.typical()` beside ideal hardware, "
        f"with the reasons, and the stability map: [{md.name}]({md.name}) ([{files.hardware[1].name}]"
        f"({files.hardware[1].name})).",
        "",
        f"![stability map]({png.relative_to(md.parent).as_posix()})",
        "",
        f"Stability map — control rate × velocity-filter cutoff and encoder noise × control rate, coloured "
        f"by the largest joint RMS, × diverged. {others}",
        "",
    ]


def _tuned_section(files: ReportFiles) -> list[str]:
    """The tuned rows, embedded ("## Tuned gains"), with links to tuned.md / tuned.json."""
    md, js = files.tuned
    body = tuned_study.tuned_markdown(files.tuned_data).splitlines()
    body = [("##" + line[1:]) if line.startswith("#") else line for line in body[1:]]
    return [
        "## Tuned gains (exo.tune)",
        "",
        f"Files: [{md.name}]({md.name}), [{js.name}]({js.name}). Table 2 above keeps the paper's gains.",
        *body,
        "",
    ]


def _modes_section(files: ReportFiles) -> list[str]:
    """The modes' study, embedded (its own "## Rehabilitation modes" heading), with its file."""
    if files.modes is None:
        return []
    body = files.modes.read_text(encoding="utf-8").splitlines()
    return [body[0], "", f"File: [{files.modes.name}]({files.modes.name}).", *body[1:], ""]


def _coupled_section(files: ReportFiles) -> list[str]:
    """The coupled-plant study, embedded (its own heading), with its file."""
    if files.coupled is None:
        return []
    body = files.coupled.read_text(encoding="utf-8").splitlines()
    return [body[0], "", f"File: [{files.coupled.name}]({files.coupled.name}).", *body[1:], ""]


def _report_markdown(
    table2: dict[str, Any], sections: list[str], files: ReportFiles, dt: float, duration: float | None
) -> str:
    proposed_ok = [name for name, runs in files.results.items() if PROPOSED in runs and runs[PROPOSED].ok]
    all_names = list(files.results)
    lines = [
        "# exo — reproduction report",
        "",
        f"exo {_core.__version__}, Python {platform.python_version()}. Regenerate with "
        f"`exo reproduce --out DIR`{'' if duration is None else f' --duration {duration:g}'}"
        f"{'' if dt == 1e-3 else f' --dt {dt:g}'}.",
        "",
        "The paper's RBF-network adaptive controller with disturbance observer (`rbfnn_dob`) and exo's "
        "baselines on the paper's periodic experiment (Table 2) and on every scenario of "
        "`exo.scenarios` (" + ", ".join(f"`{n}`" for n in all_names) + "). Files: "
        f"[table2.md]({files.table2_md.name}), [table2.json]({files.table2_json.name}); "
        + (
            "figures under `figures/<scenario>/` (PNG; SVG beside the key ones)."
            if files.figures
            else "no figures (written with `--no-figures`)."
        ),
        "",
        f"The proposed controller completed {len(proposed_ok)} of {len(all_names)} scenarios"
        + (
            "."
            if len(proposed_ok) == len(all_names)
            else f" (completed: {', '.join(proposed_ok) or 'none'})."
        ),
        "",
        *_demote(reproduce.table2_markdown(table2)),
        "",
        *_differences(table2),
        *_hardware_section(files),
        *_tuned_section(files),
        *_modes_section(files),
        *_coupled_section(files),
        "## Scenarios",
        "",
        *sections,
    ]
    return "\n".join(lines).rstrip() + "\n"
