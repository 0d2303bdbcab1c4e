"""The recording's topics and their schemas (JSON encoding, JSON Schema), as docs/recording.md
lists them.

Foxglove's well-known schemas where one exists (``foxglove.FrameTransforms``, ``foxglove.Log``,
``foxglove.CompressedImage``: the field layout Foxglove publishes for JSON encoding, so that its
3D, Image and Log panels read them), JSON Schemas of our own otherwise (``stereotrack.*``).
Units are in the field names (``_rad``, ``_m``, ``_us``, ``_deg``); a value that does not exist
(a monitored leader's command, a pointing error before the first step) is ``null`` (JSON has no
NaN).

Topics (``R`` is the robot's role, ``follower`` or ``leader``):

* ``/R/cycle`` (stereotrack.RobotCycle): one per RSI cycle, or simulator step;
* ``/R/rsi`` (stereotrack.RsiTiming): the cycle's timing (RSI runs only);
* ``/target`` (stereotrack.Target): the follower's target, measured and estimated;
* ``/tf`` (foxglove.FrameTransforms): every link of both robots in the ``world`` frame;
* ``/follower/camera/image`` (foxglove.CompressedImage): the follower camera's picture (PNG);
* ``/follower/camera/<eye>/video`` (foxglove.CompressedVideo): each eye's H.264 (``left``,
  ``right``; a mono camera: ``mono``), ``/follower/camera/<eye>/calibration``
  (foxglove.CameraCalibration), ``/follower/camera/tf`` (foxglove.FrameTransforms: the camera
  at each frame, the eyes on it), ``/follower/camera/latency`` (stereotrack.VideoLatency: the
  glass-to-glass latency of each presented frame), ``/follower/camera/status``
  (stereotrack.VideoStatus): :mod:`stereotrack.recording.video_writer`;
* ``/log`` (foxglove.Log): the run's log messages;
* ``/recorder/status`` (stereotrack.RecorderStatus): samples the recorder dropped so far.
"""

from __future__ import annotations

import json
from typing import Any

__all__ = ["EYES", "SCHEMAS", "TOPIC_SCHEMAS", "cycle_topic", "rsi_topic", "schema_bytes"]

_TIME = {"type": "object", "title": "time",
         "properties": {"sec": {"type": "integer", "minimum": 0},
                        "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}
_NUMBER = {"type": ["number", "null"]}
_VECTOR = {"type": "array", "items": _NUMBER}
_XYZ = {"type": "object", "properties": {k: {"type": "number"} for k in "xyz"},
        "required": list("xyz")}
_XYZW = {"type": "object", "properties": {k: {"type": "number"} for k in "xyzw"},
         "required": list("xyzw")}

FRAME_TRANSFORMS: dict[str, Any] = {
    "title": "foxglove.FrameTransforms", "type": "object",
    "properties": {"transforms": {"type": "array", "items": {
        "title": "foxglove.FrameTransform", "type": "object",
        "properties": {"timestamp": _TIME, "parent_frame_id": {"type": "string"},
                       "child_frame_id": {"type": "string"},
                       "translation": {"title": "foxglove.Vector3", **_XYZ},
                       "rotation": {"title": "foxglove.Quaternion", **_XYZW}},
        "required": ["timestamp", "parent_frame_id", "child_frame_id", "translation",
                     "rotation"]}}},
    "required": ["transforms"]}

LOG: dict[str, Any] = {
    "title": "foxglove.Log", "type": "object",
    "properties": {"timestamp": _TIME,
                   "level": {"title": "foxglove.LogLevel", "description":
                             "0 unknown, 1 debug, 2 info, 3 warning, 4 error, 5 fatal",
                             "type": "integer", "minimum": 0, "maximum": 5},
                   "message": {"type": "string"}, "name": {"type": "string"},
                   "file": {"type": "string"}, "line": {"type": "integer", "minimum": 0}},
    "required": ["timestamp", "level", "message", "name", "file", "line"]}

COMPRESSED_IMAGE: dict[str, Any] = {
    "title": "foxglove.CompressedImage", "type": "object",
    "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                   "data": {"type": "string", "contentEncoding": "base64"},
                   "format": {"type": "string"}}}

COMPRESSED_VIDEO: dict[str, Any] = {
    "title": "foxglove.CompressedVideo", "type": "object",
    "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                   "data": {"type": "string", "contentEncoding": "base64",
                            "description": "one frame: H.264 Annex B, SPS/PPS before a key "
                            "frame, no B-frames"},
                   "format": {"type": "string", "description": "h264"}}}

