"""The project's own description files of issue 11 (tests/data/urdf) and the fitted
controllers, shared by test_own_arm.py and test_scenarios_any_arm.py."""

from __future__ import annotations

from pathlib import Path

import exo

DATA = Path(__file__).parent / "data" / "urdf"

#: name -> (file, ArmModel.from_urdf options, joint count).
ARMS = {
    "elbow_exo": ("elbow_exo.urdf", {}, 1),
    "desk_arm": ("desk_arm_gripper.urdf", {"tip_link": "gripper_link"}, 4),
    "desk_arm_locked_finger": (
        "desk_arm_gripper.urdf",
        {"tip_link": "finger_left_link", "locked": {"finger_left_joint": 0.01}},
        4,
    ),
    "bilateral_left": ("bilateral_exo.urdf", {"base_link": "torso", "tip_link": "left_handle"}, 5),
    "arm7": ("arm7_rpy.urdf", {}, 7),
}

FIT = {
    "rbfnn_dob": exo.RbfnnDobController.for_arm,
    "pid": exo.PidController.for_arm,
    "computed_torque": exo.ComputedTorqueController.for_arm,
}

#: Largest RMS tracking error per joint the issue asks for, rad.
RMS_TARGET = 0.02


def load(name: str) -> exo.ArmModel:
    file, options, n = ARMS[name]
    arm = exo.ArmModel.from_urdf(DATA / file, **options)
    assert arm.n_joints == n
    return arm
