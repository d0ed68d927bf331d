"""Hardware in the loop: the encoders, the velocity estimator and the actuators between a
controller and the arm (exo-core's ``hardware`` module; the models, their sources and what they
do to the paper's controller are in ``docs/hardware.md``).

``exo.simulate(plant, ctrl, hardware=exo.Hardware(sensor=exo.Sensor(bits=14),
estimator=exo.hardware.alpha_beta(400.0), actuator=exo.Actuator(delay=1)), seed=0)`` runs the
controller on the encoder readings and the estimated q̇, and applies its torque through the
actuator; the run stays in Rust, without the GIL. The presets :func:`ideal` and :func:`typical`
are exo-core's own (``Hardware::ideal()`` / ``Hardware::typical()``), not retyped here.

Every run with hardware records ``q_measured`` (the reading q̃), ``qd_estimated`` (q̂̇) and
``tau_commanded`` (τ_c, saturated) beside the true ``q``, ``qd`` and the applied ``tau``; a run
without hardware (``hardware=None``) has them as ``None``; with :func:`ideal` they equal
``q``, ``qd`` and ``tau``.

A :class:`Brake` (``Hardware(..., brake=exo.Brake())``) holds every joint once the safety layer
asks for it (``exo.SafetyConfig(brake=True)``, a fault latched) and its engage time has passed;
``docs/safety.md`` measures the safe state with and without it.

A leaf module: it imports nothing of exo but the binding and :mod:`exo.errors`.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from . import _core
from .errors import ValidationError

__all__ = [
    "Actuator",
    "BRAKE_ENGAGE_TIME",
    "Brake",
    "actuation_delay",
    "check_seed",
    "ESTIMATOR_NAMES",
    "Estimator",
    "HARDWARE_PRESETS",
    "Hardware",
    "MAX_DELAY_SAMPLES",
    "Sensor",
    "alpha_beta",
    "as_hardware",
    "backward_difference",
    "ideal",
    "levant",
    "low_pass",
    "typical",
]

#: The velocity estimators exo-core has, by name.
ESTIMATOR_NAMES: tuple[str, ...] = tuple(_core.ESTIMATOR_NAMES)

#: The longest sensor or actuator delay, and delay compensation, in samples (exo-core
#: MAX_DELAY_SAMPLES): 16 ms at 1 kHz.
MAX_DELAY_SAMPLES: int = _core.MAX_DELAY_SAMPLES

#: The default engage time of a :class:`Brake`, s (exo-core BRAKE_ENGAGE_TIME: spring-applied
#: holding brakes of servo joints engage in 10 – 50 ms).
BRAKE_ENGAGE_TIME: float = _core.BRAKE_ENGAGE_TIME

#: The preset names a config or the CLI may give for its hardware.
HARDWARE_PRESETS: tuple[str, ...] = ("ideal", "typical")


def _real(name: str, value: Any, unit: str, *, optional: bool = False) -> Any:
    """``value`` as a float when it is one real number (Python or numpy; NaN and infinities
    pass, exo-core's setters judge the value), None when ``optional`` and None; else (an array,
    a bool, a string) :class:`exo.ValidationError` naming ``name``."""
    if value is None and optional:
        return None
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        try:
            return float(value)
        except OverflowError:
            pass
    what = "a number or None" if optional else "a number"
    raise ValidationError(f"{name}: expected {what} in {unit}, got {_describe(value)}")


def _describe(value: Any) -> str:
    shape = getattr(value, "shape", None)
    if shape is not None and shape != ():
        return f"{type(value).__name__} of shape {tuple(shape)}"
    return f"{value!r:.60}"


@dataclass(frozen=True)
class Sensor:
    """The joint encoders: ``bits`` (2^bits counts per revolution, Δ = 2π / 2^bits; 12–14 for
    magnetic absolute encoders, 17–20 for optical rings) or ``resolution`` Δ, rad per count
    (0: continuous); ``noise`` σ, rad (Gaussian, 0 – 1e-3); ``offset`` rad per joint (a
    mis-calibrated zero); ``dropout`` probability per sample that a reading is lost and the last
    held ([0, 1), usually < 0.01); ``delay`` samples (0 – 2)."""

    bits: int | None = None
    resolution: float = 0.0
    noise: float = 0.0
    offset: tuple[float, ...] | None = None
    dropout: float = 0.0
    delay: int = 0

    def resolution_rad(self) -> float:
        """Δ, rad per count (from ``bits`` when given)."""
        resolution = _real("sensor.resolution", self.resolution, "rad per count")
        if self.bits is None:
            return resolution
        if isinstance(self.bits, bool) or not isinstance(self.bits, int) or not 1 <= self.bits <= 32:
            raise ValidationError(f"sensor.bits: expected an integer in 1..=32, got {self.bits!r}")
        if resolution:
            raise ValidationError("sensor: give either bits or resolution, not both")
        return 2.0 * math.pi / 2.0**self.bits


@dataclass(frozen=True)
class Estimator:
    """A velocity estimator run on the encoder readings: ``name`` one of :data:`ESTIMATOR_NAMES`
    and its one parameter (``low_pass``: cutoff, Hz; ``alpha_beta``: bandwidth, Hz; ``levant``:
    Lipschitz constant of q̈, rad/s²; ``backward_difference``: none). Made by
    :func:`backward_difference`, :func:`low_pass`, :func:`alpha_beta`, :func:`levant`."""

    name: str
    param: float | None = None


def backward_difference() -> Estimator:
    """q̂̇_k = (q̃_k − q̃_{k−1}) / dt."""
    return Estimator("backward_difference")


def low_pass(cutoff_hz: float) -> Estimator:
    """The backward difference through a first-order low-pass of cutoff ``cutoff_hz``, Hz."""
    return Estimator("low_pass", cutoff_hz)


def alpha_beta(bandwidth_hz: float) -> Estimator:
    """A critically damped alpha-beta tracker of bandwidth ``bandwidth_hz``, Hz."""
    return Estimator("alpha_beta", bandwidth_hz)


def levant(lipschitz: float) -> Estimator:
    """Levant's robust exact differentiator for |q̈| ≤ ``lipschitz``, rad/s²."""
    return Estimator("levant", lipschitz)


