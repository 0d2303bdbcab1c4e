"""The camera's line of sight in a layout study: the compiled sight clearance against a sampled
reference (Pinocchio's placements, points along the segment), and a study's placements behind
a wall and in the clear."""

from __future__ import annotations

from importlib import resources

import coal
import numpy as np
import pinocchio as pin
import pytest

from stereotrack.cell.cell_file import default_cell_file
from stereotrack.collision import CollisionModel
from stereotrack.collision.cell_file import CellBox
from stereotrack.study.chunk import compute_chunk
from stereotrack.study.layout_study import prepare
from stereotrack.study.pedestal import with_pedestal
from stereotrack.study.placements import Placement, PlacementRegion
from stereotrack.study.settings import StudySettings
from stereotrack.study.sight_line import TARGET_MARGIN_M, SightLine

PARTITION = CellBox("partition", (0.1, 2.1, 2.6), (1.5, 1.5, 1.3), (0.0, 0.0, 20.0), "boxes")
"""A wall between a follower at (0, 2) and the leader's workspace (turned, to test a rotated
box), clear of the line of sight from the cell file's own placement at the origin."""


def _point_distance(x: np.ndarray, name: str, model: CollisionModel, i: int) -> np.ndarray:
    """(N,) signed distance of the points x (N, 3) to geometry i at the last placement; inside
    a box: minus the depth to its nearest face."""
    obj = model.geometry_model.geometryObjects[i]
    M = model.geometry_data.oMg[i]
    R, t = np.asarray(M.rotation), np.asarray(M.translation)
    shape = obj.geometry
    local = (x - t) @ R  # R^T (x - t), row-wise
    if isinstance(shape, coal.Capsule):
        z = np.clip(local[:, 2], -shape.halfLength, shape.halfLength)
        axis = np.column_stack([np.zeros_like(z), np.zeros_like(z), z])
        return np.linalg.norm(local - axis, axis=1) - shape.radius
    if isinstance(shape, coal.Halfspace):
        return local @ np.asarray(shape.n) - shape.d
    h = np.asarray(shape.halfSide)
    outside = np.linalg.norm(np.maximum(np.abs(local) - h, 0.0), axis=1)
    inside = np.min(h - np.abs(local), axis=1)
    return np.where(outside > 0.0, outside, -np.maximum(inside, 0.0))


