"""Type stubs of ``exo._core``, the compiled binding of exo-core (kept in step by
``python -m mypy.stubtest exo._core`` in CI). Use the documented API in ``exo``; these classes
are its engine."""

import os
from typing import Any, Callable, final

import numpy as np
import numpy.typing as npt

_F64 = npt.NDArray[np.float64]
_ArrayLike = npt.ArrayLike

__all__ = [
    "MODE_NAMES",
    "SWITCH_RATE_LIMIT",
    "device_arm",
    "voluntary_patient",
    "ARM_JOINT_NAMES",
    "ARM_PASSIVE_DAMPING",
    "ARM_PASSIVE_STIFFNESS",
    "ARM_RESISTIVE_DAMPING",
    "ARM_RESISTIVE_FRICTION",
    "ARM_REST_POSTURE",
    "FOURIER_HARMONICS",
    "HUMAN_REST_FRACTION",
    "MAX_DELAY_SAMPLES",
    "BRAKE_ENGAGE_TIME",
    "LIVE_LIMITS",
    "ArmModel",
    "CTC_OMEGA",
    "Controller",
    "Disturbance",
    "ExoError",
    "MAX_MULTISINE_TERMS",
    "MCAP_ENCODINGS",
    "MCAP_PRECISIONS",
    "MCAP_STEP_FIELDS",
    "MAX_VIA_POINTS",
    "MAX_RECORD_BYTES",
    "McapRecorder",
    "ModelError",
    "PAPER_PID_GAINS",
    "PAPER_RBFNN_DOB_GAINS",
    "PARAM_KEYS",
    "PERIODIC_OFFSET",
    "RESISTIVE_SPEED",
    "RBF_UNITS",
    "RunConfig",
    "Hardware",
    "ESTIMATOR_NAMES",
    "SAFETY_THRESHOLD_KEYS",
    "SimulationError",
    "RecordingError",
    "STEP_SCHEMA",
    "SUPPORTED_JOINT_COUNTS",
    "TUNED_EXTRA_DAMPING",
    "TUNED_OMEGA",
    "Trajectory",
    "UrdfError",
    "ValidationError",
    "read_mcap",
    "simulate",
    "__version__",
    "simulate_batch",
    "parse_urdf",
    "to_urdf",
    "rpy_to_matrix",
    "matrix_to_rpy",
    "EXO_NAMESPACE",
    "DEFAULT_COULOMB_VELOCITY",
    "DEFAULT_GRAVITY",
    "URDF_JOINT_COUNTS",
    "stability_margins",
    "hardware_margins",
    "HARD_STOP_DAMPING_RATIO",
    "STABILITY_MARGIN_CAP",
    "FIT_SAFETY",
    "HARD_STOP_STEP_FRACTION",
    "fitted_gains",
    "CUFF_DAMPING",
    "CUFF_FRACTIONS",
    "CUFF_NAMES",
    "CUFF_ROTATIONAL_DAMPING",
    "CUFF_ROTATIONAL_STIFFNESS",
    "CUFF_STIFFNESS",
    "HUMAN_ARM_JOINT_NAMES",
    "HUMAN_ARM_RANGES",
    "HUMAN_OF_DEVICE",
    "MAX_CUFF_SUBSTEPS",
    "simulate_coupled",
    "human_arm_model",
    "simulate_coupled_batch",
]

SUPPORTED_JOINT_COUNTS: tuple[int, ...]
PARAM_KEYS: list[str]
RBF_UNITS: int
MAX_MULTISINE_TERMS: int
MCAP_STEP_FIELDS: list[str]
#: (name, unit, one value per joint, doc) of every per-step field, in record order.
STEP_SCHEMA: list[tuple[str, str, bool, str]]
MAX_VIA_POINTS: int
MAX_RECORD_BYTES: int
__version__: str
EXO_NAMESPACE: str
DEFAULT_COULOMB_VELOCITY: float
DEFAULT_GRAVITY: tuple[float, float, float]
URDF_JOINT_COUNTS: tuple[int, int]

def parse_urdf(
    source: str | bytes | os.PathLike[str],
    base_link: str | None = None,
    tip_link: str | None = None,
    locked: dict[str, float] | None = None,
    limits: dict[str, tuple[float, float]] | None = None,
) -> tuple[list[str], dict[str, _F64], list[tuple[str, float, str, bool]], list[str]]: ...
def to_urdf(names: list[str], params: dict[str, Any], name: str = "exo_arm") -> str: ...
def rpy_to_matrix(rpy: _ArrayLike) -> _F64: ...
def matrix_to_rpy(rot: _ArrayLike) -> _F64: ...

