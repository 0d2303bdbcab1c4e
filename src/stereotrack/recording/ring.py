"""A fixed-size ring of fixed-size records in shared memory: one producer (the real-time loop),
one consumer (the recorder's writer process), no lock, no allocation, never blocking.

Layout: a header of int64 ``[head, tail, dropped, stored]`` and ``capacity`` rows of ``width``
values (float64, or uint8 for byte records). The producer alone writes ``head`` and ``dropped``,
the consumer alone ``tail`` and ``stored`` (how many of the drained records it has put where
they stay: the recorder's writer, the rows in the file's complete chunks; what a test or a
soak waits on, never a file's size):

    reserve: if head - tail >= capacity: dropped += 1 (the sample is lost, counted), -1
             else: the byte offset of rows[head % capacity]
    commit:  head += 1 (after the row was written at that offset)
    push:    reserve, rows[head % capacity] = values, commit
    drain:   rows[tail % capacity .. head % capacity]; tail = head
    take_latest: rows[(head - 1) % capacity]; tail = head

The real-time taps (:mod:`stereotrack.recording.taps`) write their row straight into its slot
of the shared buffer with one ``struct.pack_into`` between :meth:`SharedRing.reserve` and
:meth:`SharedRing.commit` (no row object, no numpy conversion); the header is read and written
through a memoryview of int64 (a Python int, no numpy scalar).

A row is written before ``head`` moves past it and read before ``tail`` does, so neither side
sees a half-written row (x86-64 keeps stores in order; every access goes through the
interpreter's own barriers besides). ``head``, ``tail`` and ``dropped`` only grow.
"""

from __future__ import annotations

from collections.abc import Callable
from multiprocessing import shared_memory
from typing import Any

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["RingSpec", "SharedRing"]

_HEADER = 8
"""int64 header slots (head, tail, dropped, stored; the rest spare), 64 bytes."""
_HEAD, _TAIL, _DROPPED, _STORED = 0, 1, 2, 3


class RingSpec:
    """What the consumer needs to open a ring (picklable): its shared-memory name and shape."""

    def __init__(self, name: str, capacity: int, width: int, dtype: str) -> None:
        self.name, self.capacity, self.width, self.dtype = name, capacity, width, dtype


