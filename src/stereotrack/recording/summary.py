"""What ``stereotrack inspect`` says about a recording, from its messages alone.

* ``duration_s``: last minus first cycle time over all robots;
* ``cycles``: ``/R/cycle`` messages per robot;
* ``topics``: messages per topic;
* ``dropped_samples``: rows the recorder dropped (its buffer full; the last
  ``/recorder/status``), in total; ``dropped_by_stream`` per ring;
* ``late_packets``: the robots' own count of late answers, summed over the robots: the rises of
  each robot's ``Delay`` over its cycles; ``late_replies``: cycles the server answered later than
  its threshold (the ``late`` flag of ``/R/rsi``);
* ``gaps``: per robot, IPOC steps larger than the robot's step (its smallest, a cycle), and
  ``lost_packets`` the cycles missing in them;
* ``pointing_error_deg``: the follower's pointing error over every recorded cycle where it is
  defined, ``max`` and ``rms`` (null without one); ``image_pointing_error_deg`` the same of the
  pointing error its picture showed (an image target's run; null without one);
* ``reply_latency_us``: per robot, p50 / p99 / max of the recorded reply latencies;
* ``complete``: the file ended with its footer (else: cut off, read to its last chunk);
* ``alternate_cycles``: 0, or the block length of a benchmark's recording that holds only every
  other block of follower cycles (``--record-alternate``; its gaps are deliberate);
* ``size_bytes``: the file's size (a folder: its pieces' sum);
* ``pieces``: a folder of pieces, each piece's ``path``, ``size_bytes``, ``complete``,
  ``t_first_s`` and ``t_last_s`` (its first and last cycle time, over all robots), ``cycles``
  per robot, ``messages`` and ``cut_reason`` (empty: one file). The figures above are the
  whole recording's (its gaps include any between pieces);
* ``video``: the camera's video, per eye frames, key frames, fps, size, and the dropped frames
  and the glass-to-glass latency (:mod:`stereotrack.recording.video_summary`; empty: none).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.recording.reader import Recording
from stereotrack.recording.video_summary import summarize_video, video_lines

__all__ = ["PieceSummary", "RecordingSummary", "summarize_recording"]


@dataclass(frozen=True)
class PieceSummary:
    """One piece of a folder of pieces (module docstring)."""

    path: str
    size_bytes: int
    complete: bool
    t_first_s: float | None
    t_last_s: float | None
    cycles: dict[str, int]
    messages: int
    cut_reason: str | None = None

    def format_text(self, t0_s: float = 0.0) -> str:
        """One line; times from ``t0_s`` (the recording's first cycle)."""
        state = "complete" if self.complete else "CUT OFF"
        span = ("no cycles" if self.t_first_s is None or self.t_last_s is None else
                f"t {self.t_first_s - t0_s:.3f} .. {self.t_last_s - t0_s:.3f} s")
        return (f"  {Path(self.path).name}  {state}  {self.size_bytes / 1e6:.2f} MB  {span}  "
                + ", ".join(f"{r} {n}" for r, n in self.cycles.items())
                + f"  ({self.messages} messages)")


@dataclass(frozen=True)
class RecordingSummary:
    path: str
    complete: bool
    duration_s: float
    cycles: dict[str, int]
    topics: dict[str, int]
    dropped_samples: int
    dropped_by_stream: dict[str, int]
    late_packets: int
    late_packets_by_robot: dict[str, int]
    late_replies: int
    gaps: dict[str, int]
    lost_packets: dict[str, int]
    pointing_error_deg: dict[str, float | None]
    reply_latency_us: dict[str, dict[str, float | None]]
    cut_reason: str | None = None
    alternate_cycles: int = 0
    size_bytes: int = 0
    pieces: list[PieceSummary] = field(default_factory=list)
    video: dict[str, Any] = field(default_factory=dict)
    image_pointing_error_deg: dict[str, float | None] = field(
        default_factory=lambda: {"max": None, "rms": None})

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def format_text(self) -> str:
        e = self.pointing_error_deg
        state = ("complete" if self.complete
                 else f"CUT OFF (read to its last chunk: {self.cut_reason})")
        lines = [
            f"{self.path}: {state}",
            f"duration {self.duration_s:.3f} s; cycles "
            + ", ".join(f"{r} {n}" for r, n in self.cycles.items()),
            f"dropped samples {self.dropped_samples} {self.dropped_by_stream or ''}".rstrip(),
            f"late packets (robots' Delay) {self.late_packets} "
            f"{self.late_packets_by_robot}; late replies (server) {self.late_replies}",
            "gaps " + ", ".join(f"{r} {n} ({self.lost_packets.get(r, 0)} lost)"
                                for r, n in self.gaps.items()),
            "pointing error [deg]: " + ("-" if e["max"] is None else
                                        f"max {e['max']:.4f}, RMS {e['rms']:.4f}"),
        ]
        image = self.image_pointing_error_deg
        if image["max"] is not None:
            lines.append(f"pointing error in the picture [deg]: max {image['max']:.4f}, RMS "
                         f"{image['rms']:.4f}")
        if self.alternate_cycles:
            lines.append(f"recorded: every other block of {self.alternate_cycles} follower "
                         "cycles only (--record-alternate: the gaps are deliberate)")
        for role, p in self.reply_latency_us.items():
            if p["p50"] is not None:
                lines.append(f"{role} reply latency [us]: p50 {p['p50']:.0f}  p99 "
                             f"{p['p99']:.0f}  max {p['max']:.0f}")
        lines += video_lines(self.video)
        lines.append("topics:")
        lines += [f"  {t:36s} {n:8d}" for t, n in self.topics.items()]
        if self.pieces:
            t0 = min((p.t_first_s for p in self.pieces if p.t_first_s is not None), default=0.0)
            lines.append(f"pieces: {len(self.pieces)}, {self.size_bytes / 1e6:.2f} MB (t from "
                         "the first cycle)")
            lines += [p.format_text(t0) for p in self.pieces]
        return "\n".join(lines)


def _gaps(ipoc: np.ndarray) -> tuple[int, int]:
    d = np.diff(ipoc[np.isfinite(ipoc)])
    d = d[d > 0]
    if d.size == 0:
        return 0, 0
    step = float(d.min())
    big = d[d > step]
    return int(big.size), int(np.sum(np.round(big / step) - 1))


def _span(rec: Recording) -> tuple[float, float]:
    """The first and last cycle time over all robots (inf, -inf: no cycle)."""
    t_first, t_last = math.inf, -math.inf
    for role in rec.roles():
        msgs = rec.messages[f"/{role}/cycle"]
        if msgs:
            t_first, t_last = min(t_first, msgs[0][1]["t_s"]), max(t_last, msgs[-1][1]["t_s"])
    return t_first, t_last


def _piece(rec: Recording) -> PieceSummary:
    t_first, t_last = _span(rec)
    found = math.isfinite(t_first)
    return PieceSummary(str(rec.path), rec.size_bytes, rec.complete,
                        t_first if found else None, t_last if found else None,
                        {role: len(rec.messages[f"/{role}/cycle"]) for role in rec.roles()},
                        sum(rec.counts().values()), rec.cut_reason)


def summarize_recording(rec: Recording) -> RecordingSummary:
    """The summary of one recording (module docstring)."""
    cycles, late_by, gaps, lost, latency = {}, {}, {}, {}, {}
    t_first, t_last = _span(rec)
    late_replies = 0
    for role in rec.roles():
        tr = rec.trace(role)
        cycles[role] = int(tr.t_s.size)
        delay = tr.robot_delay[np.isfinite(tr.robot_delay)]
        late_by[role] = int(np.sum(np.clip(np.diff(delay), 0, None))) if delay.size > 1 else 0
        gaps[role], lost[role] = _gaps(tr.ipoc)
        late_replies += sum(1 for _, m in rec.messages.get(f"/{role}/rsi", []) if m.get("late"))
        r = tr.reply_latency_us[np.isfinite(tr.reply_latency_us)]
        latency[role] = ({"p50": float(np.percentile(r, 50)), "p99": float(np.percentile(r, 99)),
                          "max": float(r.max())} if r.size else
                         {"p50": None, "p99": None, "max": None})
    status = rec.messages.get("/recorder/status", [])
    dropped = dict(status[-1][1].get("dropped", {})) if status else {}
    err = image = np.array([], dtype=float)
    if "follower" in cycles:
        follower = rec.trace("follower")
        e = follower.pointing_error_deg
        err = e[np.isfinite(e)]
        e = follower.image_pointing_error_deg
        image = e[np.isfinite(e)]
    return RecordingSummary(
        str(rec.path), rec.complete, t_last - t_first if math.isfinite(t_first) else 0.0,
        cycles, rec.counts(), int(sum(dropped.values())), dropped, int(sum(late_by.values())),
        late_by, late_replies, gaps, lost,
        {"max": float(err.max()) if err.size else None,
         "rms": float(np.sqrt(np.mean(err * err))) if err.size else None},
        latency, rec.cut_reason, _alternate_cycles(rec), rec.size_bytes,
        [_piece(p) for p in rec.pieces], summarize_video(rec), _max_rms(image))


def _max_rms(deg: np.ndarray) -> dict[str, float | None]:
    return {"max": float(deg.max()) if deg.size else None,
            "rms": float(np.sqrt(np.mean(deg * deg))) if deg.size else None}


def _alternate_cycles(rec: Recording) -> int:
    try:
        return int(rec.metadata.get("recording", {}).get("alternate_cycles", 0))
    except ValueError:
        return 0
