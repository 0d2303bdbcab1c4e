"""What ``stereotrack inspect`` says about a recording's video, from its messages alone.

``video``: per eye (``left``, ``right``, ``mono``) ``frames``, ``key_frames`` (those holding an
IDR picture), ``fps`` (frames less one over the span of their log times; null for fewer than
two), ``size_px`` (from the eye's calibration; null without one), ``mbit_s`` (the frames' H.264
over that span); ``dropped`` and ``rejected`` (the last ``/follower/camera/status``: frames the
encoder was too far behind for, frames refused as bad input); ``latency_ms`` (p50, p99, max of
the presented frames' glass-to-glass latency, ``/follower/camera/latency``; null without
reports) and ``presented`` (their count). Empty without video.
"""

from __future__ import annotations

import base64
from typing import Any

import numpy as np

from stereotrack.recording.reader import Recording
from stereotrack.recording.schemas import EYES

__all__ = ["summarize_video", "video_lines"]


def _key(data: bytes) -> bool:
    """An IDR slice (NAL type 5) among the Annex B units."""
    return any(p and p[0] & 0x1F == 5 for p in data.split(b"\x00\x00\x01")[1:])


def summarize_video(rec: Recording) -> dict[str, Any]:
    """The module docstring's figures (empty: no video topic)."""
    eyes = {}
    for eye in EYES:
        msgs = rec.messages.get(f"/follower/camera/{eye}/video")
        if not msgs:
            continue
        data = [base64.b64decode(m.get("data", "")) for _, m in msgs]
        span_s = (msgs[-1][0] - msgs[0][0]) * 1e-9
        cal = rec.messages.get(f"/follower/camera/{eye}/calibration", [])
        eyes[eye] = {
            "frames": len(msgs), "key_frames": sum(_key(d) for d in data),
            "fps": (len(msgs) - 1) / span_s if len(msgs) > 1 and span_s > 0 else None,
            "size_px": [cal[-1][1]["width"], cal[-1][1]["height"]] if cal else None,
            "mbit_s": 8e-6 * sum(map(len, data[1:])) / span_s if span_s > 0 else None}
    if not eyes:
        return {}
    status = rec.messages.get("/follower/camera/status", [])
    last = status[-1][1] if status else {}
    lat = np.array([m["latency_ms"] for _, m in rec.messages.get("/follower/camera/latency",
                                                                  [])], dtype=float)
    return {"eyes": eyes, "dropped": int(last.get("dropped", 0)),
            "rejected": int(last.get("rejected", 0)), "presented": int(lat.size),
            "latency_ms": ({"p50": float(np.percentile(lat, 50)),
                            "p99": float(np.percentile(lat, 99)), "max": float(lat.max())}
                           if lat.size else None)}


def video_lines(video: dict[str, Any]) -> list[str]:
    """:func:`summarize_video`'s figures as ``inspect``'s lines (none without video)."""
    if not video:
        return []
    lines = [f"video: {video['dropped']} frames dropped (the encoder behind), "
             f"{video['rejected']} rejected (bad input)"]
    for eye, v in video["eyes"].items():
        size = "size unknown" if v["size_px"] is None else "x".join(map(str, v["size_px"]))
        fps = "-" if v["fps"] is None else f"{v['fps']:.2f}"
        rate = "-" if v["mbit_s"] is None else f"{v['mbit_s']:.2f}"
        lines.append(f"  {eye:5s} {v['frames']} frames ({v['key_frames']} key), {fps} fps, "
                     f"{size}, {rate} Mbit/s H.264")
    lat = video["latency_ms"]
    if lat is not None:
        lines.append(f"  glass-to-glass latency [ms] ({video['presented']} frames): p50 "
                     f"{lat['p50']:.1f}  p99 {lat['p99']:.1f}  max {lat['max']:.1f}")
    return lines
