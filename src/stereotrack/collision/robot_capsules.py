"""Collision geometry of the KR 16-2: one capsule per link, fitted to the rtb-data collision meshes.

A capsule is the set of points within ``radius_m`` of the segment ``p0_m``-``p1_m``, given in the
link's own frame (the URDF's ``base_link``, ``link_1`` .. ``link_6``; metres). The values below
were fitted by :mod:`stereotrack.collision.capsule_fit` to the collision STL meshes that
``rtb-data`` ships for this robot (``rtbdata/xacro/kuka_description/kuka_kr16/meshes/kr16_2/
collision/*.stl``, the ROS-Industrial ``kuka_kr16_support`` meshes, whose link frames are the ones
of our URDF): each capsule contains every vertex of its link's mesh (hence, being convex, the
whole mesh); endpoints rounded to the millimetre, the radius rounded up to the millimetre plus
1 mm, and containment checked again after rounding (smallest margin 0.7 mm).

| link | p0 [m] | p1 [m] | r [m] | capsule [L] | mesh [L] |
|---|---|---|---|---|---|
| base_link | (-0.169, 0, 0.170) | (0.022, 0, 0.170) | 0.315 | 189 | 93 |
| link_1 | (-0.003, 0.002, -0.177) | (0.260, -0.021, -0.022) | 0.292 | 184 | 65 |
| link_2 | (-0.003, -0.167, 0) | (0.653, -0.180, -0.001) | 0.126 | 40 | 23 |
| link_3 | (-0.264, 0.042, -0.001) | (0.272, 0.042, -0.001) | 0.188 | 86 | 38 |
| link_4 | (-0.249, 0.006, 0) | (-0.003, 0.006, 0) | 0.086 | 8.1 | 5.0 |
| link_5 | (0.002, 0.008, 0) | (0.048, -0.008, 0) | 0.112 | 7.5 | 3.6 |
| link_6 | (0.149, 0, 0) | (0.149, 0, 0) | 0.041 | 0.3 | 0.1 |

The capsules are conservative: a distance between capsules is at most the distance between the
meshes (by up to the gap between a capsule and its mesh, a few centimetres at the bulky
base, A1 column and elbow housing).

Why capsules and not the meshes themselves: capsule-capsule, capsule-box and capsule-plane
distances are closed-form or a few GJK iterations in coal (the paper's cell, 146 pairs, in
about 30 us with the forward kinematics); their closest points and normals are smooth in q (a
mesh's are piecewise, which makes the repulsive term jump from triangle to triangle); and they
ship as a dozen numbers, so the control cycle needs neither the 147 MB ``rtb-data`` package
nor a mesh loader.

The follower carries a stereo camera on its flange; its size is not published, so
:data:`STEREO_CAMERA_CAPSULE` is an assumption: a body 0.26 m wide (baseline along the image's
x axis e1 = flange -z) and 0.10 m deep, in front of the flange face (x from 0.158 m to 0.258 m in
``link_6``). Pass another capsule, or none, to :class:`~stereotrack.collision.model.CollisionModel`.
"""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["KR16_2_CAPSULES", "STEREO_CAMERA_CAPSULE", "LinkCapsule"]


class LinkCapsule(NamedTuple):
    """A capsule fixed to a link: the segment p0-p1 in the link frame and its radius (m)."""

    link: str
    p0_m: tuple[float, float, float]
    p1_m: tuple[float, float, float]
    radius_m: float
    name: str = ""
    """A label (default: the link's name)."""

    @property
    def label(self) -> str:
        return self.name or self.link


KR16_2_CAPSULES: tuple[LinkCapsule, ...] = (
    LinkCapsule("base_link", (-0.169, 0.0, 0.170), (0.022, 0.0, 0.170), 0.315),
    LinkCapsule("link_1", (-0.003, 0.002, -0.177), (0.260, -0.021, -0.022), 0.292),
    LinkCapsule("link_2", (-0.003, -0.167, 0.0), (0.653, -0.180, -0.001), 0.126),
    LinkCapsule("link_3", (-0.264, 0.042, -0.001), (0.272, 0.042, -0.001), 0.188),
    LinkCapsule("link_4", (-0.249, 0.006, 0.0), (-0.003, 0.006, 0.0), 0.086),
    LinkCapsule("link_5", (0.002, 0.008, 0.0), (0.048, -0.008, 0.0), 0.112),
    LinkCapsule("link_6", (0.149, 0.0, 0.0), (0.149, 0.0, 0.0), 0.041),
)
"""The KR 16-2's links (see the module docstring for the fit)."""

STEREO_CAMERA_CAPSULE = LinkCapsule("link_6", (0.208, 0.0, -0.08), (0.208, 0.0, 0.08), 0.05,
                                    name="camera")
"""The follower's stereo camera (an assumed size, see the module docstring)."""
