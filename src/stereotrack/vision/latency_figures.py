"""Median and p99 of a set of durations, in milliseconds: the figures the vision path reports
(capture-to-estimate latency, the cost of measuring one stereo pair), with how many there
were. Non-finite samples are left out; none left gives None."""

from __future__ import annotations

import math
from collections.abc import Iterable

import numpy as np

__all__ = ["percentiles_ms"]


def percentiles_ms(samples_s: Iterable[float]) -> dict[str, float] | None:
    """{"median", "p99", "count"} of durations in seconds, the first two in ms."""
    a = np.asarray([s for s in samples_s if math.isfinite(s)], dtype=float)
    if not a.size:
        return None
    return {"median": float(np.median(a) * 1e3), "p99": float(np.percentile(a, 99) * 1e3),
            "count": int(a.size)}