#: The paper's gains of the proposed controller (§4), keyed as RbfnnDobController's keywords.
PAPER_RBFNN_DOB_GAINS: dict[str, float]
#: The paper's PID gains (§4): kp N·m/rad, ki N·m/(rad·s), kd N·m·s/rad.
PAPER_PID_GAINS: dict[str, float]
#: Pole-placement bandwidth of the tuned PID, rad/s, and its extra damping, N·m·s/rad.
TUNED_OMEGA: float
TUNED_EXTRA_DAMPING: float
#: Default bandwidth of computed torque, rad/s.
CTC_OMEGA: float
#: The middle of the paper's periodic reference, rad (SR, SP, EP, WY).
PERIODIC_OFFSET: list[float]
#: Joint names of the default arm (SR, SP, EP, WY).
ARM_JOINT_NAMES: list[str]
#: The default patient models, per joint of the default arm (docs/scenarios.md).
ARM_PASSIVE_STIFFNESS: list[float]
ARM_PASSIVE_DAMPING: list[float]
ARM_REST_POSTURE: list[float]
ARM_RESISTIVE_DAMPING: list[float]
ARM_RESISTIVE_FRICTION: list[float]
RESISTIVE_SPEED: float
#: Where the patient models of other arms put the rest posture, as a fraction of each joint's range.
HUMAN_REST_FRACTION: float
#: Harmonics of exo.disturbance.fourier.
FOURIER_HARMONICS: int
#: The longest delay of a delay line (hardware delays, delay compensation), samples.
MAX_DELAY_SAMPLES: int
BRAKE_ENGAGE_TIME: float
#: The encodings of a recording's per-step channels, the default first.
MCAP_ENCODINGS: list[str]
#: The precisions of a recording's per-step values, the default first.
MCAP_PRECISIONS: list[str]
#: The threshold keywords of the safety layer.
SAFETY_THRESHOLD_KEYS: list[str]
#: The live view's limits: clients, max_clients, max_client_message (bytes), handshake_timeout
#: and write_timeout (s); empty without the live view.
LIVE_LIMITS: dict[str, float]

class ExoError(Exception):
    """Base class of every error exo raises."""

class ValidationError(ExoError, ValueError):
    """A bad argument; the message names the argument, what was expected and what was given."""

class ModelError(ValidationError):
    """An invalid arm model."""

class UrdfError(ModelError):
    """A URDF that exo cannot import."""

class SimulationError(ExoError, RuntimeError):
    """A failure while running a controller or a simulation."""

class RecordingError(ExoError, OSError):
    """An MCAP recording that cannot be written."""

@final
class ArmModel:
    """A serial chain of 4 revolute joints with its dynamics (immutable)."""

    @staticmethod
    def default_arm(height: float, mass: float) -> ArmModel: ...
    @staticmethod
    def from_params(names: list[str], params: dict[str, Any]) -> ArmModel: ...
    def params(self) -> dict[str, _F64]: ...
    @property
    def joint_names(self) -> list[str]: ...
    @property
    def n_joints(self) -> int: ...
    def mass_matrix(self, q: _ArrayLike) -> _F64: ...
    def gravity(self, q: _ArrayLike) -> _F64: ...
    def coriolis(self, q: _ArrayLike, qd: _ArrayLike) -> _F64: ...
    def coriolis_matrix(self, q: _ArrayLike, qd: _ArrayLike) -> _F64: ...
    def friction(self, qd: _ArrayLike) -> _F64: ...
    def inverse_dynamics(self, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike) -> _F64: ...
    def forward_dynamics(self, q: _ArrayLike, qd: _ArrayLike, tau: _ArrayLike) -> _F64: ...
    def kinetic_energy(self, q: _ArrayLike, qd: _ArrayLike) -> float: ...
    def potential_energy(self, q: _ArrayLike) -> float: ...
    def link_poses(self, q: _ArrayLike) -> _F64: ...
    def with_mass_scale(self, scale: float) -> ArmModel: ...

