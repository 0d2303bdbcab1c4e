"""The emulated leader's trace on disk: rows appended as they come, read back only around the
moments asked for.

A controller process sends its trace rows (t [s, perf_counter], q_actual [rad] ..., q_command
[rad] ...: 1 + 2 n float64, one row every 20 ms) with each progress; an hour of them is about
19 MB, which the soak's process would otherwise hold to the end for the dead-man check. So each
leader session's rows go to a file of its own (raw little-endian float64, ``n_cols`` a row), and
the check reads back only the rows within each stop's window (:meth:`TraceFile.windows`), in
chunks of ``CHUNK_ROWS``: the soak's memory stays flat however long it runs.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["CHUNK_ROWS", "TraceFile"]

CHUNK_ROWS = 1 << 16
"""Rows read at a time (6.8 MB for a 6-axis robot)."""
_DTYPE = np.dtype("<f8")


class TraceFile:
    """Args: path: the file (created, or emptied); n_cols: its rows' width (1 + 2 n)."""

    def __init__(self, path: Path, n_cols: int) -> None:
        self.path = Path(path)
        self.n_cols = int(n_cols)
        self.rows = 0
        self.t_first_s: float | None = None
        self.t_last_s: float | None = None
        self.path.write_bytes(b"")

    def append(self, rows: np.ndarray) -> None:
        """Rows of ``n_cols`` values each, appended (the file opened for each batch: a soak's
        open files are not the trace's)."""
        a = np.ascontiguousarray(rows, dtype=_DTYPE).reshape(-1, self.n_cols)
        if not len(a):
            return
        with open(self.path, "ab") as f:
            a.tofile(f)
        self.rows += len(a)
        if self.t_first_s is None:
            self.t_first_s = float(a[0, 0])
        self.t_last_s = float(a[-1, 0])

    def windows(self, spans: list[tuple[float, float]]) -> list[np.ndarray]:
        """For each (t_lo, t_hi) [s, the rows' clock], the rows with t_lo <= t <= t_hi, in file
        order."""
        out: list[list[np.ndarray]] = [[] for _ in spans]
        if not spans or not self.rows:
            return [np.empty((0, self.n_cols)) for _ in spans]
        lo = np.array([s[0] for s in spans])
        hi = np.array([s[1] for s in spans])
        with open(self.path, "rb") as f:
            for start in range(0, self.rows, CHUNK_ROWS):
                n = min(CHUNK_ROWS, self.rows - start)
                chunk = np.fromfile(f, dtype=_DTYPE, count=n * self.n_cols)
                chunk = chunk.reshape(-1, self.n_cols)
                if not len(chunk):
                    break
                t = chunk[:, 0]
                for i in np.nonzero((lo <= t.max()) & (hi >= t.min()))[0]:
                    rows = chunk[(t >= lo[i]) & (t <= hi[i])]
                    if len(rows):
                        out[i].append(rows.copy())
        return [np.concatenate(w) if w else np.empty((0, self.n_cols)) for w in out]