CAMERA_CALIBRATION: dict[str, Any] = {
    "title": "foxglove.CameraCalibration", "type": "object",
    "properties": {"timestamp": _TIME, "frame_id": {"type": "string"},
                   "width": {"type": "integer", "minimum": 0},
                   "height": {"type": "integer", "minimum": 0},
                   "distortion_model": {"type": "string"},
                   "D": {"type": "array", "items": {"type": "number"}},
                   **{m: {"type": "array", "items": {"type": "number"}, "minItems": n,
                          "maxItems": n} for m, n in (("K", 9), ("R", 9), ("P", 12))}}}

VIDEO_LATENCY: dict[str, Any] = {
    "title": "stereotrack.VideoLatency", "type": "object",
    "description": "One frame presented to the operator (the station page's report): when it "
    "was captured and when it was on screen, both on the cell's run clock.",
    "properties": {"seq": {"type": "integer", "minimum": 0},
                   "t_capture_s": {"type": "number"}, "t_presented_s": {"type": "number"},
                   "latency_ms": {"type": "number", "description": "glass to glass"}},
    "required": ["seq", "t_capture_s", "t_presented_s", "latency_ms"]}

VIDEO_STATUS: dict[str, Any] = {
    "title": "stereotrack.VideoStatus", "type": "object",
    "description": "The video recording so far: frames recorded, key frames, frames dropped "
    "(the encoder behind), frames rejected (bad input), presented-frame reports.",
    "properties": {"t_s": {"type": "number"},
                   **{k: {"type": "integer", "minimum": 0} for k in (
                       "frames", "key_frames", "dropped", "rejected", "presented")},
                   "encode_ms_per_frame": _NUMBER, "bitrate_bps": _NUMBER},
    "required": ["frames", "dropped"]}

ROBOT_CYCLE: dict[str, Any] = {
    "title": "stereotrack.RobotCycle", "type": "object",
    "description": "One cycle of one robot: joints measured (the robot's AIPos, or the "
    "simulator's state) and commanded (the answer's command; null for a monitored leader), "
    "the safety layer's clamps, the target watchdog, the pointing error.",
    "properties": {
        "t_s": {"type": "number", "description": "arrival of the robot's datagram, run clock [s]"},
        "ipoc": {"type": "integer", "description": "the robot's IPOC (simulator: step index)"},
        "q_measured_rad": _VECTOR, "q_command_rad": _VECTOR,
        "q_dot_rad_s": _VECTOR,
        "clamps": {"type": "array", "items": {"type": "string"},
                   "description": "what the safety layer changed: step, accel, range, window, "
                   "non_finite, hold"},
        "watchdog": {"type": "string", "description": "waiting, stale, resuming, fresh"},
        "status": {"type": "string", "description": "the controller's status (simulator)"},
        "pointing_error_deg": {**_NUMBER, "description": "the kinematic pointing error: the view "
                               "axis against the target's direction (surface run: the tool "
                               "axis against the surface normal)"},
        "image_pointing_error_deg": {**_NUMBER, "description": "the pointing error the "
                                     "follower's picture shows: the view axis against the "
                                     "measured marker's direction in the camera frame (an "
                                     "image target, at the cycle that took the image; null "
                                     "elsewhere)"},
        "clearance_m": {**_NUMBER, "description": "smallest follower-to-leader-or-cell "
                        "distance (simulator; null between samples)"},
        "status_code": {"type": "integer"},
        "task_error": {**_VECTOR, "description": "the task error the controller saw"},
        "standoff_error_m": {**_NUMBER, "description": "surface run: the tool's distance to the "
                             "surface less the stand-off"},
        "foot_speed_m_s": {**_NUMBER, "description": "surface run: the speed of the tool axis' "
                           "foot on the surface"},
        "on_path": {"type": "boolean", "description": "surface run: the reference is on the "
                    "path (not the approach, not past its end)"},
        "over_patch": {"type": "boolean", "description": "surface run: over the patch"},
        "spray_on": {"type": "boolean", "description": "surface run: the spray is on"}},
    "required": ["t_s", "ipoc", "q_measured_rad"]}

