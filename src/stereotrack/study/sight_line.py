"""Is the camera's line of sight to the target blocked? Over a whole run, after the run.

World frame (the cell's, z up), metres. At each sample k of a run, with the joined joints
Q_k = [q_follower; q_leader] of the collision model (:mod:`stereotrack.collision.model`):

    x_k = the follower's camera frame origin (the frame the controller points)
    p_k = the target (the leader's tool point)
    e_k = p_k - TARGET_MARGIN_M (p_k - x_k) / |p_k - x_k|

the sight segment is x_k-e_k: the line of sight less its last ``TARGET_MARGIN_M`` (6 cm) at
the target end, where the leader's own tool sits (its link_6 capsule, a 41 mm sphere 9 mm
behind tool0, lies within 5 cm of the tool point; the wrist's link_5 capsule reaches it too).
Its sight clearance is the least signed distance from the segment to the obstacles:

* every capsule of the leader (at q_leader_k);
* every fixed object of the cell: the floor and the walls (half-spaces: a segment between two
  points on a wall's free side never crosses it; they count where the camera is behind one),
  the gantry and the other boxes, the leader's mount, and the placement's pedestal
  (:mod:`stereotrack.study.pedestal`).

Not the follower's own capsules: its camera sits inside its camera capsule, and its arm is
behind the camera. The sample's view is blocked when the sight clearance is negative (the
segment enters an obstacle; touching is not blocked); a target nearer the camera than the
margin leaves no segment: not blocked (clearance +inf, no obstacle).

The distances are the compiled collision geometry's (:mod:`stereotrack.fast.segment_distance`):
the segment is a capsule of radius 0 against a capsule, a half-space or a box, placed by the
same forward kinematics of the joined tree (:func:`stereotrack.fast.cell_distance.
tree_frames_into`), the leader's capsules first; a capsule or a box whose bounding sphere is no
nearer the segment than the nearest obstacle so far, or than a cutoff (the study's: 0, all it
needs is whether and by what the view is blocked), is skipped: exact below the cutoff. One
compiled call per run over its K + 1 samples (:func:`sight_batch`), after the run, outside the
control loop (about 0.9 us a sample, a quarter of the closed loop's 3.3 us cycle); tested
against a sampled reference.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from stereotrack.collision.model import CollisionModel
from stereotrack.errors import InvalidInputError
from stereotrack.fast.cell_distance import FRAME_WIDTH, capsule_world_ends_into, tree_frames_into
from stereotrack.fast.collision_layout import (
    CAPSULE,
    G_A,
    G_B,
    G_HALF,
    G_JOINT,
    G_KIND,
    G_OWNER,
    G_R,
    G_RADIUS,
    HALFSPACE,
    OWNERS,
    pack_collision,
)
from stereotrack.fast.compile_cache import warm
from stereotrack.fast.jit import inline_kernel, kernel
from stereotrack.fast.segment_distance import (
    capsule_box_into,
    capsule_capsule_into,
    capsule_halfspace_into,
)
from stereotrack.robot import Robot

__all__ = ["TARGET_MARGIN_M", "SightLine", "SightLineRun", "sight_batch"]

TARGET_MARGIN_M = 0.06
"""The end of the line of sight at the target not checked (m), module docstring."""


@inline_kernel
def _sphere_bound(seg, c0, c1, c2, radius_m, length_m):
    """A lower bound of the distance from the segment seg (6,) of length ``length_m`` to a
    shape inside the sphere (c, radius_m): the segment's distance to c less the radius."""
    w0 = c0 - seg[0]
    w1 = c1 - seg[1]
    w2 = c2 - seg[2]
    v0 = seg[3] - seg[0]
    v1 = seg[4] - seg[1]
    v2 = seg[5] - seg[2]
    s = 0.0
    if length_m > 0.0:
        s = min(max((w0 * v0 + w1 * v1 + w2 * v2) / (length_m * length_m), 0.0), 1.0)
    w0 -= s * v0
    w1 -= s * v1
    w2 -= s * v2
    return math.sqrt(w0 * w0 + w1 * w1 + w2 * w2) - radius_m


