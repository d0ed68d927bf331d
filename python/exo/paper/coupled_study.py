"""The coupled-plant study of the report (issue 32, docs/coupled.md): the paper's controller with
the patient inside the device (the coupled plant of the default arm, a relaxed patient on the
human joints, the periodic reference), aligned and with a 2 cm shoulder misalignment, and the
transparency assessment on the coupled plant (docs/modes.md "On the coupled plant").

File: ``coupled.md``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .. import coupled
from ..coupled import CoupledPlant, CoupledResult
from ..scenarios import TransparencyAssessment, transparency_assessment
from ..simulation import simulate

__all__ = ["DURATION", "SHOULDER_OFFSET_M", "coupled_section", "run_coupled_study", "write_coupled_study"]

#: Simulated seconds of the two runs in the report (docs/coupled.md's table: 10 s).
DURATION = 10.0
#: The misaligned run's shoulder offset (up, m): the 2 cm of docs/coupled.md.
SHOULDER_OFFSET_M = 0.02


def run_coupled_study(duration: float = DURATION, dt: float = 1e-3) -> dict[str, Any]:
    """The study's runs: ``aligned`` and ``misaligned`` (the paper's controller, ``duration`` s of
    the periodic reference) and ``transparency`` (:func:`exo.scenarios.transparency_assessment`
    on the coupled plant)."""
    aligned = simulate(CoupledPlant(), "rbfnn_dob", duration=duration, dt=dt)
    moved = CoupledPlant(misalignment={"shoulder": (0.0, 0.0, SHOULDER_OFFSET_M)})
    misaligned = simulate(moved, "rbfnn_dob", duration=duration, dt=dt)
    return {
        "aligned": aligned,
        "misaligned": misaligned,
        "transparency": transparency_assessment(CoupledPlant(), dt=dt),
    }


def _row(name: str, v: Any, fmt: str = "{:.3g}") -> str:
    return f"| {name} | " + " | ".join(fmt.format(x) for x in np.ravel(v)) + " |"


def coupled_section(aligned: CoupledResult, misaligned: CoupledResult, t: TransparencyAssessment) -> str:
    """The report's section: device and human tracking, cuff forces aligned and misaligned, and
    the transparency table on the coupled plant."""
    names = aligned.joint_names
    human = [coupled.HUMAN_JOINT_NAMES[h] for h in coupled.HUMAN_OF_DEVICE]
    head = "| | " + " | ".join(f"{d} / {h}" for d, h in zip(names, human)) + " |\n|---|" + "---|" * len(names)
    cuffs = list(coupled.CUFF_NAMES)
    chead = "| | " + " | ".join(cuffs) + " |\n|---|" + "---|" * len(cuffs)

    def forces(r: CoupledResult) -> list[float]:
        return [r.cuff_force_stats()[c][0] for c in cuffs]

    def rms_forces(r: CoupledResult) -> list[float]:
        return [r.cuff_force_stats()[c][1] for c in cuffs]

    lines = [
        "## The patient inside the device (docs/coupled.md)",
        "",
        f"The coupled plant of the default arm (the device alone, the subject's 7-joint arm, the "
        f"published cuffs), the paper's controller, a relaxed patient on the human joints, "
        f"{aligned.t[-1] + aligned.dt:g} s of the periodic reference"
        + ("" if aligned.ok and misaligned.ok else f" (status: {aligned.status}, {misaligned.status})")
        + ".",
        "",
        head,
        _row("device RMS error, aligned (rad)", aligned.rms_error(), "{:.4f}"),
        _row("human RMS error, aligned (rad)", aligned.human_rms_error(), "{:.4f}"),
        _row(
            f"human RMS error, shoulder +{SHOULDER_OFFSET_M * 100:g} cm (rad)",
            misaligned.human_rms_error(),
            "{:.4f}",
        ),
        "",
        "Cuff force magnitude, N (peak / RMS over the run).",
        "",
        chead,
        _row("aligned, peak", forces(aligned), "{:.1f}"),
        _row("aligned, RMS", rms_forces(aligned), "{:.1f}"),
        _row(f"shoulder +{SHOULDER_OFFSET_M * 100:g} cm, peak", forces(misaligned), "{:.1f}"),
        _row(f"shoulder +{SHOULDER_OFFSET_M * 100:g} cm, RMS", rms_forces(misaligned), "{:.1f}"),
        "",
        "Transparency on the coupled plant: RMS interaction (cuff) torque on the device's joints of "
        "a voluntary reach, N·m.",
        "",
        "| | " + " | ".join(t.joint_names) + " |\n|---|" + "---|" * len(t.joint_names),
        _row("device unpowered", t.unpowered),
        _row("gravity compensation only", t.gravity_only),
        _row("Transparent", t.transparent),
        _row("unpowered / Transparent", t.ratio, "{:.1f}×"),
        "",
    ]
    return "\n".join(lines)


def write_coupled_study(out: Any, duration: float = DURATION, dt: float = 1e-3) -> Path:
    """Runs the study and writes ``coupled.md`` into ``out``; returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = run_coupled_study(duration=duration, dt=dt)
    path = out / "coupled.md"
    path.write_text(
        coupled_section(runs["aligned"], runs["misaligned"], runs["transparency"]), encoding="utf-8"
    )
    return path