RSI_TIMING: dict[str, Any] = {
    "title": "stereotrack.RsiTiming", "type": "object",
    "description": "The server's timing of one RSI cycle (stereotrack.rsi.pc.stats).",
    "properties": {
        "t_s": {"type": "number"}, "ipoc": {"type": "integer"},
        "reply_latency_us": {**_NUMBER, "description": "datagram received (kernel time) to "
                             "the answer handed to the OS; null: not answered"},
        "handler_us": {**_NUMBER, "description": "recvfrom returned to the answer ready"},
        "robot_delay": {"type": ["integer", "null"],
                        "description": "the robot's Delay (its count of late answers)"},
        "lost_total": {"type": "integer", "description": "robot packets lost so far"},
        "late": {"type": "boolean", "description": "reply latency above the late threshold"}},
    "required": ["t_s", "ipoc"]}

TARGET: dict[str, Any] = {
    "title": "stereotrack.Target", "type": "object",
    "description": "The follower's target in the world (follower base) frame: measured (the "
    "leader's tool point from its measured axes, or the simulator's measurement) and "
    "estimated (what the controller used: position and velocity, the feedforward P).",
    "properties": {"t_s": {"type": "number"}, "p_measured_world_m": _VECTOR,
                   "p_estimated_world_m": _VECTOR, "p_dot_estimated_world_m_s": _VECTOR,
                   "p_true_world_m": _VECTOR},
    "required": ["t_s"]}

RECORDER_STATUS: dict[str, Any] = {
    "title": "stereotrack.RecorderStatus", "type": "object",
    "description": "Samples the recorder dropped (its buffer full) so far, per stream.",
    "properties": {"t_s": {"type": "number"},
                   "dropped": {"type": "object", "additionalProperties": {"type": "integer"}},
                   "dropped_total": {"type": "integer"}},
    "required": ["dropped_total"]}

SCHEMAS: dict[str, dict[str, Any]] = {s["title"]: s for s in (
    FRAME_TRANSFORMS, LOG, COMPRESSED_IMAGE, COMPRESSED_VIDEO, CAMERA_CALIBRATION,
    VIDEO_LATENCY, VIDEO_STATUS, ROBOT_CYCLE, RSI_TIMING, TARGET, RECORDER_STATUS)}
"""Every schema by name."""


EYES = ("left", "right", "mono")
"""The eyes' names: a stereo rig's two, a mono camera's one."""


def cycle_topic(role: str) -> str:
    return f"/{role}/cycle"


def rsi_topic(role: str) -> str:
    return f"/{role}/rsi"


TOPIC_SCHEMAS: dict[str, str] = {
    "/tf": "foxglove.FrameTransforms", "/log": "foxglove.Log",
    "/follower/camera/image": "foxglove.CompressedImage", "/target": "stereotrack.Target",
    "/recorder/status": "stereotrack.RecorderStatus",
    **{cycle_topic(r): "stereotrack.RobotCycle" for r in ("follower", "leader")},
    **{rsi_topic(r): "stereotrack.RsiTiming" for r in ("follower", "leader")},
    **{f"/follower/camera/{e}/video": "foxglove.CompressedVideo" for e in EYES},
    **{f"/follower/camera/{e}/calibration": "foxglove.CameraCalibration" for e in EYES},
    "/follower/camera/tf": "foxglove.FrameTransforms",
    "/follower/camera/latency": "stereotrack.VideoLatency",
    "/follower/camera/status": "stereotrack.VideoStatus",
}
"""Topic -> schema name."""


def schema_bytes(name: str) -> bytes:
    """The JSON Schema of ``name`` as the MCAP schema record's data."""
    return json.dumps(SCHEMAS[name], separators=(",", ":")).encode()
