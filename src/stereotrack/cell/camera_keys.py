"""The follower camera's optics in the cell file: each eye's intrinsics and the stereo rig.

``[follower.camera.intrinsics]`` is the left eye (the only one of a mono camera): ``width_px``,
``height_px`` (the video's resolution: a camera source requests it and refuses another),
``fx_px``, ``fy_px``, ``cx_px``, ``cy_px``, ``distortion`` (OpenCV's k1 k2 p1 p2 k3) and
``roll_deg`` (the sensor's turn about the view axis). ``fps`` under ``[follower.camera]`` is
the video's frame rate.

``[follower.camera.stereo]`` makes the camera a stereo rig: ``baseline_m``, the distance of the
two eyes' optical centres along image x, the rig's frame (the camera frame the controller
points) midway between them (:mod:`stereotrack.video.rig`). The right eye has the left's
intrinsics unless ``[follower.camera.stereo.right]`` gives its own ``fx_px``, ``fy_px``,
``cx_px``, ``cy_px``, ``distortion``; both eyes share the resolution and the roll (one rigid,
rectified pair: parallel view axes). Without the table the camera is mono, as before.
"""

from __future__ import annotations

from dataclasses import dataclass

from stereotrack.calibration.marker import CameraIntrinsics
from stereotrack.cell.toml_checks import TomlReader

__all__ = ["MAX_BASELINE_M", "StereoSpec", "read_intrinsics", "read_stereo"]

MAX_BASELINE_M = 1.0
"""A baseline beyond this is refused (millimetres typed as metres)."""
_RIGHT_KEYS = {"fx_px", "fy_px", "cx_px", "cy_px", "distortion"}


@dataclass(frozen=True)
class StereoSpec:
    baseline_m: float
    """The eyes' optical centres this far apart along image x (left at -b/2, right at +b/2)."""
    right: CameraIntrinsics
    """The right eye's intrinsics (the left's unless the file gives its own)."""


def read_intrinsics(r: TomlReader, cam: dict, key: str = "follower.camera.intrinsics"
                    ) -> CameraIntrinsics:
    """``[follower.camera.intrinsics]`` (defaults: :class:`CameraIntrinsics`)."""
    t = r.table(cam, key, set(CameraIntrinsics.__dataclass_fields__), required=False)
    d = CameraIntrinsics()
    width = r.integer(t, f"{key}.width_px", d.width_px, 8, 8192)
    height = r.integer(t, f"{key}.height_px", d.height_px, 8, 8192)
    if t and ("width_px" in t or "height_px" in t) and not ({"fx_px", "cx_px"} <= t.keys()):
        r.problem(key, "expected fx_px, fy_px, cx_px, cy_px with another image size")
    return _optics(r, t, key, d, width, height,
                   r.number(t, f"{key}.roll_deg", d.roll_deg, -360.0, 360.0))


def read_stereo(r: TomlReader, cam: dict, left: CameraIntrinsics) -> StereoSpec | None:
    """``[follower.camera.stereo]`` (None: a mono camera)."""
    key = "follower.camera.stereo"
    if "stereo" not in cam:
        return None
    t = r.table(cam, key, {"baseline_m", "right"}, required=False)
    if not isinstance(cam["stereo"], dict):
        return None
    b = t.get("baseline_m")
    if b is None:
        r.problem(f"{key}.baseline_m", "expected the eyes' distance [m], got none")
    elif isinstance(b, int | float) and not isinstance(b, bool) and b > MAX_BASELINE_M:
        r.problem(f"{key}.baseline_m", f"expected a distance in (0, {MAX_BASELINE_M:g}] m "
                                       f"(metres, not millimetres?), got {b!r}")
        t = {k: v for k, v in t.items() if k != "baseline_m"}
    baseline = r.number(t, f"{key}.baseline_m", 0.12, 0.0, MAX_BASELINE_M, lo_open=True)
    rt = r.table(t, f"{key}.right", _RIGHT_KEYS, required=False)
    right = _optics(r, rt, f"{key}.right", left, left.width_px, left.height_px, left.roll_deg)
    return StereoSpec(baseline, right)


def _optics(r: TomlReader, t: dict, key: str, d: CameraIntrinsics, width: int, height: int,
            roll_deg: float) -> CameraIntrinsics:
    return CameraIntrinsics(
        width, height,
        r.number(t, f"{key}.fx_px", d.fx_px, 0.0, 1e5, lo_open=True),
        r.number(t, f"{key}.fy_px", d.fy_px, 0.0, 1e5, lo_open=True),
        r.number(t, f"{key}.cx_px", d.cx_px, -1.0, float(width)),
        r.number(t, f"{key}.cy_px", d.cy_px, -1.0, float(height)),
        r.vector(t, f"{key}.distortion", d.distortion, 5),  # type: ignore[arg-type]
        roll_deg)
