"""Timing samples: a preallocated ring of nanosecond samples and its percentiles.

Samples go into preallocated rings (no allocation on the hot path); percentiles cover the last
``capacity`` samples, in microseconds (``_us``). The rings are written through once when they
are made: a lazily mapped page faulted in on the hot path (one every 512 samples) can take
milliseconds where the kernel tries to compact memory for a huge page (numpy advises huge pages
for arrays this large), and did make answers late.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Percentiles", "SampleRing"]


class Percentiles(NamedTuple):
    count: int
    mean_us: float
    p50_us: float
    p90_us: float
    p99_us: float
    p999_us: float
    max_us: float


class SampleRing:
    """Fixed-capacity ring of int64 nanosecond samples."""

    def __init__(self, capacity: int = 1 << 20) -> None:
        self._a = np.empty(capacity, dtype=np.int64)
        self._a.fill(0)  # every page resident now, not faulted in from the hot path
        self.count = 0

    def add(self, ns: int) -> None:
        self._a[self.count % self._a.shape[0]] = ns
        self.count += 1

    def last(self) -> int:
        """The newest sample (0 before the first)."""
        return int(self._a[(self.count - 1) % self._a.shape[0]]) if self.count else 0

    def values_ns(self, since: int = 0) -> np.ndarray:
        """Samples added since the ``since``-th (as far as the ring still holds them)."""
        cap = self._a.shape[0]
        start = max(since, self.count - cap)
        if start >= self.count:
            return np.empty(0, dtype=np.int64)
        idx = np.arange(start, self.count) % cap
        return self._a[idx]

    def percentiles(self, since: int = 0, absolute: bool = False) -> Percentiles:
        v = self.values_ns(since).astype(float) / 1e3
        if absolute:
            v = np.abs(v)
        if v.size == 0:
            nan = float("nan")
            return Percentiles(0, nan, nan, nan, nan, nan, nan)
        p = np.percentile(v, [50, 90, 99, 99.9])
        return Percentiles(int(v.size), float(v.mean()), *(float(x) for x in p),
                           float(v.max()))
