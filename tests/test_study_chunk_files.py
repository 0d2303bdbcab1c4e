"""A study's chunk files: atomic Parquet, the computed log, the canonical tables and hash."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyarrow", reason="the 'study' extra is not installed")

from stereotrack.study.chunk_files import (  # noqa: E402
    chunk_done,
    computed_keys,
    read_tables,
    results_sha256,
    write_chunk,
)


def _chunk(placements: list[int]):
    runs = {"placement": [p for p in placements for _ in range(2)],
            "path": [j for _ in placements for j in (1, 0)],
            "max_deg": [0.1 * p + j for p in placements for j in (1, 0)]}
    rows = {"placement": placements, "blocked": ["" if p else "table" for p in placements],
            "score": [0.5 + 0.1 * p for p in placements],
            "start_deg": [[float(p)] * 6 for p in placements]}
    return runs, rows


def test_chunks_read_back_in_canonical_order_whatever_order_they_finished(tmp_path):
    for key, placements in (("b", [3, 2]), ("a", [1, 0])):
        write_chunk(tmp_path, key, *_chunk(placements))
    assert chunk_done(tmp_path, "a") and not chunk_done(tmp_path, "c")
    assert computed_keys(tmp_path) == ["b", "a"]
    assert not list((tmp_path / "chunks").glob(".*"))  # no temporary file left
    runs, table = read_tables(tmp_path, ["b", "a"])
    assert table["placement"].tolist() == [0, 1, 2, 3]
    assert runs["path"].tolist() == [0, 1] * 4
    assert table["start_deg"].shape == (4, 6)
    again = read_tables(tmp_path, ["a", "b"])[1]
    assert results_sha256(table) == results_sha256(again)


def test_the_hash_sees_every_value():
    table = {"placement": np.arange(3), "score": np.array([0.1, 0.2, 0.3]),
             "blocked": np.array(["", "x", ""], dtype=object)}
    h = results_sha256(table)
    for name, value in (("score", np.array([0.1, 0.2, 0.30000000000000004])),
                        ("blocked", np.array(["", "y", ""], dtype=object))):
        assert results_sha256({**table, name: value}) != h


def test_a_chunk_without_runs_every_placement_blocked_joins_the_others(tmp_path):
    runs, rows = _chunk([1])
    write_chunk(tmp_path, "a", {k: np.asarray(v) for k, v in runs.items()}, rows)
    empty = {"placement": np.zeros(0, np.int64), "path": np.zeros(0, np.int64),
             "max_deg": np.zeros(0)}
    write_chunk(tmp_path, "b", empty, _chunk([0])[1])
    runs_table, table = read_tables(tmp_path, ["a", "b"])
    assert runs_table["placement"].tolist() == [1, 1] and table["placement"].tolist() == [0, 1]