class SharedRing:
    """Args: capacity: rows; width: values per row; dtype: ``"f8"`` or ``"u1"``; spec: open an
    existing ring (the consumer's side) instead of making one."""

    def __init__(self, capacity: int = 1 << 16, width: int = 1, dtype: str = "f8", *,
                 spec: RingSpec | None = None) -> None:
        if spec is None:
            if not (isinstance(capacity, int) and capacity >= 1):
                raise InvalidInputError("ring capacity", "an integer >= 1", repr(capacity))
            if not (isinstance(width, int) and width >= 1):
                raise InvalidInputError("ring width", "an integer >= 1", repr(width))
            if dtype not in ("f8", "u1"):
                raise InvalidInputError("ring dtype", "'f8' or 'u1'", repr(dtype))
            size = _HEADER * 8 + capacity * width * np.dtype(dtype).itemsize
            self._shm = shared_memory.SharedMemory(create=True, size=size)
            self._owner = True
            spec = RingSpec(self._shm.name, capacity, width, dtype)
        else:
            self._shm = shared_memory.SharedMemory(name=spec.name)
            self._owner = False
            # the consumer is a spawned child: it shares its maker's resource tracker, where
            # the segment is registered once (a set); its maker unlinks it
        self.spec = spec
        self.capacity = spec.capacity
        self.width = spec.width
        buf: Any = self._shm.buf
        self.buffer: memoryview = buf
        """The shared buffer (the header, then the rows), for :meth:`reserve`'s offsets."""
        self._header = np.ndarray((_HEADER,), dtype=np.int64, buffer=buf)
        self._rows = np.ndarray((spec.capacity, spec.width), dtype=spec.dtype, buffer=buf,
                                offset=_HEADER * 8)
        if self._owner:
            self._header.fill(0)
            self._rows.fill(0)  # every page resident now, not faulted in from the hot path
        self._hdr = buf[:_HEADER * 8].cast("q")
        self._row_bytes = spec.width * np.dtype(spec.dtype).itemsize
        self._head = self._hdr[_HEAD]
        self._dropped = self._hdr[_DROPPED]
        self._behind_rows = self.capacity
        self._behind = False
        self._on_behind: Callable[[], None] | None = None

    # -- the producer ------------------------------------------------------------------------
    def reserve(self) -> int:
        """The byte offset in :attr:`buffer` of the next free row, to be written and then
        :meth:`commit`-ted; -1: the ring is full, the record is dropped and counted."""
        head = self._head
        fill = head - self._hdr[_TAIL]
        if fill >= self._behind_rows:
            if not self._behind:
                self._behind = True
                if self._on_behind is not None:
                    self._on_behind()
            if fill >= self.capacity:
                self._dropped += 1
                self._hdr[_DROPPED] = self._dropped
                return -1
        elif self._behind and fill <= self._behind_rows >> 3:
            self._behind = False
        return _HEADER * 8 + (head % self.capacity) * self._row_bytes

    def watch(self, behind_rows: int, on_behind: Callable[[], None]) -> None:
        """Call ``on_behind()`` (from :meth:`reserve`, so it must be quick and never raise)
        when the consumer is ``behind_rows`` records behind, once each time it falls behind
        (again after it caught up to an eighth of that or less)."""
        self._behind_rows = max(1, min(int(behind_rows), self.capacity))
        self._on_behind = on_behind

    def commit(self) -> None:
        """The reserved row is written: the consumer may take it."""
        self._head += 1
        self._hdr[_HEAD] = self._head

    def count_drop(self) -> None:
        """A reserved row that could not be written (counted as dropped, never committed)."""
        self._dropped += 1
        self._hdr[_DROPPED] = self._dropped

    def push(self, values: Any) -> bool:
        """Copy one record in (a sequence of ``width`` values); False: the ring was full, the
        record is dropped and counted. Never blocks."""
        offset = self.reserve()
        if offset < 0:
            return False
        self._rows[self._head % self.capacity] = values
        self.commit()
        return True

    @property
    def dropped(self) -> int:
        """Records dropped because the ring was full (readable from either side)."""
        return int(self._header[_DROPPED])

    @property
    def pushed(self) -> int:
        """Records accepted so far."""
        return int(self._header[_HEAD])

    @property
    def fill(self) -> int:
        """Records pushed and not yet drained."""
        return int(self._header[_HEAD]) - int(self._header[_TAIL])

    @property
    def stored(self) -> int:
        """Records the consumer says it has stored (:meth:`set_stored`; either side reads it)."""
        return int(self._header[_STORED])

    # -- the consumer ------------------------------------------------------------------------
    def set_stored(self, n: int) -> None:
        """The consumer has stored ``n`` of the records it drained (module docstring)."""
        self._header[_STORED] = n

    def drain(self, max_rows: int | None = None) -> np.ndarray:
        """A copy of the records pushed since the last drain (oldest first), which frees their
        rows for the producer."""
        tail = int(self._header[_TAIL])
        head = int(self._header[_HEAD])
        n = head - tail if max_rows is None else min(head - tail, max_rows)
        if n <= 0:
            return np.empty((0, self.width), dtype=self._rows.dtype)
        idx = (np.arange(tail, tail + n) % self.capacity)
        out = self._rows[idx].copy()
        self._header[_TAIL] = tail + n
        return out

    def take_latest(self) -> np.ndarray | None:
        """A copy of the newest record pushed since the last take (None: none), which frees
        every row before it too: a consumer that wants only the latest value (a target), at
        the cost of two header reads when nothing came."""
        hdr = self._hdr
        head = hdr[_HEAD]
        if head == hdr[_TAIL]:
            return None
        out = self._rows[(head - 1) % self.capacity].copy()
        hdr[_TAIL] = head
        return out

    def close(self) -> None:
        """Detach (and free, on the side that made it)."""
        self._hdr.release()
        del self._header, self._rows, self.buffer
        self._shm.close()
        if self._owner:
            self._shm.unlink()

