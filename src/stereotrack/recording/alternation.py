"""Recording every other block of cycles, to compare recorded and unrecorded cycles within one
run (``rsi demo --record PATH.mcap --record-alternate CYCLES``;
benchmarks/recording_latency_within.py).

Runs on this kind of machine differ from each other by far more than the 5 % a recording may
add to the server's reply latency (the host's load drifts; one 20 s run's p99 can be twice the
next one's). Adjacent seconds of one run share that state. So the recorder can record the
follower's cycles ``0 .. C-1``, skip ``C .. 2C-1``, record ``2C .. 3C-1``, and so on, counted in
the follower's answered datagrams: the follower's tap drives the :class:`AlternatingGate`, and
every tap (the leader's too) records only while it is open. Everything else of the run, and the
writer process, is the same in both kinds of block; in a skipped block the taps return at once
and the writer finds its rings empty.

:func:`split_samples` sorts a run's reply latencies (the server's samples, in the order of the
answers: ``rsi demo --reply-samples``) into the recorded and the skipped blocks. It leaves out
the first ``skip`` samples of each block, so that the writer's work on a recorded block's last
rows (with ``--record-alternate`` it drains every 10 ms, not 50) falls into neither kind.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError

__all__ = ["AlternatingGate", "BlockSamples", "split_samples"]


class AlternatingGate:
    """Open for the follower's answered datagrams ``1 .. C``, closed for ``C+1 .. 2C``, ...
    (``C`` = ``cycles``; module docstring). :attr:`open` is what the taps read."""

    def __init__(self, cycles: int) -> None:
        if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
            raise InvalidInputError("--record-alternate", "a whole number of cycles >= 1",
                                    repr(cycles))
        self.cycles = cycles
        self.open = True

    def follow(self, answered: int) -> bool:
        """After the follower's ``answered``-th answer: whether this cycle is recorded."""
        self.open = is_open = (max(answered - 1, 0) // self.cycles) % 2 == 0
        return is_open


class BlockSamples(NamedTuple):
    recorded: list[np.ndarray]
    """The samples of each recorded block (its first ``skip`` left out), in run order."""
    skipped: list[np.ndarray]
    """The same of each skipped block."""


def split_samples(samples: np.ndarray, cycles: int, skip: int = 0) -> BlockSamples:
    """The follower's reply latencies of a ``--record-alternate cycles`` run by block: sample
    ``i`` (the ``i+1``-th answer) is in block ``i // cycles``, recorded when that is even. Only
    whole blocks count; the first ``skip`` samples of each block are left out."""
    samples = np.asarray(samples, dtype=float)
    if samples.ndim != 1:
        raise InvalidInputError("samples", "a 1-D array of latencies", f"shape {samples.shape}")
    if isinstance(cycles, bool) or not isinstance(cycles, int) or cycles < 1:
        raise InvalidInputError("cycles", "a whole number >= 1", repr(cycles))
    if not (isinstance(skip, int) and 0 <= skip < cycles):
        raise InvalidInputError("skip", f"a whole number in [0, {cycles})", repr(skip))
    blocks = samples.size // cycles
    recorded, skipped = [], []
    for b in range(blocks):
        block = samples[b * cycles + skip:(b + 1) * cycles]
        (recorded if b % 2 == 0 else skipped).append(block)
    return BlockSamples(recorded, skipped)
