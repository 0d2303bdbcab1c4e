"""The target point in each eye's picture (stereotrack.remote.target_overlay): on the view
axis it sits at the view centre of a mono eye and at +- half the disparity f b / d in a stereo
pair; behind the camera it has no mark; off the picture it is flagged."""

from __future__ import annotations

import numpy as np
import pytest
from rig_stand_in import stand_in_rig

from stereotrack.errors import InvalidInputError


@pytest.fixture(scope="module")
def follower():
    from stereotrack.cell import load_cell_file

    return load_cell_file(None).follower_robot()


def _ahead(follower, q, d_m, side_m=0.0):
    """A point d_m along the camera's view axis (and side_m along its e1)."""
    x, R = follower.camera_pose(q)
    return x + d_m * R[:, 2] + side_m * R[:, 0]


def test_on_the_view_axis_the_target_is_at_the_centre_of_a_mono_eye(follower):
    from stereotrack.remote.target_overlay import TargetOverlay

    q = np.radians([10.0, -80.0, 95.0, 5.0, 70.0, -20.0])
    (eye,) = TargetOverlay(follower, stand_in_rig(n_eyes=1)).overlays(q, _ahead(follower, q, 2.0))
    assert eye.target_px == pytest.approx(eye.centre_px, abs=0.01)
    assert eye.centre_px == (319.5, 239.5) and eye.inside
    assert eye.to_dict()["target_px"] == pytest.approx([319.5, 239.5], abs=0.01)


@pytest.mark.parametrize("d_m", [0.5, 2.0, 8.0])
def test_a_stereo_pair_sees_the_target_with_the_disparity_f_b_over_d(follower, d_m):
    from stereotrack.remote.target_overlay import TargetOverlay

    rig = stand_in_rig(baseline_m=0.12)
    q = np.radians([-25.0, -95.0, 100.0, 0.0, 60.0, 30.0])
    left, right = TargetOverlay(follower, rig).overlays(q, _ahead(follower, q, d_m))
    f = rig.eyes[0].fx_px
    disparity_px = left.target_px[0] - right.target_px[0]  # each pixel rounded to 0.01
    assert disparity_px == pytest.approx(f * 0.12 / d_m, abs=0.011)
    assert left.target_px[0] > left.centre_px[0]  # the left eye sees it to the right
    assert left.target_px[1] == pytest.approx(right.target_px[1]) == pytest.approx(239.5, abs=0.01)


def test_behind_the_camera_no_mark_off_the_picture_flagged(follower):
    from stereotrack.remote.target_overlay import TargetOverlay

    q = np.radians([0.0, -90.0, 90.0, 0.0, 90.0, 0.0])
    ov = TargetOverlay(follower, stand_in_rig())
    assert all(e.target_px is None and not e.inside
               for e in ov.overlays(q, _ahead(follower, q, -1.0)))
    far_off = ov.overlays(q, _ahead(follower, q, 1.0, side_m=5.0))
    assert all(e.target_px is not None and not e.inside for e in far_off)
    no_target = ov.overlays(q, None)
    assert all(e.target_px is None and e.centre_px == (319.5, 239.5) for e in no_target)


def test_a_rig_without_eyes_is_refused(follower):
    from stereotrack.remote.target_overlay import TargetOverlay

    with pytest.raises(InvalidInputError, match="one eye or two"):
        TargetOverlay(follower, stand_in_rig(n_eyes=1).__class__((), 0.0))
