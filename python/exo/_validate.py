"""Small argument checks shared by the Python front end (messages name the argument)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import ValidationError


def positive(name: str, value: Any, *, unit: str = "") -> float:
    """A finite float > 0."""
    x = number(name, value, unit=unit)
    if not x > 0:
        raise ValidationError(f"{name}: expected a number > 0{(' ' + unit) if unit else ''}, got {value!r}")
    return x


def number(name: str, value: Any, *, unit: str = "") -> float:
    """A finite float (bools are refused)."""
    if isinstance(value, bool):
        raise ValidationError(f"{name}: expected a number{(' in ' + unit) if unit else ''}, got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError, OverflowError):  # OverflowError: an int beyond float range
        raise ValidationError(
            f"{name}: expected a number{(' in ' + unit) if unit else ''}, got {type(value).__name__} {value!r}"
        ) from None
    if not math.isfinite(x):
        raise ValidationError(f"{name}: expected a finite number, got {value!r}")
    return x


def float_array(name: str, value: Any, *, unit: str = "") -> Any:
    """``value`` as a float64 numpy array, for arrays the Python front end converts itself before
    the binding checks their shape and values; strings, bools, bool/complex/object arrays (and
    lists of such values) and values that do not convert (an int beyond float range) are refused."""
    wanted = f"an array of numbers{(' in ' + unit) if unit else ''}"
    if isinstance(value, (str, bytes, bool)):
        raise ValidationError(f"{name}: expected {wanted}, got {value!r:.80}")
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError, OverflowError):
        raise ValidationError(f"{name}: expected {wanted}, got {type(value).__name__}") from None
    kinds = {
        "b": "bool",
        "c": "complex",
        "O": "object",
        "U": "str",
        "S": "bytes",
        "M": "datetime",
        "m": "timedelta",
    }
    if arr.dtype.kind not in "iuf":
        what = kinds.get(arr.dtype.kind, str(arr.dtype))
        raise ValidationError(f"{name}: expected {wanted} (real values), got {what} values {value!r:.80}")
    return arr.astype(float, copy=False)


def finite_array(name: str, value: Any, *, ndim: int | None = None, unit: str = "") -> Any:
    """A finite float64 numpy array (optionally of ``ndim`` dimensions); strings and bools are refused."""
    arr = float_array(name, value, unit=unit)
    if ndim is not None and arr.ndim != ndim:
        raise ValidationError(f"{name}: expected {ndim} dimension(s), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValidationError(f"{name}: expected finite values, got {arr.tolist()!r}")
    return arr
