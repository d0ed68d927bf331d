"""Named gain sets of the built-in controllers: ``exo.RbfnnDobController(arm, gains="tuned")``.

* ``"paper"`` — the paper's §4 gains (exo-core's ``RbfnnDobGains::paper()``, via the binding);
  Table 2 runs them, and they stay the default.
* ``"tuned"`` — the preset found by :func:`exo.tune` for the default arm (1.75 m, 75 kg) at
  1 kHz, read from the one preset file ``exo/data/tuned_gains.json`` (its ``command`` field
  reproduces it; ``docs/sweeps.md`` tells how it was found and how it does).

The gains of ``rbfnn_dob`` (eq. (58), (59), (50)–(54)): ``lam`` Λ of z = Λe + ė, 1/s (5–500);
``k_obs`` K, the observer gain, N·m·s/rad (0.5–50); ``k_l`` K_l, N·m·s/rad (0.5–50); ``alpha``
α, dimensionless (K_l α is one product; 1); ``xi`` Ξ, the adaptation rate of eq. (59) (0.1–100);
``sigma`` σ, the σ-modification of eq. (59) (0.01–1). A gain is a scalar (every joint) or one
value per joint.

A **gains file** (what ``exo tune`` writes, :func:`write_gains_file`) holds one controller's
gains for one arm; ``gains="out/gains.json"`` (any path ending in ``.json`` or holding a ``/``)
reads it instead of a named set, checked by the one reader :func:`read_gains_file`.

A leaf module: it imports nothing of exo but the binding and :mod:`exo.errors`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import warnings
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from . import _core
from .errors import ModelError, TuningWarning, ValidationError

__all__ = [
    "PRESET_FILE",
    "gain_set",
    "gain_set_names",
    "preset_data",
    "GAINS_FORMAT",
    "GAINS_VERSION",
    "GAINS_KEYS",
    "FILE_CONTROLLERS",
    "GainsFile",
    "arm_sha256",
    "file_sha256",
    "is_gains_path",
    "read_gains_file",
    "write_gains_file",
    "check_gains_arm",
]

#: The preset file, inside the package.
PRESET_FILE = "data/tuned_gains.json"


@cache
def _file() -> dict[str, Any]:
    return json.loads(resources.files("exo").joinpath(PRESET_FILE).read_text(encoding="utf-8"))


def preset_data() -> dict[str, Any]:
    """The whole preset file (gains, objective, settings and the reproducing command), a copy."""
    return json.loads(json.dumps(_file()))


def _sets(controller: str) -> dict[str, dict[str, Any]]:
    sets: dict[str, dict[str, Any]] = {}
    if controller == "rbfnn_dob":
        sets["paper"] = dict(_core.PAPER_RBFNN_DOB_GAINS)
    shipped = _file()["presets"].get(controller)
    if shipped is not None:
        sets["tuned"] = dict(shipped["gains"])
    return sets


def gain_set_names(controller: str = "rbfnn_dob") -> tuple[str, ...]:
    """The names of ``controller``'s gain sets (``("paper", "tuned")`` for ``rbfnn_dob``)."""
    return tuple(_sets(controller))


def gain_set(controller: str = "rbfnn_dob", name: Any = "tuned", arm: Any = None) -> dict[str, Any]:
    """The gain set ``name`` of ``controller`` as keyword arguments of its constructor (a fresh
    dict; per-joint gains are lists). A name it does not have raises :class:`exo.ValidationError`
    listing the names it has. A path to a gains file (:func:`is_gains_path`) reads that file's
    gains (:func:`read_gains_file` with ``controller`` and ``arm``)."""
    if is_gains_path(name):
        return read_gains_file(name, controller=controller, arm=arm).gains
    sets = _sets(controller)
    if not isinstance(name, str) or name not in sets:
        have = ", ".join(repr(n) for n in sets) or "none"
        raise ValidationError(f"gains: expected a gain set name of {controller} ({have}), got {name!r}")
    return json.loads(json.dumps(sets[name]))


# ---------------------------------------------------------------------------------------------
# Gains files: what `exo tune` writes and `exo run --gains FILE`, `Controller(arm, gains=FILE)`
# and `exo check --gains FILE` read. One reader, validated as a schema.

