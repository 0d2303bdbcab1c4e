"""``--record-alternate``: the recorder records only every other block of follower cycles (both
robots), says so in the file, and the benchmark's split of the reply samples matches it."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from mcap.reader import make_reader
from recording_loop import run_cell_in_process

from stereotrack.errors import InvalidInputError
from stereotrack.recording import Recorder, RecorderOptions, read_recording, run_metadata
from stereotrack.recording.alternation import AlternatingGate, split_samples
from stereotrack.recording.summary import summarize_recording

CYCLES, BLOCK = 240, 50


@given(st.integers(1, 40), st.integers(1, 400))
def test_the_gate_is_open_in_even_blocks_of_answers(cycles, answered):
    gate = AlternatingGate(cycles)
    assert gate.follow(answered) == (((answered - 1) // cycles) % 2 == 0) == gate.open


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "250", None])
def test_a_bad_block_length_is_refused(bad):
    with pytest.raises(InvalidInputError):
        AlternatingGate(bad)
    if bad != 0:
        with pytest.raises(InvalidInputError):
            RecorderOptions(alternate_cycles=bad)


@given(st.integers(1, 30), st.integers(0, 200), st.data())
def test_the_split_puts_each_sample_in_its_block(cycles, n, data):
    skip = data.draw(st.integers(0, cycles - 1))
    samples = np.arange(n, dtype=float)  # a sample's value is its index
    blocks = split_samples(samples, cycles, skip)
    assert len(blocks.recorded) + len(blocks.skipped) == n // cycles
    for kind, parts in ((0, blocks.recorded), (1, blocks.skipped)):
        for part in parts:
            idx = part.astype(int)
            assert part.size == cycles - skip
            assert np.all(idx // cycles % 2 == kind) and np.all(idx % cycles >= skip)
            assert np.all(np.diff(idx) == 1)


def test_split_refuses_bad_input():
    with pytest.raises(InvalidInputError):
        split_samples(np.zeros((3, 2)), 10)
    with pytest.raises(InvalidInputError):
        split_samples(np.zeros(30), 10, skip=10)


@pytest.fixture(scope="module")
def alternate_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("alt") / "alt.mcap"
    with Recorder(path, metadata=run_metadata("test", {"cycles": CYCLES}),
                  options=RecorderOptions(tf_rate_hz=0.0, alternate_cycles=BLOCK)) as rec:
        server, own = run_cell_in_process(rec, CYCLES)
    return path, server, own, rec.report


def test_only_the_even_blocks_of_both_robots_are_recorded(alternate_run):
    path, server, own, report = alternate_run
    assert report.dropped == {"follower": 0, "leader": 0, "log": 0}
    with open(path, "rb") as f:
        by_topic: dict[str, list] = {}
        for _s, channel, message in make_reader(f).iter_messages():
            by_topic.setdefault(channel.topic, []).append(json.loads(message.data))
    # the follower's answers in order: its n-th answer is recorded when (n-1)//BLOCK is even
    answers = [(last, ns) for last, _used, ns in own["follower"] if ns is not None]
    expected = [last.ipoc for n, (last, _ns) in enumerate(answers, 1)
                if ((n - 1) // BLOCK) % 2 == 0]
    got = [m["ipoc"] for m in by_topic["/follower/cycle"]]
    assert got == expected and 0 < len(got) < len(answers)
    # the leader's rows fall into the same stretches of time as the follower's
    t_f = np.array([m["t_s"] for m in by_topic["/follower/cycle"]])
    t_l = np.array([m["t_s"] for m in by_topic["/leader/cycle"]])
    assert 0.3 * len(own["leader"]) < t_l.size < 0.7 * len(own["leader"])
    t_all = np.array([last.t_s for last, _ns in answers])
    skipped = np.array([((n - 1) // BLOCK) % 2 == 1 for n in range(1, len(answers) + 1)])
    inner = skipped & np.roll(skipped, 1) & np.roll(skipped, -1)  # well inside a skipped block
    for t in t_all[inner]:
        assert np.min(np.abs(t_l - t)) > 0.5 * server.session.period_s
        assert np.min(np.abs(t_f - t)) > 0.5 * server.session.period_s


def test_the_file_and_inspect_say_it_is_alternate(alternate_run):
    path = alternate_run[0]
    rec = read_recording(path)
    assert rec.metadata["recording"]["alternate_cycles"] == str(BLOCK)
    summary = summarize_recording(rec)
    assert summary.alternate_cycles == BLOCK
    assert "every other block of 50 follower cycles" in summary.format_text()


def test_a_normal_recording_is_not_alternate(tmp_path):
    path = tmp_path / "n.mcap"
    with Recorder(path, options=RecorderOptions(tf_rate_hz=0.0)) as rec:
        run_cell_in_process(rec, 30)
    assert summarize_recording(read_recording(path)).alternate_cycles == 0
