"""A layout study's files: one Parquet pair per finished chunk, the tables, their hash.

Layout of the output directory DIR:

    DIR/chunks/<key>.runs.parquet        a chunk's rows, one per (placement, path)
    DIR/chunks/<key>.placements.parquet  a chunk's rows, one per placement (written last:
                                         the chunk is done when this file exists)
    DIR/computed.log                     one line per chunk computed: its key (a resumed
                                         study appends; a key twice is a chunk computed twice)
    DIR/runs.parquet, DIR/placements.parquet   the whole study's tables, canonical order
                                         (placement, path), with the placements' rank

Each file is written to a temporary name and renamed (atomic on one filesystem): a study killed
mid-write leaves no half file under a chunk's name.

``results_sha256`` (:func:`results_sha256`) is the sha256 of the per-placement table in its
canonical order, column by column (name, then the values: float64 / int64 little-endian, text
as UTF-8 separated by NUL), leaving out nothing but the wall times (there are none in it).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

__all__ = ["chunk_done", "computed_keys", "read_tables", "results_sha256", "write_chunk",
           "write_table"]


def _chunk_paths(out_dir: Path, key: str) -> tuple[Path, Path]:
    d = out_dir / "chunks"
    return d / f"{key}.runs.parquet", d / f"{key}.placements.parquet"


def write_table(columns: dict, path: Path) -> None:
    """A table (columns of equal length) as Parquet at ``path``, atomically."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    pq.write_table(pa.table(columns), tmp)
    os.replace(tmp, path)


def write_chunk(out_dir: Path, key: str, runs: dict, placements: dict) -> None:
    """The chunk's two files (runs first, placements last) and its line in computed.log."""
    runs_path, placements_path = _chunk_paths(out_dir, key)
    write_table(runs, runs_path)
    write_table(placements, placements_path)
    with open(out_dir / "computed.log", "a", encoding="utf-8") as log:
        log.write(key + "\n")


def chunk_done(out_dir: Path, key: str) -> bool:
    return all(p.is_file() for p in _chunk_paths(out_dir, key))


def computed_keys(out_dir: Path) -> list[str]:
    """The keys in computed.log, in order (repeats kept)."""
    path = out_dir / "computed.log"
    if not path.is_file():
        return []
    return [line.strip() for line in path.read_text(encoding="utf-8").splitlines() if line.strip()]


def read_tables(out_dir: Path, keys: list[str]) -> tuple[dict[str, np.ndarray],
                                                         dict[str, np.ndarray]]:
    """(runs, placements): the chunks' tables joined, sorted by (placement, path) and
    placement, as column arrays."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    runs = pa.concat_tables([pq.read_table(_chunk_paths(out_dir, k)[0]) for k in keys])
    places = pa.concat_tables([pq.read_table(_chunk_paths(out_dir, k)[1]) for k in keys])
    runs = runs.sort_by([("placement", "ascending"), ("path", "ascending")])
    places = places.sort_by([("placement", "ascending")])
    return ({n: runs.column(n).to_numpy() for n in runs.column_names},
            {n: _column(places, n) for n in places.column_names})


def _column(table, name: str) -> np.ndarray:  # noqa: ANN001 (a pyarrow Table)
    col = table.column(name)
    if name == "start_deg":
        return np.array(col.to_pylist(), dtype=float).reshape(len(table), -1)
    return col.to_numpy(zero_copy_only=False)


def results_sha256(placements: dict[str, np.ndarray]) -> str:
    """The module docstring's hash of the per-placement table (already in canonical order)."""
    h = hashlib.sha256()
    for name in sorted(placements):
        values = placements[name]
        h.update(name.encode() + b"\0")
        if values.dtype.kind in "OUS":
            h.update(b"\0".join(str(v).encode() for v in values))
        elif values.dtype.kind in "iub":
            h.update(np.ascontiguousarray(values, dtype="<i8").tobytes())
        else:
            h.update(np.ascontiguousarray(values, dtype="<f8").tobytes())
    return h.hexdigest()
