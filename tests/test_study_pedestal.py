"""The pedestal under a placement's follower: a box of the cell, checked against the follower's
links (not its base or link_1), and the leader's distance to it in the study's clearance."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from stereotrack.cell.cell_file import default_cell_file
from stereotrack.collision import CollisionModel
from stereotrack.study.chunk import compute_chunk
from stereotrack.study.layout_study import prepare
from stereotrack.study.pedestal import PEDESTAL_SIDE_M, pedestal_box, with_pedestal
from stereotrack.study.placements import FOOTPRINT_RADIUS_M, Placement, PlacementRegion
from stereotrack.study.settings import StudySettings


def test_the_pedestal_is_a_box_from_the_floor_to_the_base_inside_the_footprint():
    box = pedestal_box(Placement(3, 1.0, -2.0, 30.0, 0.45), floor_z_m=0.1)
    assert box.size_m == (PEDESTAL_SIDE_M, PEDESTAL_SIDE_M, 0.45)
    assert box.center_m == (1.0, -2.0, 0.1 + 0.225) and box.rpy_deg == (0.0, 0.0, 30.0)
    assert PEDESTAL_SIDE_M / np.sqrt(2.0) < FOOTPRINT_RADIUS_M
    assert pedestal_box(Placement(3, 1.0, -2.0, 30.0, 0.0)) is None
    cell = default_cell_file().collision
    assert with_pedestal(cell, Placement(3, 1.0, -2.0, 30.0, 0.0)) is cell


def test_the_followers_links_but_its_base_and_link_1_are_checked_against_it():
    cf = default_cell_file()
    placement = Placement(1, -0.6, 1.2, -35.0, 0.3)
    follower = cf.follower_robot().placed(placement.T_world_base())
    model = CollisionModel(follower, cf.leader_robot(), with_pedestal(cf.collision, placement))
    checked = {a for a, b in model.pair_names if b == "cell/follower_pedestal"}
    assert checked == {"follower/link_2", "follower/link_3", "follower/link_4",
                       "follower/link_5", "follower/link_6", "follower/camera"}


@pytest.fixture(scope="module")
def beside_the_path(tmp_path_factory):
    """The paper's lab with its workspace box moved 0.6 m along +y, and two followers on tall
    pedestals beside it, one 0.1 m nearer the leader's path than the other."""
    d = tmp_path_factory.mktemp("pedestal")
    text = (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()
    text = text.replace("workspace_min_m = [2.37, -0.8, 0.938]",
                        "workspace_min_m = [2.37, -0.2, 0.938]")
    text = text.replace("workspace_max_m = [3.37, 0.8, 1.938]",
                        "workspace_max_m = [3.37, 1.4, 1.938]")
    (d / "cell.toml").write_text(text)
    settings = StudySettings(PlacementRegion((0.0, 0.0), (0.0, 0.0)), placements=1, paths=1,
                             duration_s=3.0, workspace_points=4)
    context, _, _ = prepare(d / "cell.toml", settings)
    far, near = Placement(1, 3.0, 1.2, -90.0, 2.2), Placement(2, 3.0, 1.1, -90.0, 2.2)
    return compute_chunk(context, [far, near]).placements


def test_the_leaders_path_past_the_pedestal_sets_the_clearance(beside_the_path):
    table = beside_the_path
    far, near = 0, 1
    assert table["blocked"] == ["", ""]
    ped = np.asarray(table["pedestal_clearance_m"])
    # the leader's tool passes beside the pedestal (its follower 2.2 m up, farther): the
    # pedestal is the nearest object, and 0.1 m nearer the path, 0.1 m nearer the leader
    assert ped[near] < 0.25
    assert table["min_clearance_m"] == pytest.approx(ped.tolist(), abs=1e-12)
    assert ped[far] - ped[near] == pytest.approx(0.1, abs=1e-6)