@final
class Controller:
    """A built-in controller (RBFNN + observer, PID, computed torque) and its state."""

    @staticmethod
    def rbfnn_dob(
        nominal: ArmModel,
        lam: _ArrayLike,
        k_obs: _ArrayLike,
        k_l: _ArrayLike,
        alpha: _ArrayLike,
        xi: _ArrayLike,
        sigma: float,
        centers: _ArrayLike | None,
        widths: _ArrayLike | None,
        inputs: str,
        use_rbf: bool,
        use_observer: bool,
        observer_sign: str,
        saturate: bool,
        delay_compensation: int,
        device: ArmModel | None = None,
        mode: tuple[str, dict[str, Any]] | None = None,
        rate_limit: _ArrayLike | None = None,
    ) -> Controller: ...
    @staticmethod
    def pid(n_joints: int, kp: _ArrayLike, ki: _ArrayLike, kd: _ArrayLike) -> Controller: ...
    @staticmethod
    def pid_tuned_gains(
        nominal: ArmModel, q0: _ArrayLike, omega: float, extra_damping: float
    ) -> tuple[_F64, _F64, _F64]: ...
    @staticmethod
    def computed_torque(
        nominal: ArmModel, kp: _ArrayLike, ki: _ArrayLike, kd: _ArrayLike, damping: _ArrayLike
    ) -> Controller: ...
    def step(
        self,
        t: float,
        q: _ArrayLike,
        qd: _ArrayLike,
        q_ref: _ArrayLike,
        qd_ref: _ArrayLike,
        qdd_ref: _ArrayLike,
        dt: float,
        sequence: int | None = None,
    ) -> _F64: ...
    def reset(self) -> None: ...
    def gains(self) -> dict[str, Any]: ...
    @property
    def kind(self) -> str: ...
    @property
    def n_joints(self) -> int: ...
    @property
    def disturbance_estimate(self) -> _F64 | None: ...
    @property
    def z(self) -> _F64 | None: ...
    @property
    def weights(self) -> _F64 | None: ...
    @property
    def centers(self) -> _F64 | None: ...
    @property
    def widths(self) -> _F64 | None: ...
    @property
    def delay_compensation(self) -> int | None: ...
    @staticmethod
    def safety_layer(
        controller: Controller, nominal: ArmModel, thresholds: dict[str, Any] | None = None
    ) -> Controller: ...
    def step_timed(
        self,
        t: float,
        q: _ArrayLike,
        qd: _ArrayLike,
        q_ref: _ArrayLike,
        qd_ref: _ArrayLike,
        qdd_ref: _ArrayLike,
        dt: float,
        cycle_time: float,
        sequence: int | None = None,
    ) -> _F64: ...
    def set_config(self, thresholds: dict[str, Any]) -> None: ...
    @property
    def trusted(self) -> tuple[list[bool], list[bool]] | None: ...
    @property
    def hold_fault(self) -> dict[str, Any] | None: ...
    @property
    def brake(self) -> bool: ...
    @property
    def chatter_warnings(self) -> int: ...
    def __copy__(self) -> Controller: ...
    def __deepcopy__(self, _memo: Any) -> Controller: ...
    @property
    def fault(self) -> dict[str, Any] | None: ...
    def clear_fault(self, keep_adaptation: bool | None = None) -> None: ...
    def safety_config(self) -> dict[str, Any] | None: ...
    @property
    def safety_counters(self) -> tuple[int, int] | None: ...
    def wrapped(self) -> Controller | None: ...
    def set_adaptation_bounds(
        self, weight_bound: _ArrayLike | None = None, disturbance_bound: _ArrayLike | None = None
    ) -> None: ...
    @property
    def bound_hits(self) -> tuple[int, int] | None: ...
    @property
    def mode(self) -> tuple[str, dict[str, Any]] | None: ...
    def set_mode(self, mode: tuple[str, dict[str, Any]]) -> None: ...
    @property
    def effort(self) -> _F64 | None: ...

@final
class Trajectory:
    """A reference trajectory q_d(t), q̇_d(t), q̈_d(t) for the 4 joints."""

    @staticmethod
    def periodic() -> Trajectory: ...
    @staticmethod
    def multisine(
        offset: _ArrayLike, amplitude: _ArrayLike, frequency: _ArrayLike, phase: _ArrayLike
    ) -> Trajectory: ...
    @staticmethod
    def hold(q: _ArrayLike) -> Trajectory: ...
    @staticmethod
    def min_jerk(q0: _ArrayLike, q1: _ArrayLike, t0: float, duration: float) -> Trajectory: ...
    @staticmethod
    def via_points(times: _ArrayLike, positions: _ArrayLike) -> Trajectory: ...
    @staticmethod
    def sampled(times: _ArrayLike, q: _ArrayLike, qd: _ArrayLike, qdd: _ArrayLike) -> Trajectory: ...
    def sample(self, t: float) -> tuple[_F64, _F64, _F64]: ...
    @property
    def name(self) -> str: ...
    @property
    def n_joints(self) -> int: ...

