"""The payloads' JSON Schemas (draft 2020-12), one per message kind; docs/remote.md lists them.

Every message carries ``schema`` (its kind and version), ``cell`` (the cell file's name), ``seq``
(increasing by one per message of that kind from that sender) and ``t_send_s`` (the sender's
monotonic clock when it was sent, s). Numbers are finite (no NaN, no Infinity: JSON has none;
the codec refuses the extensions). The image is binary: a 4-byte big-endian header length, the
header (JSON, :data:`IMAGE_HEADER`), then the JPEG bytes.
"""

from __future__ import annotations

from typing import Any

__all__ = ["IMAGE_HEADER", "SCHEMAS", "SETPOINT", "STATE", "STATUS", "VIDEO_ANSWER",
           "VIDEO_OFFER", "VIDEO_PRESENTED"]

_NUM: dict[str, Any] = {"type": "number"}
_OPT_NUM: dict[str, Any] = {"type": ["number", "null"]}
_COUNT: dict[str, Any] = {"type": "integer", "minimum": 0}


def _vec(n: int) -> dict[str, Any]:
    return {"type": "array", "items": _NUM, "minItems": n, "maxItems": n}


def _message(kind: str, properties: dict[str, Any], required: list[str]) -> dict[str, Any]:
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": f"stereotrack.remote.{kind}/1",
        "type": "object",
        "properties": {
            "schema": {"const": f"stereotrack.remote.{kind}/1"},
            "cell": {"type": "string", "pattern": "^[A-Za-z0-9_.-]{1,64}$"},
            "seq": {"type": "integer", "minimum": 1},
            "t_send_s": _NUM,
            **properties,
        },
        "required": ["schema", "cell", "seq", "t_send_s", *required],
    }


SETPOINT = _message("setpoint", {
    "v_world_m_s": {**_vec(3), "description": "the leader tool's velocity set-point, world, m/s"},
    "enabled": {"type": "boolean", "description": "the enabling (dead-man) button is held"},
    "link": {
        "type": "object",
        "description": "what the station sees of the cell's messages",
        "properties": {
            "status_transit_min_s": {**_OPT_NUM, "description": "min over a window of "
                                     "(station receive time - cell send time) of the status"},
            "image_fps": {"type": "number", "minimum": 0},
            "image_loss": {"type": "number", "minimum": 0, "maximum": 1},
            "image_age_ms": _OPT_NUM,
        },
        "required": ["status_transit_min_s", "image_fps", "image_loss", "image_age_ms"],
    },
}, ["v_world_m_s", "enabled", "link"])

_DROPPED = {"type": "object", "properties": {k: _COUNT for k in (
    "malformed", "foreign", "stale", "out_of_sequence")},
    "required": ["malformed", "foreign", "stale", "out_of_sequence"]}

