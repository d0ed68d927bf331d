"""The constants Python uses come from the compiled core (crates/exo-py/src/constants.rs), not
retyped: they match what the core's objects report."""

from __future__ import annotations

import exo
import exo.disturbance
import exo.safety
import numpy as np
from exo import _core


def test_paper_gains_are_the_rbfnn_controllers_defaults():
    gains = exo.RbfnnDobController(exo.ArmModel()).gains
    for key, value in exo.PAPER_GAINS.items():
        np.testing.assert_array_equal(np.broadcast_to(gains[key], np.shape(gains[key])), value, err_msg=key)
    assert exo.PAPER_GAINS == _core.PAPER_RBFNN_DOB_GAINS
    assert set(exo.PAPER_GAINS) == {"lam", "k_obs", "k_l", "alpha", "xi", "sigma"}


def test_paper_pid_gains_are_the_pid_defaults_and_named_so():
    pid = exo.PidController(exo.ArmModel())
    for key, value in exo.PAPER_PID_GAINS.items():
        np.testing.assert_array_equal(pid.gains[key], np.full(4, value), err_msg=key)
    assert pid.name == "pid_paper"
    assert exo.PidController(exo.ArmModel(), kp=40.0).name == "pid_custom"


def test_joint_names_of_the_default_arm():
    assert exo.ArmModel().joint_names == _core.ARM_JOINT_NAMES == ["SR", "SP", "EP", "WY"]


def test_safety_thresholds_are_the_bindings_keys_and_each_is_documented():
    layer = exo.SafetyLayer(exo.PidController.tuned(exo.ArmModel()), exo.ArmModel())
    assert list(exo.safety.THRESHOLDS) == list(_core.SAFETY_THRESHOLD_KEYS)
    assert set(layer.config) <= set(exo.safety.THRESHOLDS)
    assert set(exo.safety._DESCRIPTIONS) == set(_core.SAFETY_THRESHOLD_KEYS)
    assert all(exo.safety.THRESHOLDS.values())


def test_patient_models_come_from_the_core():
    assert exo.disturbance.PASSIVE_STIFFNESS == tuple(_core.ARM_PASSIVE_STIFFNESS)
    assert exo.disturbance.RESISTIVE_SPEED == _core.RESISTIVE_SPEED
