"""Figures as JSON a user's tools can read: a figure that does not exist (NaN, an infinity: no
datagram yet, a percentile of nothing) is ``null``, never the ``NaN`` that Python's ``json``
writes by default and that standard JSON parsers refuse."""

from __future__ import annotations

import json
import math
from typing import Any

__all__ = ["dumps", "finite"]


def finite(x: Any) -> Any:
    """``x`` with every non-finite float (nested in dicts, lists, tuples) replaced by None."""
    if isinstance(x, float):
        return x if math.isfinite(x) else None
    if isinstance(x, dict):
        return {k: finite(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [finite(v) for v in x]
    return x


def dumps(x: Any, indent: int | None = 2) -> str:
    """Standard JSON of ``x`` (module docstring)."""
    return json.dumps(finite(x), indent=indent, allow_nan=False)
