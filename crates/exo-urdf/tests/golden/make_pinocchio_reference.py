"""Writes pinocchio_reference.json: pinocchio's M(q) and g(q) on the description files' chains of
1, 5 and 7 joints, the reference for crates/exo-urdf/tests/integration/pinocchio.rs (the Python binding of this
build models 4 joints only, so these chains are compared on the Rust side).

Run from the repository root: ``python crates/exo-urdf/tests/golden/make_pinocchio_reference.py``.
``tests/test_urdf.py::test_pinocchio_reference_file_is_current`` checks that the file is what this
script writes.
"""

from __future__ import annotations

import json
import pathlib

import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parents[4]
DATA = ROOT / "tests" / "data" / "urdf"
OUT = pathlib.Path(__file__).with_name("pinocchio_reference.json")

# (file, joints of the whole file to lock at 0 so that the rest is the chain exo imports, tip_link)
CASES = {
    "elbow_exo": ("elbow_exo.urdf", [], None),
    "bilateral_right_arm": (
        "bilateral_exo.urdf",
        [f"left_{j}" for j in ("shoulder_abduction", "shoulder_flexion", "shoulder_rotation", "elbow_flexion", "wrist_pronation")],
        "right_handle",
    ),
    "arm7_rpy": ("arm7_rpy.urdf", [], None),
}


def reference() -> dict:
    out = {}
    for case, (file, lock, tip) in CASES.items():
        full = pin.buildModelFromUrdf(str(DATA / file))
        model = pin.buildReducedModel(full, [full.getJointId(j) for j in lock], pin.neutral(full)) if lock else full
        data = model.createData()
        rng = np.random.default_rng(7)
        samples = []
        for _ in range(5):
            q = rng.uniform(model.lowerPositionLimit, model.upperPositionLimit)
            m = pin.crba(model, data, q)
            m = np.triu(m) + np.triu(m, 1).T
            g = pin.computeGeneralizedGravity(model, data, q)
            samples.append({"q": q.tolist(), "M": m.tolist(), "g": g.tolist()})
        out[case] = {"file": file, "tip_link": tip, "joints": list(model.names)[1:], "samples": samples}
    return out


if __name__ == "__main__":
    OUT.write_text(json.dumps(reference(), indent=1) + "\n")