STATUS = _message("status", {
    "mode": {"enum": ["following", "stopped"], "description": "the leader follows the operator "
             "or is held (braked to rest)"},
    "stop_reason": {"type": ["string", "null"], "description": "why the leader does not follow: "
                    "no input, released, stale, input lost"},
    "pointing_error_deg": _OPT_NUM,
    "clamps": _COUNT,
    "faults": {"type": "array", "items": {"type": "string"}},
    "applied_seq": {"type": ["integer", "null"], "description": "the newest set-point a leader "
                    "answer carried"},
    "t_applied_s": {**_OPT_NUM, "description": "when (cell clock)"},
    "stops": _COUNT,
    "link": {
        "type": "object",
        "properties": {
            "setpoint_transit_min_s": {**_OPT_NUM, "description": "min over a window of (cell "
                                       "receive time - station send time) of the set-points"},
            "clock_offset_s": {**_OPT_NUM, "description": "cell clock - station clock"},
            "one_way_delay_s": _OPT_NUM,
            "setpoint_age_ms": {**_OPT_NUM, "description": "the newest set-point's age over "
                                "the fastest transit"},
            "setpoint_loss": {"type": "number", "minimum": 0, "maximum": 1},
            "dropped": _DROPPED,
        },
        "required": ["setpoint_transit_min_s", "clock_offset_s", "one_way_delay_s",
                     "setpoint_age_ms", "setpoint_loss", "dropped"],
    },
    "image": {
        "type": "object",
        "properties": {"fps": {"type": "number", "minimum": 0}, "width_px": _COUNT,
                       "height_px": _COUNT, "quality": _COUNT},
        "required": ["fps", "width_px", "height_px", "quality"],
    },
    "video": {
        "type": ["object", "null"],
        "description": "the live video's sender (null: no video)",
        "properties": {
            "viewers": _COUNT, "fps": {"type": "number", "minimum": 0},
            "bitrate_bps": {"type": "number", "minimum": 0},
            "target_bitrate_bps": {"type": "number", "minimum": 0},
            "size_px": {"type": "array", "items": _COUNT, "minItems": 2, "maxItems": 2,
                        "description": "one eye's (width, height) as sent"},
            "eyes": {"type": "integer", "minimum": 1, "maximum": 2},
            "latency_ms": {"type": ["object", "null"], "description": "glass to glass, "
                           "the viewers' presented frames over 5 s",
                           "properties": {"p50": _NUM, "p99": _NUM},
                           "required": ["p50", "p99"]},
            "camera_age_s": {**_OPT_NUM, "description": "since the camera's last frame"},
            "frames_encoded": _COUNT, "key_frames": _COUNT,
            "encode_cpu_ms": {"type": "number", "minimum": 0},
        },
        "required": ["viewers", "fps", "bitrate_bps", "size_px", "eyes", "latency_ms",
                     "camera_age_s"],
    },
}, ["mode", "stop_reason", "pointing_error_deg", "clamps", "faults", "applied_seq",
    "t_applied_s", "stops", "link", "image"])

STATE = _message("state", {
    "q_follower_rad": {"type": "array", "items": _NUM, "minItems": 1, "maxItems": 16},
    "q_leader_rad": {"type": "array", "items": _NUM, "minItems": 1, "maxItems": 16},
    "p_target_world_m": {**_vec(3), "type": ["array", "null"]},
}, ["q_follower_rad", "q_leader_rad", "p_target_world_m"])

IMAGE_HEADER = _message("image", {
    "t_capture_s": {**_NUM, "description": "when the joints drawn were measured (cell clock)"},
    "width_px": {"type": "integer", "minimum": 8, "maximum": 8192},
    "height_px": {"type": "integer", "minimum": 8, "maximum": 8192},
    "encoding": {"const": "jpeg"},
}, ["t_capture_s", "width_px", "height_px", "encoding"])

_VID = {"type": "string", "pattern": "^[A-Za-z0-9_-]{1,64}$",
        "description": "the viewer's id (the station's, per viewer)"}
_SDP = {"type": "string", "maxLength": 65536}

VIDEO_OFFER = _message("video_offer", {
    "vid": _VID, "attempt": {"type": "integer", "minimum": 1},
    "sdp": {**_SDP, "minLength": 1}, "type": {"const": "offer"},
}, ["vid", "attempt", "sdp", "type"])

VIDEO_ANSWER = _message("video_answer", {
    "vid": _VID, "attempt": {"type": "integer", "minimum": 1},
    "sdp": {"type": ["string", "null"], "maxLength": 65536},
    "type": {"enum": ["answer", None]},
    "error": {"type": ["string", "null"], "description": "why the offer was refused"},
}, ["vid", "attempt", "sdp", "type", "error"])

VIDEO_PRESENTED = _message("video_presented", {
    "vid": _VID,
    "frames": {"type": "array", "maxItems": 512, "description": "(RTP timestamp, when "
               "presented on the cell's clock, s) of each frame the viewer presented",
               "items": {"type": "array", "minItems": 2, "maxItems": 2,
                         "prefixItems": [{"type": "integer", "minimum": 0,
                                          "maximum": 4294967295}, _NUM]}},
}, ["vid", "frames"])

SCHEMAS: dict[str, dict[str, Any]] = {"setpoint": SETPOINT, "status": STATUS, "state": STATE,
                                      "image": IMAGE_HEADER, "video_offer": VIDEO_OFFER,
                                      "video_answer": VIDEO_ANSWER,
                                      "video_presented": VIDEO_PRESENTED}
"""Each kind's schema, by kind."""
