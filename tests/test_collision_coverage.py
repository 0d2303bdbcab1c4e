"""Full collision coverage: the pair groups, the cached exclusions and their reasons."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.collision import PairExclusion, default_cell, load_cell
from stereotrack.collision.coverage import (
    MARGIN_M,
    coverage_model,
    find_pair_exclusions,
    group_clearances,
    write_pair_exclusions,
)
from stereotrack.collision.model import PAIR_GROUPS, CollisionModel
from stereotrack.errors import InvalidInputError, UnknownNameError
from stereotrack.fast.distances import FastCellDistances, pair_extremes
from stereotrack.sim import paper_cell


@pytest.fixture(scope="module")
def robots():
    return paper_cell()


def test_every_group_is_covered_and_adjacent_links_are_left_out(robots):
    cell = default_cell()
    model = coverage_model(robots.follower, robots.leader, cell)
    groups = set(model.pair_group_names)
    assert groups == set(PAIR_GROUPS)
    names = set(model.pair_names)
    for owner in ("follower", "leader"):
        assert (f"{owner}/link_2", f"{owner}/link_3") not in names  # adjacent: A3 between
        assert (f"{owner}/link_1", f"{owner}/link_3") in names
    assert ("follower/link_6", "follower/camera") not in names  # one link
    assert ("follower/link_5", "follower/camera") not in names  # adjacent
    for e in cell.pair_exclusions:
        assert (e.a, e.b) not in names and e.reason
    # the avoidance's model is the first two groups, unchanged
    default = CollisionModel(robots.follower, robots.leader, cell)
    assert default.pair_names == [p for p, g in zip(model.pair_names, model.pair_group_names,
                                                    strict=True)
                                  if g in ("follower-leader", "follower-cell")]
    with pytest.raises(UnknownNameError):
        CollisionModel(robots.follower, robots.leader, cell, pair_groups=("follower-moon",))


def test_cached_exclusions_hold_on_a_fresh_sample(robots):
    """The cell file's verdicts against 4000 new configurations (another seed)."""
    cell = default_cell()
    assert len(cell.pair_exclusions) >= 4
    model = CollisionModel(robots.follower, robots.leader, cell._replace(pair_exclusions=()),
                           pair_groups=("leader-cell", "follower-self", "leader-self"))
    rng = np.random.default_rng(123)
    lo = np.r_[robots.follower.lower_rad, robots.leader.lower_rad]
    hi = np.r_[robots.follower.upper_rad, robots.leader.upper_rad]
    low, high = pair_extremes(FastCellDistances(model), rng.uniform(lo, hi, size=(4000, 12)))
    index = {names: i for i, names in enumerate(model.pair_names)}
    for e in cell.pair_exclusions:
        i = index[(e.a, e.b)]
        if e.reason.startswith("kept apart"):
            assert low[i] > MARGIN_M, e
        else:
            assert high[i] < 0.0, e
    kept = set(model.pair_names) - {(e.a, e.b) for e in cell.pair_exclusions}
    self_kept = [i for n, i in index.items() if n in kept and n[1].split("/")[0] != "cell"]
    assert (low[self_kept] <= MARGIN_M + 0.05).all()  # the checked self pairs do come near


def test_search_and_cache_round_trip(robots, tmp_path):
    cell = default_cell()._replace(pair_exclusions=())
    found = find_pair_exclusions(robots.follower, robots.leader, cell, samples=3000, seed=1)
    assert found and all(isinstance(e, PairExclusion) for e in found)
    src = tmp_path / "cell.toml"
    src.write_text('name = "t"\n[floor]\nz_m = 0.0\n')
    write_pair_exclusions(src, found)
    write_pair_exclusions(src, found)  # replaces its own block
    back = load_cell(src)
    assert back.pair_exclusions == tuple(found)
    bad = tmp_path / "bad.toml"
    bad.write_text('[[pair_exclusions]]\na = "x"\nb = ""\nreason = "r"\n')
    with pytest.raises(InvalidInputError, match="pair_exclusions"):
        load_cell(bad)


def test_group_clearances_find_the_closest_pair_of_each_group(robots):
    cell = default_cell()
    model = coverage_model(robots.follower, robots.leader, cell)
    q = np.radians([[0.0, -90.0, 90.0, 0.0, 0.0, 0.0], [0.0, -45.0, 120.0, 0.0, 100.0, 0.0]])
    rows = group_clearances(model, q, None)
    assert [r.group for r in rows] == list(model.pair_groups)
    from stereotrack.collision import CellDistances

    ref = CellDistances(model)
    groups = np.array(model.pair_group_names)
    for r in rows:
        best = np.inf
        for qk in q:
            ref.update(model.joint_vector(qk, None))
            best = min(best, ref.distances_m()[groups == r.group].min())
        assert r.min_m == pytest.approx(best, abs=1e-9)