def test_the_sight_clearance_is_the_sampled_segments_nearest_obstacle():
    cell = default_cell_file()
    follower = cell.follower_robot().placed(Placement(1, 0.0, 0.6, 0.0, 0.4).T_world_base())
    leader = cell.leader_robot()
    collision = with_pedestal(cell.collision, Placement(1, 0.0, 0.6, 0.0, 0.4))
    collision = collision._replace(boxes=(*collision.boxes, PARTITION))
    model = CollisionModel(follower, leader, collision)
    exact = SightLine(model, follower, cutoff_m=np.inf)
    study = SightLine(model, follower)  # cutoff 0: exact where blocked
    assert "cell/follower_pedestal" in exact.names and "cell/partition" in exact.names
    assert not any(n.startswith("follower/") for n in exact.names)
    rng = np.random.default_rng(7)
    q0 = np.radians(np.r_[cell.follower.start_deg, cell.leader.start_deg])
    Q = q0 + rng.normal(0.0, 0.4, (60, 12))
    Q[:, 6:] = q0[6:] + rng.normal(0.0, 0.15, (60, 6))  # the leader near its start
    Q[:, 0] = rng.uniform(-1.5, 1.0, 60)  # the follower turned toward and away from the wall
    Q = np.clip(Q, np.r_[follower.lower_rad, leader.lower_rad],
                np.r_[follower.upper_rad, leader.upper_rad])
    targets = np.array([leader.camera_pose(q[6:])[0] for q in Q])
    targets[::7] += rng.normal(0.0, 0.5, (targets[::7].shape[0], 3))  # points off the tool too
    got = exact.run(Q, targets)
    cut = study.run(Q, targets)
    s = np.linspace(0.0, 1.0, 4001)[:, None]
    boxes = [geo.name for geo, obj in zip(model.geometries, model.geometry_model.geometryObjects,
                                          strict=True) if isinstance(obj.geometry, coal.Box)]
    blocked_seen = clear_seen = 0
    for k, q in enumerate(Q):
        pin.forwardKinematics(model.model, model.data, q)
        pin.updateGeometryPlacements(model.model, model.data, model.geometry_model,
                                     model.geometry_data)
        x = follower.camera_pose(q[:6])[0]
        g = targets[k] - x
        end = targets[k] - TARGET_MARGIN_M * g / np.linalg.norm(g)
        points = x + s * (end - x)
        step = float(np.linalg.norm(end - x)) / (s.size - 1)
        per = {name: float(np.min(_point_distance(points, name, model, i)))
               for i, name in enumerate(geo.name for geo in model.geometries)
               if name in exact.names}
        nearest = min(per, key=per.get)
        d = got.clearance_m[k]
        if all(per[n] > 0.0 for n in boxes):  # a box entered has its own depth (the segment's)
            assert d <= per[nearest] + 1e-9 and per[nearest] - d <= step
            assert exact.names[got.obstacle[k]] == nearest or abs(per[nearest] - d) < step
        if abs(per[nearest]) > step:  # blocked or not: the same answer
            assert got.blocked[k] == (per[nearest] < 0.0) == cut.blocked[k]
            blocked_seen += int(got.blocked[k])
            clear_seen += int(not got.blocked[k])
        if cut.blocked[k]:
            assert cut.clearance_m[k] == d and cut.obstacle[k] == got.obstacle[k]
        else:
            assert cut.clearance_m[k] >= 0.0
    assert blocked_seen >= 5 and clear_seen >= 5  # both kinds of sample were checked


@pytest.fixture(scope="module")
def walled(tmp_path_factory):
    """A study of the paper's lab with the partition: the cell file's own placement (clear),
    one behind the partition, one without a pedestal height (for the pedestal's column)."""
    d = tmp_path_factory.mktemp("walled")
    collision = (resources.files("stereotrack.collision") / "cells" / "paper_lab.toml"
                 ).read_text()
    b = PARTITION
    collision += (f'\n[[boxes]]\nname = "{b.name}"\nsize_m = {list(b.size_m)}\n'
                  f'center_m = {list(b.center_m)}\nrpy_deg = {list(b.rpy_deg)}\n')
    (d / "collision.toml").write_text(collision)
    text = (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()
    (d / "cell.toml").write_text(text.replace('collision = "paper_lab"',
                                              'collision = "collision.toml"'))
    settings = StudySettings(PlacementRegion((0.0, 0.0), (0.0, 0.0)), placements=1, paths=2,
                             duration_s=2.0, workspace_points=4)
    context, placements, _ = prepare(d / "cell.toml", settings)
    chunk = compute_chunk(context, [placements[0], Placement(1, 0.0, 2.0, 0.0, 0.0)])
    return chunk.placements, chunk.runs


def test_a_wall_between_camera_and_workspace_blocks_the_view_and_the_score(walled):
    table, runs = walled
    clear, behind = 0, 1
    assert table["blocked"] == ["", ""]
    assert table["sight_blocked_share"][behind] > 0.95
    assert table["sight_blocked_share_max"][behind] > 0.95
    assert table["sight_blocker"][behind] == "cell/partition"
    assert table["in_view_share"][behind] < 0.05 and table["score"][behind] < 0.05
    assert table["max_deg"][behind] < 1.0  # it points well: only the wall keeps it from seeing
    assert table["sight_blocked_share"][clear] == 0.0 and table["sight_blocker"][clear] == ""
    assert table["score"][clear] > 0.5
    assert runs["sight_blocked_share"].tolist() == pytest.approx([0.0, 0.0, 1.0, 1.0], abs=0.05)