@dataclass(frozen=True)
class Actuator:
    """The joint actuators: ``delay`` samples before a command acts (1: applied in the next bus
    cycle); ``current_loop_hz`` the first-order current-loop bandwidth, Hz (None: infinite;
    0.5 – 4 kHz for servo drives); ``torque_resolution`` N·m per LSB (0: continuous);
    ``torque_noise`` σ, N·m."""

    delay: int = 0
    current_loop_hz: float | None = None
    torque_resolution: float = 0.0
    torque_noise: float = 0.0


@dataclass(frozen=True)
class Brake:
    """A holding brake on every joint (exo-core's ``Brake``), engaged when the safety layer asks
    (``exo.SafetyConfig(brake=True)`` and a fault latched): ``engage_time`` s from the request to
    holding (usual 0.005 – 0.1; default :data:`BRAKE_ENGAGE_TIME` = 0.02); ``holding_torque``
    the largest torque each engaged brake holds, N·m per joint (usual 0.5 – 2 × the effort
    limit), or None: the effort limits of the plant of the run, taken when it starts. Beyond its
    holding torque a joint slips against it. Given, the hardware serves plants of as many
    joints."""

    engage_time: float = BRAKE_ENGAGE_TIME
    holding_torque: tuple[float, ...] | None = None


@dataclass(frozen=True)
class Hardware:
    """Sensor, velocity estimator (None: the controller gets the exact q̇), actuator and brake
    (None: no brakes) of a run. Checked when made (by exo-core's own setters, each error naming
    the argument)."""

    sensor: Sensor = field(default_factory=Sensor)
    estimator: Estimator | None = None
    actuator: Actuator = field(default_factory=Actuator)
    brake: Brake | None = None
    _inner: Any = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name, value, kind in (
            ("sensor", self.sensor, Sensor),
            ("actuator", self.actuator, Actuator),
        ):
            if not isinstance(value, kind):
                raise ValidationError(f"{name}: expected an exo.{kind.__name__}, got {type(value).__name__}")
        if self.brake is not None and not isinstance(self.brake, Brake):
            raise ValidationError(f"brake: expected None or an exo.Brake, got {type(self.brake).__name__}")
        if self.estimator is not None and not isinstance(self.estimator, Estimator):
            raise ValidationError(
                f"estimator: expected None or an exo.hardware.Estimator, got {type(self.estimator).__name__}"
            )
        s, a, e, b = self.sensor, self.actuator, self.estimator, self.brake
        if e is not None and not isinstance(e.name, str):
            raise ValidationError(
                f"estimator.name: expected one of {', '.join(ESTIMATOR_NAMES)}, got {e.name!r:.60}"
            )
        inner = _core.Hardware(
            sensor_resolution=s.resolution_rad(),
            sensor_noise=_real("sensor.noise", s.noise, "rad"),
            sensor_offset=s.offset,
            sensor_dropout=_real("sensor.dropout", s.dropout, "probability per sample"),
            sensor_delay=s.delay,
            estimator=None if e is None else e.name,
            estimator_param=None
            if e is None
            else _real("estimator.param", e.param, "its unit", optional=True),
            actuator_delay=a.delay,
            current_loop_hz=_real("actuator.current_loop_hz", a.current_loop_hz, "Hz", optional=True),
            torque_resolution=_real("actuator.torque_resolution", a.torque_resolution, "N·m per LSB"),
            torque_noise=_real("actuator.torque_noise", a.torque_noise, "N·m"),
            brake_engage_time=None if b is None else _real("brake.engage_time", b.engage_time, "s"),
            brake_holding_torque=None if b is None else b.holding_torque,
        )
        object.__setattr__(self, "_inner", inner)

    @property
    def is_random(self) -> bool:
        """Whether a run through this hardware depends on its seed: encoder noise, reading
        dropout or torque noise. Through deterministic hardware (``typical()`` has none of them)
        every seed repeats the same run."""
        return self.sensor.noise > 0 or self.sensor.dropout > 0 or self.actuator.torque_noise > 0

    @classmethod
    def _from_core(cls, inner: Any) -> Hardware:
        p = inner.params()
        given = p["sensor_offset"]
        offset = () if given is None else tuple(float(x) for x in given)
        return cls(
            sensor=Sensor(
                resolution=p["sensor_resolution"],
                noise=p["sensor_noise"],
                offset=None if not any(offset) else offset,
                dropout=p["sensor_dropout"],
                delay=p["sensor_delay"],
            ),
            estimator=None if p["estimator"] is None else Estimator(p["estimator"], p["estimator_param"]),
            actuator=Actuator(
                delay=p["actuator_delay"],
                current_loop_hz=p["current_loop_hz"],
                torque_resolution=p["torque_resolution"],
                torque_noise=p["torque_noise"],
            ),
            brake=None
            if p["brake_engage_time"] is None
            else Brake(
                p["brake_engage_time"],
                None
                if p["brake_holding_torque"] is None
                else tuple(float(x) for x in p["brake_holding_torque"]),
            ),
        )


