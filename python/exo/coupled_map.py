"""The cuff stiffness × misalignment map of the coupled plant (``docs/coupled.md``, issue 32):
a small grid of runs of :func:`exo.simulate` on :class:`exo.CoupledPlant`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np

from ._validate import number
from .coupled import CENTRES, DEFAULT_PATIENT, CoupledPlant, CoupledResult, Cuff
from .errors import ValidationError
from .simulation import simulate

__all__ = ["stiffness_misalignment_map"]


def stiffness_misalignment_map(
    stiffness_scales: Sequence[float] = (0.5, 1.0, 2.0),
    offsets: Sequence[float] = (0.0, 0.01, 0.02),
    *,
    centre: str = "shoulder",
    axis: int = 2,
    controller: str = "rbfnn_dob",
    duration: float = 10.0,
    patient: Any = DEFAULT_PATIENT,
) -> list[dict[str, Any]]:
    """The cuff stiffness × misalignment map of ``docs/coupled.md``: one run of the periodic
    scenario per pair (every cuff's stiffness × a scale, ``centre`` offset by an offset, m, along
    ``axis`` 0/1/2 = x/y/z), ``controller`` built on the lumped arm, the relaxed patient. One row
    per run: the scale, the offset, the status, the upper-arm cuff's peak and RMS force (N), the
    largest peak force of any cuff (N), the device's and the human's worst tracking RMS over SR, SP
    and EP (rad; the wrist is left out, see docs/coupled.md)."""
    if centre not in CENTRES:
        raise ValidationError(f"centre: expected one of {', '.join(CENTRES)}, got {centre!r}")
    if axis not in (0, 1, 2):
        raise ValidationError(f"axis: expected 0, 1 or 2 (x, y, z), got {axis!r}")
    rows = []
    for k in stiffness_scales:
        for off in offsets:
            vec = [0.0, 0.0, 0.0]
            vec[axis] = number("offsets", off, unit="m")
            plant = CoupledPlant(cuffs=Cuff().scaled(stiffness=k), misalignment={centre: vec})
            res = cast(CoupledResult, simulate(plant, controller, duration=duration, disturbance=patient))
            forces = res.cuff_force_stats()
            rows.append(
                {
                    "stiffness_scale": float(k),
                    "offset_m": float(off),
                    "status": res.status,
                    "upper_arm_peak_n": forces["upper_arm"][0],
                    "upper_arm_rms_n": forces["upper_arm"][1],
                    "max_peak_n": max(p for p, _ in forces.values()),
                    "device_rms_rad": float(np.max(res.rms_error()[:3])),
                    "human_rms_rad": float(np.max(res.human_rms_error()[:3])),
                }
            )
    return rows