#: The ``format`` value of a gains file.
GAINS_FORMAT = "exo-gains"
#: The schema version of a gains file this exo writes and reads.
GAINS_VERSION = 1
#: The controllers a gains file can hold, with the gains each must give (keyword arguments of
#: the constructor that :data:`FILE_CONTROLLERS` names) and the optional ones.
GAINS_KEYS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "rbfnn_dob": (("lam", "k_obs", "k_l", "xi", "sigma"), ("alpha",)),
    "pid": (("kp", "ki", "kd"), ()),
    "computed_torque": (("kp", "ki", "kd", "damping"), ()),
}
#: The built-in controller (a name of :data:`exo.BUILTIN_CONTROLLERS`) whose constructor takes a
#: gains file's gains: ``"pid"`` gains are K_p, K_i, K_d of :class:`exo.PidController`.
FILE_CONTROLLERS: dict[str, str] = {
    "rbfnn_dob": "rbfnn_dob",
    "pid": "pid_paper",
    "computed_torque": "computed_torque",
}
#: Gains that are one value for every joint (not a list per joint).
_SCALAR_GAINS = ("sigma",)


@dataclass(frozen=True)
class GainsFile:
    """A gains file, read and checked by :func:`read_gains_file`.

    Attributes:
        path: the file.
        controller: ``"rbfnn_dob"``, ``"pid"`` or ``"computed_torque"`` (:data:`GAINS_KEYS`).
        gains: keyword arguments of that controller's constructor (per-joint gains are lists).
        joint_names: the joints of the arm the gains were tuned for, in chain order.
        model_sha256: :func:`arm_sha256` of that arm (names, masses, lengths, limits).
        arm_file, arm_file_sha256: the description file it was read from and the SHA-256 of its
            bytes (None for an arm not read from a file).
        dt: the control period the gains were tuned at, s.
        hardware: the hardware they were tuned under (None: ideal; a preset name or plain data).
        delay_compensation: the actuation delay (control periods) the rbfnn_dob controller
            predicts across; 0 for the other controllers.
        score: the tuning's objective of these gains (rad; smaller is better), or None.
        margin: their smallest stability margin at ``dt`` (:func:`exo.check_stability`), or None.
        exo_version: the exo that wrote the file.
        data: the whole file as read.
    """

    path: str
    controller: str
    gains: dict[str, Any]
    joint_names: list[str]
    model_sha256: str
    arm_file: str | None
    arm_file_sha256: str | None
    dt: float
    hardware: Any
    delay_compensation: int
    score: float | None
    margin: float | None
    exo_version: str
    data: dict[str, Any] = field(repr=False, default_factory=dict)

    @property
    def batch_controller(self) -> str:
        """The built-in controller name :attr:`gains` are keyword arguments of."""
        return FILE_CONTROLLERS[self.controller]


