"""exo: the RBF-network adaptive controller with disturbance observer for a 4-DOF upper-limb
rehabilitation exoskeleton — dynamics, controllers, simulation and the paper's reproduction.

The paper: "Radial Basis Function Neural Network Adaptive Controller for Wearable Upper-Limb
Exoskeleton with Disturbance Observer". Equation numbers in docstrings are the paper's.
"""

from __future__ import annotations

from typing import Any

from . import _core, disturbance, hardware, modes, plots, rehab_metrics, scenarios, trajectory
from .assess import Assessment, assess
from .batch import MonteCarloSummary, monte_carlo, simulate_batch
from .controllers import (
    BUILTIN_CONTROLLERS,
    PAPER_GAINS,
    PAPER_PID_GAINS,
    ComputedTorqueController,
    Controller,
    PidController,
    RbfnnDobController,
    fitted_controller,
    make_controller,
)
from .coupled import CoupledPlant, CoupledResult, Cuff, HumanArm
from .errors import (
    ExoError,
    ModelError,
    ModelWarning,
    RecordingError,
    RecordingWarning,
    SafetyWarning,
    SimulationError,
    StabilityWarning,
    TuningWarning,
    UrdfError,
    ValidationError,
)
from .hardware import Actuator, Brake, Hardware, Sensor
from .model import ArmModel
from .modes import AssistAsNeeded, CapacitySchedule, Impedance, ModeSchedule, Tracking, Transparent
from .plant_limits import HardStops
from .recording import McapRecorder, read_mcap
from .result import LimitViolation, SimResult
from .safety import SafetyLayer
from .simulation import simulate
from .stability import JointMargin, StabilityReport, check_stability
from .sweeps import sweep
from .tuning import TuneResult, tune

__version__: str = _core.__version__

#: Numbers of joints this build of exo supports.
SUPPORTED_JOINT_COUNTS: tuple[int, ...] = tuple(_core.SUPPORTED_JOINT_COUNTS)

__all__ = [
    "ArmModel",
    "CoupledPlant",
    "CoupledResult",
    "Cuff",
    "HumanArm",
    "BUILTIN_CONTROLLERS",
    "ComputedTorqueController",
    "Controller",
    "PAPER_GAINS",
    "PAPER_PID_GAINS",
    "PidController",
    "RbfnnDobController",
    "SimResult",
    "make_controller",
    "scenarios",
    "simulate",
    "trajectory",
    "ExoError",
    "ModelError",
    "SimulationError",
    "RecordingError",
    "ModelWarning",
    "RecordingWarning",
    "SUPPORTED_JOINT_COUNTS",
    "UrdfError",
    "ValidationError",
    "__version__",
    "disturbance",
    "compare",
    "SafetyLayer",
    "McapRecorder",
    "read_mcap",
    "simulate_batch",
    "sweep",
    "tune",
    "TuneResult",
    "hardware",
    "Hardware",
    "Sensor",
    "Actuator",
    "Brake",
    "monte_carlo",
    "MonteCarloSummary",
    "check_stability",
    "assess",
    "Assessment",
    "StabilityReport",
    "JointMargin",
    "StabilityWarning",
    "TuningWarning",
    "SafetyWarning",
    "fitted_controller",
    "HardStops",
    "LimitViolation",
    "modes",
    "rehab_metrics",
    "Tracking",
    "Transparent",
    "Impedance",
    "AssistAsNeeded",
    "CapacitySchedule",
    "ModeSchedule",
]


def compare(results: Any, path: Any = None, **kwargs: Any) -> Any:
    """Overlay several runs on one figure (the paper's Fig. 7): per joint q_d and each run's q, and
    each run's error; a diverged run is drawn up to its divergence and marked. With ``path`` (a
    stem) also written as ``path.png`` and ``path.svg``. Returns the matplotlib Figure; see
    :func:`exo.plots.fig_compare`."""
    return plots.fig_compare(results, path, **kwargs)
