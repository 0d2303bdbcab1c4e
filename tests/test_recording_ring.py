"""The recorder's buffer: a shared-memory ring that never blocks, drops and counts when full;
the drop counter through the whole recorder (a writer that does not keep up), and bad input."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from recording_loop import run_cell_in_process

from stereotrack.errors import InvalidInputError
from stereotrack.recording import (
    Recorder,
    RecorderOptions,
    SharedRing,
    read_recording,
    summarize_recording,
)


@settings(max_examples=40, deadline=None)
@given(capacity=st.integers(1, 9), ops=st.lists(st.integers(0, 6), min_size=1, max_size=30))
def test_the_ring_keeps_order_and_counts_what_it_drops(capacity, ops):
    """Pushing and draining at random: what comes out is what went in, in order, minus exactly
    the pushes made while the ring was full."""
    ring = SharedRing(capacity, 2)
    try:
        pushed, kept, out, dropped = 0, [], [], 0
        for k, n in enumerate(ops):
            if k % 2:  # drain
                rows = ring.drain()
                out += rows[:, 0].astype(int).tolist()
                assert rows.shape[1] == 2 and np.all(rows[:, 1] == -rows[:, 0])
                continue
            for _ in range(n):
                free = capacity - (len(kept) - len(out))
                ok = ring.push([pushed, -pushed])
                assert ok == (free > 0)
                if ok:
                    kept.append(pushed)
                else:
                    dropped += 1
                pushed += 1
        out += ring.drain()[:, 0].astype(int).tolist()
        assert out == kept
        assert ring.dropped == dropped and ring.pushed == len(kept)
    finally:
        ring.close()


def test_a_second_handle_sees_the_same_ring():
    ring = SharedRing(4, 3)
    other = SharedRing(spec=ring.spec)
    try:
        ring.push([1.0, 2.0, 3.0])
        np.testing.assert_array_equal(other.drain(), [[1.0, 2.0, 3.0]])
        assert ring.drain().shape == (0, 3)
        for _ in range(6):
            ring.push([0.0, 0.0, 0.0])
        assert other.dropped == 2
    finally:
        other.close()
        ring.close()


@pytest.mark.parametrize("kwargs", [{"capacity": 0}, {"width": 0}, {"dtype": "f4"}])
def test_bad_ring_shapes_are_refused(kwargs):
    with pytest.raises(InvalidInputError):
        SharedRing(**kwargs)


def test_bad_options_and_paths_are_refused(tmp_path):
    for kw in ({"tf_rate_hz": -1.0}, {"image_rate_hz": float("nan")}, {"capacity": 3},
               {"poll_s": 0.0}):
        with pytest.raises(InvalidInputError):
            RecorderOptions(**kw)
    with pytest.raises(InvalidInputError, match=r"\.mcap"):
        Recorder(tmp_path / "run.bag")
    with pytest.raises(InvalidInputError, match="existing folder"):
        Recorder(tmp_path / "missing" / "run.mcap")


def test_a_full_buffer_drops_and_counts_and_never_blocks(tmp_path):
    """A ring of 16 rows and a writer that drains only every 5 s: the run (300 cycles, far
    under 5 s) goes on at its pace, the rows past the first 16 of each robot are dropped and
    counted, and the file says so."""
    path = tmp_path / "full.mcap"
    with Recorder(path, options=RecorderOptions(capacity=16, poll_s=5.0)) as rec:
        _server, own = run_cell_in_process(rec, 300)
    n_f, n_l = len(own["follower"]), len(own["leader"])
    assert rec.report.dropped["follower"] == n_f - 16
    assert rec.report.dropped["leader"] == n_l - 16
    summary = summarize_recording(read_recording(path))
    assert summary.cycles == {"follower": 16, "leader": 16}
    assert summary.dropped_samples == n_f + n_l - 32
    assert summary.dropped_by_stream["follower"] == n_f - 16