def ideal() -> Hardware:
    """Perfect hardware: the exact q and q̇, the torque applied at once (runs bit-identical to
    runs without hardware, with the hardware arrays equal to q, qd and tau)."""
    return Hardware._from_core(_core.Hardware.ideal())


def typical() -> Hardware:
    """Typical exoskeleton hardware (exo-core's ``Hardware::typical()``): a 14-bit encoder, an
    alpha-beta tracker at 400 Hz, one sample of actuator delay, a 1 kHz current loop, 0.01 N·m
    torque steps. The paper-gain RBFNN-DOB diverges through it at 1 kHz and tracks at 2 kHz
    (``docs/hardware.md``)."""
    return Hardware._from_core(_core.Hardware.typical())


def _part(name: str, kind: type, spec: Any) -> Any:
    if isinstance(spec, kind):
        return spec
    if isinstance(spec, Mapping):
        try:
            return kind(**spec)
        except TypeError as e:
            raise ValidationError(f"hardware.{name}: {e}") from None
    raise ValidationError(
        f"hardware.{name}: expected an exo.{kind.__name__} or a dict of its fields, got {spec!r}"
    )


def actuation_delay(spec: Any) -> int:
    """The actuator's delay of the hardware ``spec`` (as for :func:`as_hardware`), samples; 0
    without hardware. It is the ``delay_compensation`` an ``exo.RbfnnDobController`` running on
    that hardware should be given (1 for ``"typical"``)."""
    hw = as_hardware(spec)
    return 0 if hw is None else hw.actuator.delay


def as_hardware(spec: Any, name: str = "hardware") -> Hardware | None:
    """``spec`` as hardware: None (no hardware), a preset name of :data:`HARDWARE_PRESETS`, an
    :class:`Hardware`, or plain data ``{"sensor": {...}, "estimator": "backward_difference" |
    {"name": ..., "param": ...}, "actuator": {...}, "brake": None | {...}}`` (fields as
    :class:`Sensor`, :class:`Estimator`, :class:`Actuator`, :class:`Brake`; no ``brake``: no
    brakes)."""
    if spec is None or isinstance(spec, Hardware):
        return spec
    if isinstance(spec, str):
        if spec == "ideal":
            return ideal()
        if spec == "typical":
            return typical()
        raise ValidationError(
            f"{name}: expected None, one of {', '.join(HARDWARE_PRESETS)}, or a dict, got {spec!r}"
        )
    if isinstance(spec, Mapping):
        unknown = [k for k in spec if k not in ("sensor", "estimator", "actuator", "brake")]
        if unknown:
            raise ValidationError(
                f"{name}: unknown key {unknown[0]!r}; expected sensor, estimator, actuator, brake"
            )
        brake = spec.get("brake")
        est = spec.get("estimator")
        if isinstance(est, str):
            est = Estimator(est)
        elif est is not None:
            est = _part("estimator", Estimator, est)
        return Hardware(
            sensor=_part("sensor", Sensor, spec.get("sensor", Sensor())),
            estimator=est,
            actuator=_part("actuator", Actuator, spec.get("actuator", Actuator())),
            brake=None if brake is None else _part("brake", Brake, brake),
        )
    raise ValidationError(
        f"{name}: expected None, one of {', '.join(HARDWARE_PRESETS)}, an exo.Hardware or a dict, "
        f"got {type(spec).__name__}"
    )


def check_seed(seed: Any) -> int:
    """``seed`` as the noise seed of a run: an integer in [0, 2^64)."""
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= int(seed) < 2**64:
        raise ValidationError(f"seed: expected an integer in [0, 2**64), got {seed!r}")
    return int(seed)
