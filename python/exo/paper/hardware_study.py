"""The hardware study of ``exo reproduce`` (issue 12): Table 2 under :func:`exo.hardware.typical`
beside ideal hardware, and a stability map — control rate × velocity-filter cutoff and encoder
noise × control rate, coloured by RMS, divergence marked — for the paper-gain RBFNN-DOB and the
tuned PID. Every run goes through :func:`exo.simulate_batch` (Rust, in parallel, no GIL); the
map uses a coarse grid of short runs so that it costs a few seconds.

Files: ``hardware.md``, ``hardware.json`` and ``figures/hardware/stability_map.png|svg``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from .. import plots
from ..batch import simulate_batch
from ..hardware import typical

__all__ = [
    "CONTROLLERS",
    "CUTOFFS_HZ",
    "NOISES_RAD",
    "RATES_HZ",
    "run_hardware_table",
    "run_stability_map",
    "write_hardware_study",
]

#: The controllers of the study: the paper's and the tuned PID.
CONTROLLERS: dict[str, str] = {"rbfnn_dob": "RBFNN-DOB, paper gains", "pid_tuned": "PID, tuned"}
#: Control rates of the map, Hz.
RATES_HZ: tuple[float, ...] = (500.0, 1000.0, 2000.0, 4000.0)
#: First-order low-pass cutoffs on the backward difference, Hz; ``inf``: the bare difference.
CUTOFFS_HZ: tuple[float, ...] = (25.0, 50.0, 100.0, 200.0, 400.0, math.inf)
#: Encoder noise standard deviations of the map (14-bit encoder, backward difference), rad.
NOISES_RAD: tuple[float, ...] = (0.0, 1e-4, 3e-4, 1e-3, 3e-3)
#: Encoder bits of the map.
MAP_BITS = 14
#: Simulated seconds of each map run (the first period of the reference).
MAP_DURATION_S = 2.0


def _rms(res: Any) -> list[float] | None:
    return [float(x) for x in res.rms_error()] if res.ok else None


def _cell(res: Any) -> dict[str, Any]:
    if res.ok:
        return {"status": "ok", "rms": _rms(res)}
    return {"status": res.status, "diverged_at": res.diverged_at, "reason": res.reason}


def run_hardware_table(duration: float = 20.0, dt: float = 1e-3) -> dict[str, Any]:
    """Table 2's RBFNN-DOB and tuned PID under ideal and typical hardware, at ``dt`` and ``dt``/2."""
    rows = [(ctrl, hw, rate) for hw in ("ideal", "typical") for ctrl in CONTROLLERS for rate in (1, 2)]
    configs = [
        {"controller": c, "hardware": None if hw == "ideal" else hw, "dt": dt / r, "duration": duration}
        for c, hw, r in rows
    ]
    results = simulate_batch(configs)
    return {
        "duration_s": duration,
        "dt_s": dt,
        "typical": typical()._inner.params() | {"sensor_offset": None},
        "rows": [
            {"controller": c, "hardware": hw, "dt_s": dt / r, **_cell(res)}
            for (c, hw, r), res in zip(rows, results)
        ],
    }


def _hardware(cutoff: float, noise: float) -> dict[str, Any]:
    est: Any = "backward_difference" if math.isinf(cutoff) else {"name": "low_pass", "param": cutoff}
    return {"sensor": {"bits": MAP_BITS, "noise": noise}, "estimator": est}


def run_stability_map(duration: float = MAP_DURATION_S) -> dict[str, Any]:
    """Both maps for every controller of :data:`CONTROLLERS`: ``rms[controller][map]`` is a grid
    (rows: :data:`RATES_HZ`; columns: :data:`CUTOFFS_HZ` or :data:`NOISES_RAD`) of the largest
    joint RMS, rad, None where the run diverged."""
    grids = {
        "cutoff": [(rate, c, 0.0) for rate in RATES_HZ for c in CUTOFFS_HZ],
        "noise": [(rate, math.inf, n) for rate in RATES_HZ for n in NOISES_RAD],
    }
    configs, keys = [], []
    for ctrl in CONTROLLERS:
        for name, grid in grids.items():
            for rate, cutoff, noise in grid:
                configs.append(
                    {
                        "controller": ctrl,
                        "dt": 1.0 / rate,
                        "duration": duration,
                        "hardware": _hardware(cutoff, noise),
                        "seed": 0,
                    }
                )
                keys.append((ctrl, name))
    results = simulate_batch(configs)
    rms: dict[str, dict[str, list[list[float | None]]]] = {c: {} for c in CONTROLLERS}
    flat: dict[tuple[str, str], list[float | None]] = {}
    for key, res in zip(keys, results):
        flat.setdefault(key, []).append(max(_rms(res)) if res.ok else None)  # type: ignore[arg-type]
    for (ctrl, name), vals in flat.items():
        cols = len(CUTOFFS_HZ) if name == "cutoff" else len(NOISES_RAD)
        rms[ctrl][name] = [vals[i : i + cols] for i in range(0, len(vals), cols)]
    return {
        "duration_s": duration,
        "encoder_bits": MAP_BITS,
        "rates_hz": list(RATES_HZ),
        "cutoffs_hz": [None if math.isinf(c) else c for c in CUTOFFS_HZ],
        "noises_rad": list(NOISES_RAD),
        "metric": "largest joint RMS of e = q - q_d over the run, rad; None: diverged",
        "rms": rms,
    }


