"""The layout study on Dask: the same numbers on 1 and 2 workers, a study stopped after k chunks
and resumed computes each chunk once, and the inputs it refuses before any work."""

from __future__ import annotations

from importlib import resources

import pytest

pytest.importorskip("distributed", reason="the 'study' extra is not installed")

from stereotrack.errors import (  # noqa: E402
    InvalidInputError,
    PlacementRegionError,
    WorkspaceUnreachableError,
)
from stereotrack.study import PlacementRegion, StudySettings, run_study  # noqa: E402
from stereotrack.study.chunk_files import computed_keys  # noqa: E402

SMALL = StudySettings(PlacementRegion((-1.8, 0.8), (-1.5, 1.5)), placements=3, paths=2,
                      duration_s=1.5, workspace_points=8, chunk_placements=1)
"""4 placements (the cell's and 3 sampled) x 2 paths of 1.5 s: 4 chunks of one placement."""


class StoppedError(Exception):
    """Injected after the k-th chunk is written: the study ends there, as if killed."""


def test_one_and_two_workers_agree_and_a_stopped_study_resumes_without_recomputing(tmp_path):
    two = run_study(None, SMALL, tmp_path / "two", workers=2)
    s2 = two.summary
    assert (s2["placements"], s2["paths"], s2["workers"], s2["chunks"]) == (4, 2, 2, 4)
    assert s2["chunks_computed"] == 4 and s2["chunks_computed_twice"] == 0
    assert s2["cycles"] > 0 and s2["cycles_per_s"] > 0
    assert s2["dashboard"].startswith("http://127.0.0.1:")
    assert (tmp_path / "two" / "floor_map.png").stat().st_size > 10_000
    assert (tmp_path / "two" / "proposed_cell.toml").is_file()
    assert s2["best"]["rank"] == 1 and 1 <= s2["lab_rank"] <= 4

    one = tmp_path / "one"

    def stop_after_two(done: int) -> None:
        if done == 2:
            raise StoppedError

    with pytest.raises(StoppedError):
        run_study(None, SMALL, one, workers=1, after_chunk=stop_after_two)
    assert len(computed_keys(one)) == 2
    assert len(list((one / "chunks").glob("*.placements.parquet"))) == 2
    with pytest.raises(InvalidInputError, match="--resume"):
        run_study(None, SMALL, one, workers=1)  # not over a study without --resume
    resumed = run_study(None, SMALL, one, workers=1, resume=True).summary
    assert (resumed["chunks_computed"], resumed["chunks_reused"]) == (2, 2)
    keys = computed_keys(one)
    assert len(keys) == 4 and len(set(keys)) == 4  # each chunk computed once over both runs
    assert resumed["chunks_computed_twice"] == 0
    assert resumed["results_sha256"] == s2["results_sha256"]  # 1 worker (stopped) == 2 workers


def test_a_region_inside_the_table_is_refused(tmp_path):
    inside = StudySettings(PlacementRegion((2.0, 2.4), (-0.3, 0.3)), placements=5, paths=1,
                           duration_s=1.5)
    with pytest.raises(PlacementRegionError, match="table"):
        run_study(None, inside, tmp_path / "out", workers=1)
    assert not (tmp_path / "out" / "chunks").exists()


def test_a_workspace_out_of_the_leaders_reach_is_refused(tmp_path):
    text = (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()
    # its near end under the leader (the cell file's own check passes), its far end 2.4 m away
    text = text.replace("workspace_min_m = [2.37, -0.8, 0.938]",
                        "workspace_min_m = [0.6, -0.8, 0.9]")
    cell = tmp_path / "far.toml"
    cell.write_text(text)
    with pytest.raises(WorkspaceUnreachableError, match="leader"):
        run_study(cell, SMALL, tmp_path / "out", workers=1)
