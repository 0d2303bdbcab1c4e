"""Reading the soak's recording pieces back with the package's reader, in a process of its own.

:func:`read_piece` opens a piece with :func:`stereotrack.recording.reader.read_recording` (the
follower's cycles, each message decoded and kept until the count is taken). Read in the soak's
process, that stayed in its resident memory (freed, not given back to the system): measured,
29 MB more after reading a piece of 1.5 or 6 minutes, 65 MB more after one of 9 minutes, so
that an hour's soak grew with its longest piece. :func:`read_pieces` therefore reads in a
short-lived child process (spawned with the stop signals blocked, :func:`stereotrack.stopping.
start_worker`) that ends after the pieces: the soak's memory stays flat, the verdict is the
reader's own.
"""

from __future__ import annotations

import multiprocessing as mp
from typing import Any

__all__ = ["read_piece", "read_pieces"]

_READ_TIMEOUT_S = 600.0
"""At most this long for the pieces of one call."""


def read_piece(path: str) -> tuple[bool, str, int]:
    """(readable, why not, follower cycles in it) with the package's reader, in this process."""
    from stereotrack.recording.reader import read_recording
    from stereotrack.recording.schemas import cycle_topic

    topic = cycle_topic("follower")
    try:
        rec = read_recording(path, topics={topic})
    except Exception as exc:  # noqa: BLE001 (any reader failure is the verdict)
        return False, f"{type(exc).__name__}: {exc}", 0
    n = len(rec.messages.get(topic, []))
    return n > 0, "" if n > 0 else "no follower cycle in it", n


def _reader_main(paths: list[str], conn: Any) -> None:
    conn.send([read_piece(p) for p in paths])


def read_pieces(paths: list[str] | tuple[str, ...]) -> list[tuple[bool, str, int]]:
    """:func:`read_piece` of each, in one child process (module docstring)."""
    from stereotrack.stopping import end_worker, start_worker

    paths = [str(p) for p in paths]
    if not paths:
        return []
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_reader_main, args=(paths, child), name="soak-piece-reader",
                       daemon=True)
    start_worker(proc)
    child.close()
    why = f"the reader did not answer within {_READ_TIMEOUT_S:.0f} s"
    try:
        if parent.poll(_READ_TIMEOUT_S):
            return list(parent.recv())
    except (EOFError, OSError):
        why = ""
    finally:
        parent.close()
        end_worker(proc, 10.0)
    why = why or f"the reader's process ended (exit code {proc.exitcode})"
    return [(False, why, 0) for _ in paths]