@inline_kernel
def _obstacle_ends_into(geoms, obstacles, frames, ends):
    """ends[g] = the world end points (6) and midpoint (3) of each obstacle capsule g (as
    :mod:`stereotrack.fast.cell_distance` places them; the follower's are not needed)."""
    for i in range(obstacles.shape[0]):
        g = obstacles[i]
        if geoms[g, G_KIND] != CAPSULE:
            continue
        capsule_world_ends_into(geoms, g, int(geoms[g, G_JOINT]), frames, ends)


@kernel
def sight_batch(joints, geoms, obstacles, Q, camera_joint, t_joint_camera_m, targets, margin_m,
                cutoff_m, frames, ends, seg, row, scratch, clearance, closest):
    """clearance[k]: the sight clearance at Q[k] (module docstring), closest[k] the obstacle
    (a geometry index, -1: none), exact where the clearance is below ``cutoff_m`` (inf: every
    sample); elsewhere clearance[k] >= cutoff_m (+inf, or a nearer obstacle's distance, not
    necessarily the nearest). ``t_joint_camera_m``: the camera's origin in the frame of joint
    ``camera_joint``; ``seg`` (6,), ``row`` (11,), ``scratch`` (8,): work space."""
    for k in range(Q.shape[0]):
        tree_frames_into(joints, Q[k], frames)
        _obstacle_ends_into(geoms, obstacles, frames, ends)
        f = frames[camera_joint]
        t0, t1, t2 = t_joint_camera_m[0], t_joint_camera_m[1], t_joint_camera_m[2]
        x0 = f[9] + f[0] * t0 + f[1] * t1 + f[2] * t2
        x1 = f[10] + f[3] * t0 + f[4] * t1 + f[5] * t2
        x2 = f[11] + f[6] * t0 + f[7] * t1 + f[8] * t2
        g0 = targets[k, 0] - x0
        g1 = targets[k, 1] - x1
        g2 = targets[k, 2] - x2
        length = math.sqrt(g0 * g0 + g1 * g1 + g2 * g2)
        clearance[k] = math.inf
        closest[k] = -1
        if not length > margin_m:
            continue
        keep = 1.0 - margin_m / length
        seg[0], seg[1], seg[2] = x0, x1, x2
        seg[3], seg[4], seg[5] = x0 + keep * g0, x1 + keep * g1, x2 + keep * g2
        p0 = seg[0:3]
        p1 = seg[3:6]
        for i in range(obstacles.shape[0]):
            g = obstacles[i]
            kind = int(geoms[g, G_KIND])
            cut = min(clearance[k], cutoff_m)
            if kind == CAPSULE:
                e = ends[g]
                if _sphere_bound(seg, e[6], e[7], e[8], geoms[g, G_HALF] + geoms[g, G_RADIUS],
                                 keep * length) >= cut:
                    continue  # its bounding sphere is no nearer than the cut
                d = capsule_capsule_into(p0, p1, 0.0, e[0:3], e[3:6], geoms[g, G_RADIUS], row)
            elif kind == HALFSPACE:
                d = capsule_halfspace_into(p0, p1, 0.0, geoms[g, G_A:G_A + 3], geoms[g, G_B],
                                           row)
            else:
                h0, h1, h2 = geoms[g, G_B], geoms[g, G_B + 1], geoms[g, G_B + 2]
                if _sphere_bound(seg, geoms[g, G_A], geoms[g, G_A + 1], geoms[g, G_A + 2],
                                 math.sqrt(h0 * h0 + h1 * h1 + h2 * h2), keep * length) >= cut:
                    continue
                d = capsule_box_into(p0, p1, 0.0, geoms[g, G_A:G_A + 3], geoms[g, G_R:G_R + 9],
                                     geoms[g, G_B:G_B + 3], row, scratch)
            if d < clearance[k]:
                clearance[k] = d
                closest[k] = g