def _fig_map(data: dict[str, Any]) -> Any:
    from matplotlib.figure import Figure

    fig = Figure(figsize=plots.FIGSIZE, dpi=plots.DPI)
    axes = fig.subplots(len(CONTROLLERS), 2, squeeze=False)
    fig.subplots_adjust(left=0.07, right=0.86, bottom=0.08, top=0.94, hspace=0.45, wspace=0.22)
    rates = [f"{r / 1000:g}" for r in data["rates_hz"]]
    cuts = ["none" if c is None else f"{c:g}" for c in data["cutoffs_hz"]]
    noises = [f"{n:g}" for n in data["noises_rad"]]
    all_vals = [
        v for c in data["rms"].values() for g in c.values() for row in g for v in row if v is not None
    ]
    lo, hi = (np.log10(min(all_vals)), np.log10(max(all_vals))) if all_vals else (-4.0, -1.0)
    image = None
    for i, (ctrl, label) in enumerate(CONTROLLERS.items()):
        for j, (name, xt, xlabel) in enumerate(
            (
                ("cutoff", cuts, "low-pass cutoff on q̇, Hz (none: bare difference)"),
                ("noise", noises, "encoder noise σ, rad"),
            )
        ):
            ax = axes[i][j]
            ax.set_facecolor("0.85")  # a diverged cell (NaN) shows the background
            grid = data["rms"][ctrl][name]
            z = np.array([[np.nan if v is None else np.log10(v) for v in row] for row in grid])
            image = ax.imshow(z, origin="lower", aspect="auto", vmin=lo, vmax=hi, cmap="viridis")
            for r, row in enumerate(grid):
                for c, v in enumerate(row):
                    ax.text(
                        c,
                        r,
                        "×" if v is None else f"{v:.1e}",
                        ha="center",
                        va="center",
                        fontsize=6,
                        color="red" if v is None else "white",
                    )
            ax.set_xticks(range(len(xt)), xt, fontsize=7)
            ax.set_yticks(range(len(rates)), rates, fontsize=7)
            ax.set_xlabel(xlabel, fontsize=8)
            ax.set_ylabel("control rate, kHz", fontsize=8)
            ax.set_title(
                f"{label}: {'14-bit, low-pass' if name == 'cutoff' else '14-bit + noise, difference'}",
                fontsize=9,
            )
    if image is not None:
        cb = fig.colorbar(image, ax=[a for row in axes for a in row], shrink=0.8)
        cb.set_label("log10 largest joint RMS (rad); × diverged", fontsize=8)
    return fig


def _cells(row: dict[str, Any]) -> str:
    if row["status"] == "ok":
        return " | ".join(f"{x:.2e}" for x in row["rms"])
    return f"diverged at t = {row['diverged_at']:.3f} s | | | "


