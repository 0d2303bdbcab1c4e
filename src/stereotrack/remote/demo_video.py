"""The video in ``stereotrack station --demo --video SOURCE``: the station's receiver that
stands for the operator's browser (:class:`~stereotrack.video.rtc_viewer.RtcViewer`, its
offer through the station's signalling, its media through the link emulator:
:mod:`stereotrack.remote.media_relay`), and the ``video`` figures of the run.

From the frames decoded at the station over the motion (``t_start_s`` .. ``t_end_s``, the
machine's monotonic clock; the cell is on the same machine, so its capture times need no
offset), each read from its pixel stamp:

* ``fps``: frames shown with a readable stamp, per second;
* ``latency_ms``: glass to glass, decode time at the station - capture time (p50, p99);
  ``latency_reported_ms``: what the cell made of the presented frames' RTP timestamps (its
  status, the page's figure);
* ``frames``, ``lost_frames``: frames shown, and frames the cell sent in that span that never
  showed (``seq`` missing; the frames the cell skipped on purpose, its frame-rate control and
  a camera's own gaps, are not counted);
* ``bitrate_mbit_s``: RTP bytes received at the station per second;
* ``size_px``: one eye's size most frames had, ``eyes``;
* ``recovery_s``: from the link's return after ``cut`` to the first frame shown (a readable
  stamp) that was sent after it; None without a cut (or if none came).

A source without the stamp (``simulated``, a camera): ``fps`` and ``frames`` count every frame
decoded, ``latency_ms`` is the cell's (from the RTP timestamps: the median p50 and the highest
p99 of its status over the run), ``latency_from`` says which; ``lost_frames`` and
``recovery_s`` are None (no frame numbers to tell).
"""

from __future__ import annotations

import logging
import time
from collections import Counter
from typing import Any

import numpy as np

from stereotrack.errors import StereotrackError

__all__ = ["start_viewer", "video_figures"]

log = logging.getLogger(__name__)


def start_viewer(station: Any, timeout_s: float = 60.0) -> Any:
    """The demo's receiver, connected (its eyes the cell's status says), once it has shown its
    first frame."""
    from stereotrack.video.rtc_viewer import RtcViewer

    t0 = time.perf_counter()
    while station.status is None or station.status.video is None:
        if time.perf_counter() - t0 > timeout_s:
            raise StereotrackError("the cell's status says nothing of a video")
        time.sleep(0.05)
    eyes = station.status.video.eyes

    vids: list[str] = []

    def signal(sdp: str, kind: str) -> tuple[str, str]:
        answer, atype, vid = station.video.offer(sdp, kind)
        vids.append(vid)
        return answer, atype

    def presented(frames: list[tuple[int, float]]) -> None:
        if vids:  # the station's clock: ours plus its offset (a test's)
            off = station.clock_offset_s
            station.video.presented(vids[-1], [(r, t + off) for r, t in frames])

    viewer = RtcViewer(signal, eyes=eyes, on_presented=presented).start()
    while not viewer.arrivals:
        if viewer.error is not None:
            viewer.close()
            raise StereotrackError(f"the demo's video receiver failed: {viewer.error}")
        if time.perf_counter() - t0 > timeout_s:
            viewer.close()
            raise StereotrackError(f"no video frame at the station in {timeout_s:.0f} s")
        time.sleep(0.05)
    log.info("demo: the first video frame after %.1f s", time.perf_counter() - t0)
    return viewer


def _p(x: list[float]) -> dict[str, float] | None:
    if not x:
        return None
    return {"p50": float(np.percentile(x, 50)), "p99": float(np.percentile(x, 99))}


def video_figures(viewer: Any, t_start_s: float, t_end_s: float, cell_video: dict | None,
                  cut_return_s: float | None, latency_reported: list[dict]) -> dict[str, Any]:
    """The run's ``video`` block (module docstring); ``cut_return_s``: when the link came
    back (the same clock), None: no cut; ``latency_reported``: the cell's latency figures
    from its status over the run."""
    arr = [a for a in list(viewer.arrivals) if t_start_s <= a.t_presented_s <= t_end_s]
    good = [a for a in arr if a.seq is not None]
    stamped = len(good) >= max(1, len(arr) // 2)
    span = max(1e-9, t_end_s - t_start_s)
    lat = [1e3 * (a.t_presented_s - a.t_capture_s) for a in good]
    reported = [x for x in latency_reported if x]
    latency = _p(lat) if stamped else None if not reported else {
        "p50": float(np.median([x["p50"] for x in reported])),
        "p99": float(max(x["p99"] for x in reported))}
    shown = good if stamped else arr
    seqs = sorted({a.seq for a in good})
    skipped = set((cell_video or {}).get("skipped_seqs", ()))
    lost = 0
    if seqs:
        expected = set(range(seqs[0], seqs[-1] + 1)) - skipped
        lost = len(expected - set(seqs))
    b = [(t, n) for t, n in list(viewer.bytes_received) if t_start_s <= t <= t_end_s]
    rate = None if len(b) < 2 else 8.0 * (b[-1][1] - b[0][1]) / (b[-1][0] - b[0][0]) / 1e6
    eyes = viewer.eyes
    sizes = Counter((a.size_px[0] // eyes, a.size_px[1]) for a in shown)
    recovery = None
    if cut_return_s is not None and stamped:
        after = [a for a in good if a.t_presented_s > cut_return_s
                 and a.t_capture_s > cut_return_s - 0.05]
        recovery = None if not after else after[0].t_presented_s - cut_return_s
    rep_p50 = [x["p50"] for x in reported]
    cv = cell_video or {}
    return {
        "fps": len(shown) / span,
        "latency_ms": latency,
        "latency_from": "pixels" if stamped else "rtp",
        "frames": len(shown),
        "lost_frames": lost if stamped else None,
        "bitrate_mbit_s": rate,
        "size_px": list(sizes.most_common(1)[0][0]) if sizes else None,
        "eyes": eyes,
        "recovery_s": recovery,
        "unreadable_frames": len(arr) - len(good),
        "latency_reported_ms": None if not rep_p50 else float(np.median(rep_p50)),
        "sizes_px": {f"{w}x{h}": n for (w, h), n in sizes.most_common()},
        "cell": {k: cv.get(k) for k in ("frames_encoded", "key_frames", "encode_cpu_ms",
                                        "cpu_ms_per_frame", "rate_changes",
                                        "target_bitrate_bps", "source_skipped", "offers",
                                        "refused", "viewer_drops", "plis", "nacks", "nack_bursts",
                                        "redundancy", "feedback", "rate_history")},
    }
