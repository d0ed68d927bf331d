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

A leaf module: it imports nothing of exo but the binding and :mod:`exo.errors`.
"""

from __future__ import annotations

import json
from functools import cache
from importlib import resources
from typing import Any

from . import _core
from .errors import ValidationError

__all__ = ["PRESET_FILE", "gain_set", "gain_set_names", "preset_data"]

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


def gain_set(controller: str = "rbfnn_dob", name: str = "tuned") -> dict[str, Any]:
    """The gain set ``name`` of ``controller`` as keyword arguments of its constructor (a fresh
    dict; per-joint gains are lists). A name it does not have raises :class:`exo.ValidationError`
    listing the names it has."""
    sets = _sets(controller)
    if not isinstance(name, str) or name not in sets:
        have = ", ".join(repr(n) for n in sets) or "none"
        raise ValidationError(f"gains: expected a gain set name of {controller} ({have}), got {name!r}")
    return json.loads(json.dumps(sets[name]))