class SightLineRun(NamedTuple):
    """A run's sight line, per sample (K + 1)."""

    clearance_m: np.ndarray
    """(K+1,) signed distance from the sight segment to the nearest obstacle (+inf: none),
    exact below the cutoff (:func:`sight_batch`)."""
    obstacle: np.ndarray
    """(K+1,) int64 that obstacle's index in :attr:`SightLine.names` (-1: none)."""

    @property
    def blocked(self) -> np.ndarray:
        """(K+1,) bool: the segment enters an obstacle."""
        return self.clearance_m < 0.0


class SightLine:
    """The sight line of a follower in a collision model (module docstring); owns its scratch
    (not thread-safe). ``follower``: the placed robot the model was built with."""

    def __init__(self, model: CollisionModel, follower: Robot,
                 margin_m: float = TARGET_MARGIN_M, cutoff_m: float = 0.0) -> None:
        if not (math.isfinite(margin_m) and margin_m >= 0.0):
            raise InvalidInputError("margin_m", "a finite distance >= 0", f"{margin_m}")
        self.model = model
        self.margin_m = float(margin_m)
        self.cutoff_m = float(cutoff_m)
        """Clearances below this are exact (:func:`sight_batch`); 0: blocked or not."""
        self.arrays = pack_collision(model, np.zeros((0, 2), dtype=np.int64))
        owners = self.arrays.geoms[:, G_OWNER]
        self.obstacles = np.flatnonzero((owners == OWNERS["leader"])
                                        | (owners == OWNERS["cell"])).astype(np.int64)
        self.names = [model.geometries[int(g)].name for g in self.obstacles]
        """Each obstacle's geometry name ("leader/link_3", "cell/rail_left", ...)."""
        frame = follower.model.frames[follower._frame_id]
        self._camera_joint = int(frame.parentJoint) - 1  # the follower's joints come first
        self._t_joint_camera_m = np.array(frame.placement.translation, dtype=float)
        J, G = self.arrays.joints.shape[0], self.arrays.geoms.shape[0]
        self._frames = np.zeros((J, FRAME_WIDTH))
        self._ends = np.zeros((G, 10))
        self._seg = np.zeros(6)
        self._row = np.zeros(11)
        self._scratch = np.zeros(8)

    def run(self, q_rad: np.ndarray, targets_world_m: np.ndarray) -> SightLineRun:
        """The sight line at each row of q (K, all joints of the model: follower first) to the
        targets (K, 3)."""
        a = self.arrays
        Q = np.ascontiguousarray(q_rad, dtype=np.float64)
        P = np.ascontiguousarray(targets_world_m, dtype=np.float64)
        if Q.ndim != 2 or Q.shape[1] != a.joints.shape[0]:
            raise InvalidInputError("q_rad", f"(K, {a.joints.shape[0]})", f"{Q.shape}")
        if P.shape != (Q.shape[0], 3):
            raise InvalidInputError("targets_world_m", f"({Q.shape[0]}, 3)", f"{P.shape}")
        clearance = np.empty(Q.shape[0])
        closest = np.empty(Q.shape[0], dtype=np.int64)
        args = (a.joints, a.geoms, self.obstacles)
        tail = (self._camera_joint, self._t_joint_camera_m)
        work = (self.margin_m, self.cutoff_m, self._frames, self._ends, self._seg, self._row,
                self._scratch)
        warm(sight_batch, (*args, Q[:0], *tail, P[:0], *work, clearance[:0], closest[:0]),
             "compiled sight line")
        sight_batch(*args, Q, *tail, P, *work, clearance, closest)
        index = np.full(Q.shape[0], -1, dtype=np.int64)
        found = closest >= 0
        index[found] = np.searchsorted(self.obstacles, closest[found])
        return SightLineRun(clearance, index)
