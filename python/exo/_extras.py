"""Optional dependencies (pip extras): imported lazily, and a missing one is named with the extra
that provides it."""

from __future__ import annotations

import importlib
from typing import Any

__all__ = ["require"]


def require(module: str, extra: str, what: str) -> Any:
    """Import ``module``, or raise :class:`ImportError` saying that ``what`` needs the pip extra
    ``extra`` (``pip install "exo-rehab[tune]"``)."""
    try:
        return importlib.import_module(module)
    except ImportError as e:
        raise ImportError(
            f"{what} needs the optional dependency {module!r} (missing: {e.name or module}); "
            f'install it with: pip install "exo-rehab[{extra}]"'
        ) from None