def arm_sha256(arm: Any) -> str:
    """The SHA-256 (hex) of an arm model: its joint names and every parameter of
    :meth:`exo.ArmModel.params`, exactly (floats as Python writes them back without loss)."""
    params = {k: np.asarray(v, dtype=float).ravel().tolist() for k, v in sorted(arm.params().items())}
    text = json.dumps({"joint_names": list(arm.joint_names), "params": params}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()


def file_sha256(path: str | os.PathLike[str]) -> str:
    """The SHA-256 (hex) of a file's bytes."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _plain(value: Any) -> Any:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value


def write_gains_file(
    path: str | os.PathLike[str],
    *,
    controller: str,
    gains: dict[str, Any],
    arm: Any,
    dt: float,
    hardware: Any = None,
    delay_compensation: int = 0,
    score: float | None = None,
    margin: float | None = None,
    arm_file: str | os.PathLike[str] | None = None,
    exo_version: str = _core.__version__,
    extra: dict[str, Any] | None = None,
) -> Path:
    """Write a gains file (JSON, :data:`GAINS_FORMAT` version :data:`GAINS_VERSION`): the
    controller, its gains, the arm (joint names, :func:`arm_sha256`, the description file and its
    SHA-256), dt, the hardware, the score, the margin and the exo version; ``extra`` goes under
    ``"tuning"``. It is read back (and so checked) before this returns."""
    data: dict[str, Any] = {
        "format": GAINS_FORMAT,
        "version": GAINS_VERSION,
        "controller": controller,
        "gains": _plain(gains),
        "arm": {
            "joint_names": list(arm.joint_names),
            "model_sha256": arm_sha256(arm),
            "file": None if arm_file is None else str(arm_file),
            "file_sha256": None if arm_file is None else file_sha256(arm_file),
        },
        "dt": float(dt),
        "hardware": _plain(hardware),
        "delay_compensation": int(delay_compensation),
        "score": None if score is None else float(score),
        "margin": None if margin is None else float(margin),
        "exo_version": exo_version,
    }
    if extra is not None:
        data["tuning"] = _plain(extra)
    out = Path(path)
    out.write_text(json.dumps(data, indent=2) + "\n", encoding="utf-8")
    read_gains_file(out)
    return out


def is_gains_path(value: Any) -> bool:
    """Whether ``gains=value`` names a gains file rather than a gain set (a path object, or a
    string ending in ``.json`` or holding a directory separator)."""
    if isinstance(value, os.PathLike):
        return True
    return isinstance(value, str) and (value.lower().endswith(".json") or os.sep in value or "/" in value)


def _bad(path: Any, key: str, expected: str, got: Any) -> ModelError:
    shown = repr(got)
    if len(shown) > 80:
        shown = shown[:77] + "..."
    return ModelError(f"gains file {str(path)!r}: key {key!r}: expected {expected}, got {shown}")


def _number(path: Any, key: str, value: Any, *, positive: bool = False, optional: bool = False) -> Any:
    if value is None and optional:
        return None
    ok = isinstance(value, (int, float)) and not isinstance(value, bool)
    try:
        ok = ok and math.isfinite(float(value))
    except OverflowError:  # an integer too large for a float
        ok = False
    if not ok or (positive and value <= 0):
        raise _bad(
            path,
            key,
            ("a finite number > 0" if positive else "a finite number") + (" or null" if optional else ""),
            value,
        )
    return float(value)


def read_gains_file(
    path: str | os.PathLike[str], *, controller: str | None = None, arm: Any = None
) -> GainsFile:
    """Read and check a gains file (the one reader of exo). Anything wrong with it — unreadable,
    not JSON, not an exo gains file, a key missing or of the wrong type, a gain that is not a
    finite number ≥ 0 or not one per joint — raises :class:`exo.ModelError` naming the file and
    the key. With ``controller`` (``"rbfnn_dob"``, ``"pid"`` or ``"computed_torque"``) a file for
    another controller is refused. With ``arm`` (an :class:`exo.ArmModel`): gains for other
    joints (names or count) are refused (ModelError); gains for the same joints of a model that
    differs (:func:`arm_sha256`: masses, lengths, limits) load with a :class:`exo.TuningWarning`
    (their margin and score were found on the other model: check them on this one)."""
    if not isinstance(path, (str, os.PathLike)):
        raise ValidationError(f"gains: expected the path of a gains file, got {type(path).__name__}")
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as e:
        why = e.strerror if isinstance(e, OSError) and e.strerror else str(e)
        raise ModelError(f"gains file {name!r}: cannot be read ({why})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as e:
        raise ModelError(
            f"gains file {name!r}: not JSON (line {e.lineno}, column {e.colno}: {e.msg})"
        ) from None
    except RecursionError:
        raise ModelError(f"gains file {name!r}: not an exo gains file (JSON nested too deeply)") from None
    if not isinstance(data, dict):
        raise ModelError(
            f"gains file {name!r}: expected a JSON object (an exo gains file), got a {type(data).__name__}"
        )
    if data.get("format") != GAINS_FORMAT:
        raise _bad(name, "format", f"{GAINS_FORMAT!r} (a file written by exo tune)", data.get("format"))
    if data.get("version") != GAINS_VERSION:
        raise _bad(
            name, "version", f"{GAINS_VERSION} (this exo reads version {GAINS_VERSION})", data.get("version")
        )
    kind = data.get("controller")
    if not isinstance(kind, str) or kind not in GAINS_KEYS:
        raise _bad(name, "controller", f"one of {', '.join(GAINS_KEYS)}", kind)
    if controller is not None and kind != controller:
        raise _bad(name, "controller", f"gains of {controller} (the controller asked for)", kind)
    a = data.get("arm")
    if not isinstance(a, dict):
        raise _bad(name, "arm", "an object (joint_names, model_sha256, file, file_sha256)", a)
    joints = a.get("joint_names")
    if not isinstance(joints, list) or not joints or not all(isinstance(j, str) for j in joints):
        raise _bad(name, "arm.joint_names", "a non-empty list of joint names", joints)
    n = len(joints)
    digest = a.get("model_sha256")
    if not isinstance(digest, str) or len(digest) != 64:
        raise _bad(name, "arm.model_sha256", "a SHA-256 in hex (64 characters)", digest)
    for key in ("file", "file_sha256"):
        if a.get(key) is not None and not isinstance(a.get(key), str):
            raise _bad(name, f"arm.{key}", "a string or null", a.get(key))
    g = data.get("gains")
    if not isinstance(g, dict):
        raise _bad(name, "gains", f"an object of {kind}'s gains", g)
    need, may = GAINS_KEYS[kind]
    for key in g:
        if key not in need + may:
            raise ModelError(
                f"gains file {name!r}: key 'gains.{key}': not a gain of {kind}; expected some of "
                f"{', '.join(need + may)}"
            )
    gains: dict[str, Any] = {}
    for key in need + may:
        if key not in g:
            if key in may:
                continue
            raise ModelError(
                f"gains file {name!r}: key 'gains.{key}': missing ({kind} needs {', '.join(need)})"
            )
        v = g[key]
        if key in _SCALAR_GAINS or not isinstance(v, list):  # one value (for every joint)
            gains[key] = _number(name, f"gains.{key}", v)
        else:
            if len(v) != n:
                raise _bad(name, f"gains.{key}", f"{n} values (one per joint of arm.joint_names)", v)
            gains[key] = [_number(name, f"gains.{key}[{i}]", x) for i, x in enumerate(v)]
        vals = gains[key] if isinstance(gains[key], list) else [gains[key]]
        if any(x < 0 for x in vals):
            raise _bad(name, f"gains.{key}", "values >= 0", v)
    dt = _number(name, "dt", data.get("dt"), positive=True)
    hardware = data.get("hardware")
    if hardware is not None and not isinstance(hardware, (str, dict)):
        raise _bad(name, "hardware", "null (ideal), a preset name or an object", hardware)
    delay = data.get("delay_compensation", 0)
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        raise _bad(name, "delay_compensation", "an integer >= 0 (control periods)", delay)
    version = data.get("exo_version")
    if not isinstance(version, str):
        raise _bad(name, "exo_version", "a string", version)
    out = GainsFile(
        path=name,
        controller=kind,
        gains=gains,
        joint_names=list(joints),
        model_sha256=digest,
        arm_file=a.get("file"),
        arm_file_sha256=a.get("file_sha256"),
        dt=dt,
        hardware=hardware,
        delay_compensation=delay,
        score=_number(name, "score", data.get("score"), optional=True),
        margin=_number(name, "margin", data.get("margin"), optional=True),
        exo_version=version,
        data=data,
    )
    if arm is not None:
        check_gains_arm(out, arm)
    return out


def check_gains_arm(gains: GainsFile, arm: Any) -> None:
    """Refuse (:class:`exo.ModelError`) gains for other joints than ``arm``'s; warn
    (:class:`exo.TuningWarning`) when the joints are the same but the model differs."""
    names = list(arm.joint_names)
    if names != gains.joint_names:
        raise ModelError(
            f"gains file {gains.path!r}: key 'arm.joint_names': the gains are for the joints "
            f"{gains.joint_names}, the arm has {names}; tune gains for this arm (exo tune)"
        )
    if arm_sha256(arm) != gains.model_sha256:
        what = f" read from {gains.arm_file!r}" if gains.arm_file else ""
        warnings.warn(
            f"gains file {gains.path!r}: tuned for another model of the joints {names}{what} "
            "(key 'arm.model_sha256' differs: masses, lengths or limits changed); their margin and "
            "score do not hold for this arm: check them (exo.check_stability) or tune again",
            TuningWarning,
            stacklevel=3,
        )