@final
class Disturbance:
    """A built-in disturbance d(t, q, q̇) = τ_h − F_ext, N·m, added to τ_c in the plant."""

    @staticmethod
    def paper() -> Disturbance: ...
    @staticmethod
    def paper_interaction() -> Disturbance: ...
    @staticmethod
    def paper_external() -> Disturbance: ...
    @staticmethod
    def none() -> Disturbance: ...
    @staticmethod
    def passive(stiffness: _ArrayLike, damping: _ArrayLike, rest: _ArrayLike) -> Disturbance: ...
    @staticmethod
    def active_assisted(
        nominal: ArmModel, reference: Trajectory, fraction: _ArrayLike, delay: float
    ) -> Disturbance: ...
    @staticmethod
    def resistive(
        damping: _ArrayLike, friction: _ArrayLike, speed: float, n_joints: int | None = None
    ) -> Disturbance: ...
    @staticmethod
    def for_arm(arm: ArmModel, kind: str) -> Disturbance: ...
    @staticmethod
    def fourier(mean: _ArrayLike, cos: _ArrayLike, sin: _ArrayLike, frequency: float) -> Disturbance: ...
    @staticmethod
    def sum(parts: list[Disturbance]) -> Disturbance: ...
    @staticmethod
    def scaled(inner: Disturbance, factor: float) -> Disturbance: ...
    def torque(self, t: float, q: _ArrayLike, qd: _ArrayLike) -> _F64: ...
    @property
    def name(self) -> str: ...

def simulate(run: RunConfig, record: McapRecorder | None = None) -> dict[str, Any]:
    """One closed-loop run of ``run`` (see ``exo.simulate``), streamed into ``record`` if given."""

def fitted_gains(arm: ArmModel, kind: str, dt: float, hardware: Hardware | None = None) -> dict[str, Any]:
    """exo-core's ``for_arm`` gains of ``kind`` ("rbfnn_dob", "pid", "computed_torque"), capped
    through ``hardware`` (None: ideal)."""

def stability_margins(controller: Controller, arm: ArmModel, dt: float) -> tuple[_F64, float]:
    """Each joint's discrete-time stability margin (n,) of the controller's gains on ``arm``, and
    the whole arm's coupled velocity-loop margin."""

def hardware_margins(
    controller: Controller, arm: ArmModel, dt: float, hardware: Hardware | None
) -> dict[str, Any]:
    """The margins through ``hardware``: (n,) arrays ``margins``, ``velocity``, ``stiffness``,
    ``integral``, ``network``, ``torque_ripple`` (N·m RMS) and the number ``coupled``."""

FIT_SAFETY: float
STABILITY_MARGIN_CAP: float
HARD_STOP_STEP_FRACTION: float
HARD_STOP_DAMPING_RATIO: float

ESTIMATOR_NAMES: list[str]

@final
class Hardware:
    """exo-core's encoder, velocity estimator and actuator models for a run. Without
    ``sensor_offset`` it serves a plant of any joint count; with it, plants of that many joints
    only (``params()["sensor_offset"]`` is None when none was given)."""

    def __new__(
        cls,
        *,
        sensor_resolution: float | None = None,
        sensor_noise: float | None = None,
        sensor_offset: _ArrayLike | None = None,
        sensor_dropout: float | None = None,
        sensor_delay: int | None = None,
        estimator: str | None = None,
        estimator_param: float | None = None,
        actuator_delay: int | None = None,
        current_loop_hz: float | None = None,
        torque_resolution: float | None = None,
        torque_noise: float | None = None,
        brake_engage_time: float | None = None,
        brake_holding_torque: _ArrayLike | None = None,
    ) -> Hardware:
        """``brake_engage_time`` s (None: no brakes; else holding brakes on every joint engaging
        that long after the safety layer asks, usual 0.005 – 0.1); ``brake_holding_torque`` N·m
        per joint (None: the plant's effort limits at the run's start; usual 0.5 – 2 × them)."""
    @staticmethod
    def ideal() -> Hardware: ...
    @staticmethod
    def typical() -> Hardware: ...
    def params(self) -> dict[str, Any]: ...
    def __eq__(self, value: object, /) -> bool: ...

@final
class McapRecorder:
    """An MCAP file being written (exo.McapRecorder wraps it)."""

    def __new__(
        cls,
        path: str,
        joint_names: list[str],
        metadata: dict[str, str] | None = None,
        attachments: list[tuple[str, str, bytes]] = ...,
        encoding: str = "protobuf",
        precision: str = "float64",
        live: int | None = None,
        real_time: bool = False,
        live_clients: int | None = None,
    ) -> McapRecorder: ...
    @property
    def live_port(self) -> int | None: ...
    def set_arm(self, arm: ArmModel) -> None: ...
    def set_description(self, text: str) -> None: ...
    def add_metadata(
        self, entries: dict[str, str], attachments: list[tuple[str, str, bytes]] = ...
    ) -> None: ...
    def log(self, t: float, fields: dict[str, Any], extra: dict[str, Any] | None = None) -> None: ...
    def close(self, status: str = "ok", reason: str | None = None) -> None: ...
    @property
    def closed(self) -> bool: ...
    @property
    def steps(self) -> int: ...
    @property
    def path(self) -> str: ...

