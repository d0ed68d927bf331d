"""The rehabilitation-mode study (issue 33, docs/modes.md): the transparency assessment and the
assist-as-needed sessions on the default arm (:func:`exo.scenarios.transparency_assessment`,
:func:`exo.scenarios.aan_session`), a markdown section and the figure of the device's share of
the work against the patient's capacity over a session (recovery 20 % → 80 % and fatigue
80 % → 20 %).

Files: ``modes.md`` and ``figures/modes/assistance_vs_capacity.png|svg``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .. import plots
from ..scenarios import (
    EFFORT_SETTLE_TIME,
    AanSession,
    EffortEstimate,
    TransparencyAssessment,
    aan_session,
    effort_estimate,
    transparency_assessment,
)

__all__ = ["fig_assistance_vs_capacity", "modes_section", "write_modes_study"]


def fig_assistance_vs_capacity(rising: AanSession, falling: AanSession, path: Any = None) -> Any:
    """The device's share of the work per repetition against the patient's capacity: a rising
    session (recovery) and a falling one (fatigue); the fraction of steps inside the tunnel per
    repetition below. With ``path`` (a stem) also written as PNG and SVG."""
    import matplotlib.pyplot as plt

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    for s, label, marker in (
        (rising, "capacity rising (recovery)", "o"),
        (falling, "capacity falling (fatigue)", "s"),
    ):
        top.plot(s.capacity, s.share, marker=marker, label=label)
        bottom.plot(s.capacity, s.time_in_tunnel, marker=marker, label=label)
    top.set_ylabel("device share of the work")
    top.set_ylim(0.0, 1.0)
    top.grid(True, alpha=0.3)
    top.legend()
    top.set_title("Assist-as-needed: assistance against capacity")
    bottom.set_ylabel("fraction of steps in the tunnel")
    bottom.set_xlabel("patient capacity")
    bottom.set_ylim(0.0, 1.05)
    bottom.grid(True, alpha=0.3)
    fig.tight_layout()
    if path is not None:
        plots.save(fig, path)
    return fig


def _row(name: str, v: np.ndarray, fmt: str = "{:.3g}") -> str:
    return f"| {name} | " + " | ".join(fmt.format(x) for x in v) + " |"


def modes_section(
    t: TransparencyAssessment,
    rising: AanSession,
    falling: AanSession,
    figure: bool = True,
    effort: EffortEstimate | None = None,
) -> str:
    """The report's section: the transparency table and the sessions' shares (and the link to
    the figure, unless ``figure`` is false); with ``effort`` also the patient-effort estimate's
    error on every scenario."""
    head = "| | " + " | ".join(t.joint_names) + " |\n|---|" + "---|" * len(t.joint_names)
    reps = " | ".join(str(k + 1) for k in range(len(rising.share)))
    lines = [
        "## Rehabilitation modes (docs/modes.md)",
        "",
        "Transparency: RMS interaction torque τ_cuff of a voluntary reach, N·m.",
        "",
        head,
        _row("device unpowered", t.unpowered),
        _row("gravity compensation only", t.gravity_only),
        _row("Transparent", t.transparent),
        _row("unpowered / Transparent", t.ratio, "{:.1f}×"),
        _row("effort estimate RMS error (Transparent)", t.effort_rms_error),
        "",
        "Assist-as-needed sessions: the device's share of the work per repetition.",
        "",
        f"| repetition | {reps} |\n|---|" + "---|" * len(rising.share),
        _row("capacity rising", rising.capacity, "{:.2f}"),
        _row("device share", rising.share, "{:.3f}"),
        _row("capacity falling", falling.capacity, "{:.2f}"),
        _row("device share", falling.share, "{:.3f}"),
        "",
    ]
    if effort is not None:
        lines += [
            f"Patient-effort estimate on every scenario (Tracking, {effort.gains} gains, dt = "
            f"{effort.dt * 1e3:g} ms): RMS error against the true external torque (τ_h with F_ext), "
            f"N·m, and as a share of that torque's RMS — over the run and after {EFFORT_SETTLE_TIME:g} s.",
            "",
            head,
        ]
        for name in effort.rms_error:
            lines += [
                _row(f"{name}: RMS error", effort.rms_error[name]),
                _row(f"{name}: share", effort.ratio[name], "{:.0%}"),
                _row(f"{name}: share after {EFFORT_SETTLE_TIME:g} s", effort.settled_ratio[name], "{:.0%}"),
            ]
        lines.append("")
    if figure:
        lines += [
            "![assistance against capacity](figures/modes/assistance_vs_capacity.png)",
            "",
            "The device's share of the work against the patient's capacity, rising and falling "
            "sessions. [svg](figures/modes/assistance_vs_capacity.svg)",
            "",
        ]
    return "\n".join(lines)


def write_modes_study(out: Any, figures: bool = True) -> Path:
    """Runs the study on the default arm and writes ``modes.md`` (and, unless ``figures`` is
    false, the figure under ``figures/modes/``) into ``out``."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t = transparency_assessment()
    rising = aan_session(start=0.2, end=0.8)
    falling = aan_session(start=0.8, end=0.2)
    if figures:
        (out / "figures" / "modes").mkdir(parents=True, exist_ok=True)
        fig = fig_assistance_vs_capacity(
            rising, falling, out / "figures" / "modes" / "assistance_vs_capacity"
        )
        import matplotlib.pyplot as plt

        plt.close(fig)
    path = out / "modes.md"
    effort = effort_estimate()
    path.write_text(modes_section(t, rising, falling, figure=figures, effort=effort), encoding="utf-8")
    return path
