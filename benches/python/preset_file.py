"""Writing a stage of the shipped tuned preset (``python/exo/data/tuned_gains.json``), shared by
the stage scripts (``tune_under_delay.py``, ``robust_wrist.py``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

#: The preset file.
PRESET_FILE = Path(__file__).resolve().parents[2] / "python" / "exo" / "data" / "tuned_gains.json"


def record_stage(path: Path, data: dict[str, Any], number: int, stage: dict[str, Any], meaning: str) -> None:
    """Record ``stage`` as stage ``number`` of ``data``'s rbfnn_dob preset (later stages are
    dropped), make its gains and objective the preset's, and write ``data`` to ``path``.

    ``meaning`` says what the objective is (e.g. "worst ideal-hardware RMS of its joints over the
    tuned PID's"); the preset's ``command`` becomes the stages' commands joined by ``&&``."""
    preset = data["presets"]["rbfnn_dob"]
    preset["stages"] = preset["stages"][: number - 1] + [stage]
    preset["gains"] = stage["gains"]
    preset["objective"] = stage["objective"]
    preset["objective_meaning"] = (
        f"stage {number}'s: {meaning} (stages 1-2: exo.tune's objective, in their entries)"
    )
    preset["command"] = " && ".join(s["command"] for s in preset["stages"])
    path.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