def _why(table: dict[str, Any]) -> str:
    """The reasons, from the runs: which controller under typical hardware diverges at which rate."""
    dt = table["dt_s"]
    typ = {(r["controller"], r["dt_s"]): r for r in table["rows"] if r["hardware"] == "typical"}
    parts = []
    for ctrl, label in CONTROLLERS.items():
        slow, fast = typ[(ctrl, dt)], typ[(ctrl, dt / 2)]
        at = lambda r: (  # noqa: E731
            "tracks" if r["status"] == "ok" else f"diverges (t = {r['diverged_at']:.3f} s)"
        )
        parts.append(f"{label} {at(slow)} at {1e-3 / dt:g} kHz and {at(fast)} at {2e-3 / dt:g} kHz")
    return (
        "Under typical hardware: " + "; ".join(parts) + ". The reason: the sample of actuator delay and "
        "the lag of the velocity estimator take phase margin from every loop, and the paper's gains "
        "leave next to none on the light wrist (M_44 ≈ 0.004 kg·m², docs/paper-notes.md reading 7), "
        "so a device running them needs the faster rate; the tuned PID's lower wrist bandwidth keeps "
        "margin, at a larger wrist error. Ideal hardware is Table 2's setting: the floor the hardware "
        "adds to. The stability map below shows the same per estimator cutoff and encoder noise."
    )


def hardware_markdown(table: dict[str, Any], smap: dict[str, Any], figure: str | None) -> str:
    """``hardware.md``: the table with its reasons and the map (its figure linked when ``figure``
    is its path, else the map's numbers alone)."""
    t = table["typical"]
    lines = [
        "# Table 2 under typical hardware",
        "",
        f"The periodic reference with the paper's disturbance, {table['duration_s']:g} s; RMS of e = q − q_d "
        "(rad) per joint (SR, SP, EP, WY). `ideal`: the controller gets the exact state and its torque "
        "acts at once (as Table 2). `typical` (`exo.hardware.typical()`, exo-core's "
        f"`Hardware::typical()`): encoder Δ = {t['sensor_resolution']:.2e} rad (14 bit), "
        f"q̇ by an {t['estimator']} tracker at {t['estimator_param']:g} Hz, {t['actuator_delay']} sample of "
        f"actuator delay, a {t['current_loop_hz']:g} Hz current loop, {t['torque_resolution']:g} N·m torque "
        "steps (sources in docs/hardware.md).",
        "",
        "| Controller | hardware | dt (ms) | SR | SP | EP | WY |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in table["rows"]:
        lines.append(
            f"| {CONTROLLERS[r['controller']]} | {r['hardware']} | {r['dt_s'] * 1e3:g} | {_cells(r)} |"
        )
    lines += [
        "",
        _why(table),
        "",
        "## Stability map",
        "",
        f"{smap['duration_s']:g} s runs (seed 0), {smap['encoder_bits']}-bit encoder; left: q̇ by the backward "
        "difference through a first-order low-pass of the given cutoff; right: Gaussian encoder noise "
        "of the given σ and the bare difference. Colour: "
        f"{smap['metric']}; × (grey) marks a divergence.",
        "",
        *([f"![stability map]({figure})", ""] if figure is not None else []),
    ]
    for ctrl, label in CONTROLLERS.items():
        for name, cols, head in (
            ("cutoff", smap["cutoffs_hz"], "cutoff Hz"),
            ("noise", smap["noises_rad"], "noise rad"),
        ):
            lines.append(f"{label}, rows: control rate (Hz), columns: {head}")
            lines.append("")
            lines.append("| rate | " + " | ".join("none" if c is None else f"{c:g}" for c in cols) + " |")
            lines.append("|---|" + "---|" * len(cols))
            for rate, row in zip(smap["rates_hz"], smap["rms"][ctrl][name]):
                cells = ["×" if v is None else f"{v:.1e}" for v in row]
                lines.append(f"| {rate:g} | " + " | ".join(cells) + " |")
            lines.append("")
    return "\n".join(lines)


def write_hardware_study(
    out: Path,
    duration: float = 20.0,
    dt: float = 1e-3,
    step: Callable[[str], None] | None = None,
    figures: bool = True,
) -> tuple[Path, Path, list[Path]]:
    """Runs the study and writes ``hardware.md``, ``hardware.json`` and (unless ``figures`` is
    false) the map's figure under ``out``; returns (md, json, figure files)."""
    if step:
        step("hardware: Table 2 under typical hardware")
    table = run_hardware_table(duration=duration, dt=dt)
    if step:
        step("hardware: stability map")
    smap = run_stability_map()
    written = plots.save(_fig_map(smap), out / "figures" / "hardware" / "stability_map") if figures else []
    png = next((p.relative_to(out).as_posix() for p in written if p.suffix == ".png"), None)
    md = out / "hardware.md"
    md.write_text(hardware_markdown(table, smap, png), encoding="utf-8")
    js = out / "hardware.json"
    js.write_text(json.dumps({"table": table, "stability_map": smap}, indent=2) + "\n", encoding="utf-8")
    return md, js, written