def read_mcap(path: str) -> dict[str, Any]: ...

# The rehabilitation modes (crates/exo-py/src/modes.rs; docs/modes.md).
MODE_NAMES: list[str]
SWITCH_RATE_LIMIT: float

def device_arm(height: float, mass: float) -> ArmModel: ...
def voluntary_patient(
    limb_and_device: ArmModel,
    device: ArmModel,
    intention: Trajectory,
    reaction: float,
    stiffness: _ArrayLike,
    damping: _ArrayLike,
    strength: _ArrayLike,
    start: float,
    end: float,
    repetitions: int,
    period: float,
) -> Disturbance: ...

@final
class RunConfig:
    def __new__(
        cls,
        *,
        plant: ArmModel,
        controller: Controller | Any,
        reference: Trajectory | tuple[_ArrayLike, _ArrayLike, _ArrayLike],
        duration: float,
        dt: float,
        substeps: int,
        speed_bound: float,
        disturbance: str | None | Disturbance | Callable[[float, _F64, _F64], _ArrayLike],
        disturbance_scale: float,
        q0: _ArrayLike | None = None,
        qd0: _ArrayLike | None = None,
        hardware: Hardware | None = None,
        seed: int = 0,
        hard_stops: tuple[float, float] | None = None,
    ) -> RunConfig: ...
    @property
    def plant(self) -> ArmModel: ...
    @property
    def controller(self) -> Controller | Any: ...
    @property
    def reference(self) -> Trajectory | tuple[_ArrayLike, _ArrayLike, _ArrayLike]: ...
    @property
    def duration(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def substeps(self) -> int: ...
    @property
    def speed_bound(self) -> float: ...
    @property
    def disturbance(self) -> str | None | Disturbance | Callable[[float, _F64, _F64], _ArrayLike]: ...
    @property
    def disturbance_scale(self) -> float: ...
    @property
    def q0(self) -> _ArrayLike | None: ...
    @property
    def qd0(self) -> _ArrayLike | None: ...
    @property
    def hardware(self) -> Hardware | None: ...
    @property
    def seed(self) -> int: ...
    @property
    def hard_stops(self) -> tuple[float, float] | None: ...

def simulate_batch(runs: list[RunConfig], workers: int | None = None) -> list[dict[str, Any]]: ...

# The coupled plant (crates/exo-py/src/coupled.rs; docs/coupled.md).
HUMAN_ARM_JOINT_NAMES: list[str]
HUMAN_ARM_RANGES: list[tuple[float, float]]
HUMAN_OF_DEVICE: list[int]
CUFF_NAMES: list[str]
CUFF_FRACTIONS: list[float]
CUFF_STIFFNESS: list[float]
CUFF_ROTATIONAL_STIFFNESS: list[float]
CUFF_DAMPING: float
CUFF_ROTATIONAL_DAMPING: float
MAX_CUFF_SUBSTEPS: int

def simulate_coupled(
    *,
    height: float,
    mass: float,
    offsets: list[list[float]],
    tilts: list[list[float]],
    cuffs: list[
        tuple[
            tuple[float, float, float],
            tuple[float, float, float],
            tuple[float, float, float],
            tuple[float, float, float],
            float | None,
        ]
    ],
    controller: Any,
    reference: Trajectory,
    patient: Any,
    patient_scale: float,
    duration: float,
    dt: float,
    substeps: int,
    speed_bound: float,
    q0: _ArrayLike | None = None,
    qd0: _ArrayLike | None = None,
) -> dict[str, Any]:
    """One closed-loop run on the coupled plant (see ``exo.simulate`` with an ``exo.CoupledPlant``)."""

def human_arm_model(
    *, height: float, mass: float, offsets: list[list[float]], tilts: list[list[float]]
) -> ArmModel:
    """The human arm of the coupled plant alone (7 joints), as an ArmModel."""

def simulate_coupled_batch(runs: list[dict[str, Any]], workers: int | None = None) -> list[dict[str, Any]]:
    """Many coupled runs (each a dict of ``simulate_coupled``'s keyword arguments) in parallel."""
