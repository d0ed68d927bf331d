"""The safety layer's defaults through realistic hardware: no false trip (issue 31).

Every fault row of docs/safety.md runs on exact readings; a device reads a quantised encoder
through a velocity estimator and drives delayed actuators. Here each fitted controller runs
inside ``exo.SafetyLayer`` (defaults) through ``exo.hardware.typical()`` on the default arm,
on the rehabilitation scenarios whose runs complete without the layer: the layer must latch
nothing. (The periodic and passive scenarios carry the paper's τ_h, whose negative damping on
the wrist makes some of these runs diverge through typical hardware, issue 29: there a trip is
right, and docs/safety.md gives the measured outcome.)
"""

from __future__ import annotations

import functools
import warnings

import exo
import pytest

SCENARIOS = ("active_assisted", "resistive", "task_specific")
CONTROLLERS = ("rbfnn_dob", "pid", "computed_torque")


@functools.cache
def _fitted(name: str) -> exo.Controller:
    return exo.fitted_controller(name, exo.ArmModel(), 1e-3, hardware="typical")


@pytest.mark.parametrize("controller", CONTROLLERS)
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_no_false_trip_through_typical_hardware(controller: str, scenario: str) -> None:
    arm = exo.ArmModel()
    ctrl = _fitted(controller)
    bare = exo.scenarios.get(scenario).run(ctrl, arm, hardware="typical")
    assert bare.status == "ok", "the run without the layer must complete for this test to mean anything"
    layer = exo.SafetyLayer(ctrl, arm)
    with warnings.catch_warnings():
        warnings.simplefilter("error", exo.SafetyWarning)  # the simulated bus passes its counter
        res = exo.scenarios.get(scenario).run(layer, arm, hardware="typical")
    assert res.status == "ok"
    assert layer.fault is None, layer.fault
    assert layer.hold_fault is None, layer.hold_fault
    # Outside a fault the layer passes the controller's torque through (no soft zone reached
    # in these scenarios): the supervised run is the bare one.
    assert abs(res.q - bare.q).max() < 1e-9
