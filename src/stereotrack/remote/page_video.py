"""The station page's video endpoints (served by :mod:`stereotrack.remote.page`, behind its
guard: the token, Host and Origin checks, JSON posts only):

    GET  /station_video.js?token=T   the page's video script (``window.stereotrackVideo``;
                                     served with the page's other scripts)
    POST /video/offer       {"sdp": str, "type": "offer"}  ->  {"sdp", "type", "vid"}
                            the browser's offer relayed to the cell over the link, its answer
                            (502 with the reason when the cell refused or did not answer)
    POST /video/presented   {"vid": str, "frames": [[rtp_timestamp, age_ms], ...]}
                            ->  the video's figures (:meth:`Station.video_figures`, or null)
                            frames the browser presented, ``age_ms`` before the post was
                            sent (its presentation time, ``performance.now()`` - age): the
                            station's clock puts them at ``receipt - age``; forwarded to the
                            cell (glass-to-glass latency)
"""

from __future__ import annotations

import json
import logging
import math
from typing import Any

from stereotrack.json_figures import finite

__all__ = ["MAX_VIDEO_POST", "VIDEO_POSTS", "video_post"]

log = logging.getLogger(__name__)

VIDEO_POSTS = ("/video/offer", "/video/presented")
MAX_VIDEO_POST = 65536


def _json(code: int, doc: Any) -> tuple[int, bytes, str]:
    return code, json.dumps(doc, allow_nan=False, default=float).encode(), "application/json"


def _bad(why: str) -> tuple[int, bytes, str]:
    return 400, why.encode(), "text/plain"


def video_post(station: Any, path: str, body: bytes) -> tuple[int, bytes, str]:
    """``(status code, body, content type)`` of a post to one of :data:`VIDEO_POSTS`."""
    from stereotrack.remote.station_video import VideoSignalError

    try:
        doc = json.loads(body)
    except ValueError as exc:
        return _bad(f"not JSON: {exc}")
    if not isinstance(doc, dict):
        return _bad("expected a JSON object")
    if path == "/video/offer":
        sdp, kind = doc.get("sdp"), doc.get("type")
        if not isinstance(sdp, str) or kind != "offer":
            return _bad('expected {"sdp": "...", "type": "offer"}')
        try:
            answer, atype, vid = station.video.offer(sdp, kind)
        except VideoSignalError as exc:
            return 502, str(exc).encode(), "text/plain"
        return _json(200, {"sdp": answer, "type": atype, "vid": vid})
    vid, frames = doc.get("vid"), doc.get("frames")
    if not isinstance(vid, str) or not isinstance(frames, list) or len(frames) > 4096:
        return _bad('expected {"vid": "...", "frames": [[rtp, age_ms], ...]} (<= 4096)')
    now = station.now()
    good = []
    for f in frames:
        if (isinstance(f, list) and len(f) == 2 and all(isinstance(x, int | float) for x in f)
                and math.isfinite(f[1]) and 0 <= f[0] < 2**32 and 0 <= f[1] < 60_000):
            good.append((int(f[0]), now - f[1] / 1e3))
    if good:
        try:
            station.video.presented(vid, good)
        except Exception as exc:  # noqa: BLE001 (zenoh's ZError: the figures still answer)
            log.warning("page: presented frames not forwarded: %s", exc)
    figures = station.video_figures()
    return _json(200, None if figures is None else finite(figures))
