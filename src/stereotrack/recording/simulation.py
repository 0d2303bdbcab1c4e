"""A finished simulator run (:func:`stereotrack.sim.simulate`) as a recording
(``simulate --record``), written after the run (no real time to keep: no ring, no process).

Sample k (t_k = k T, k = 0..K) is one ``/follower/cycle`` message (q_k, the command q_{k+1},
the commanded speed, the controller's status and task error, the angle error against the true
target, the clearance where sampled; the last sample has no command), one ``/leader/cycle``
(the leader's joints, when simulated) and one ``/target`` (true, and measured for k < K); the
link transforms and the camera image at their rates; with ``video`` (``simulate --record-video``)
the camera's video: the stereo test pattern (:mod:`stereotrack.video.synthetic_source`) at
``video.fps`` of run time, each frame after the cycle of its capture time, through the same
encoding and messages as a cell's camera (:mod:`stereotrack.recording.video_recording`). The
configuration and the run's summary (:func:`stereotrack.sim.summarize`) go in as metadata, so
that the replay (:mod:`stereotrack.recording.replay`) can rebuild the result and recompute its
summary.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.recording.cycle_record import CycleLayout, finite_or_none
from stereotrack.recording.recorder import robots_metadata, run_metadata
from stereotrack.recording.writer import RecorderOptions, RecordingWriter, StreamSpec, WriterReport

__all__ = ["SimulatedVideo", "write_simulation"]


@dataclass(frozen=True)
class SimulatedVideo:
    """The video a simulator run records: the test pattern at ``fps``, ``eyes`` of
    ``size_px``, from the cell file's default intrinsics ``baseline_m`` apart."""

    size_px: tuple[int, int] = (640, 480)
    fps: float = 25.0
    eyes: int = 2
    baseline_m: float = 0.065


def write_simulation(path: str | Path, result: Any, cell: Any = None, summary: Any = None, *,
                     options: RecorderOptions | None = None, command: str = "simulate",
                     video: SimulatedVideo | None = None) -> WriterReport:
    """Write ``result`` (a SimResult of ``cell``; None: the scenario's paper cell, as
    :func:`~stereotrack.sim.simulate` takes it) and its ``summary`` (None: summarize it) to
    ``path``."""
    from stereotrack.sim import paper_cell, summarize
    from stereotrack.sim.follower import STATUS_CODES
    from stereotrack.sim.scenarios import scenario_defaults

    if cell is None:
        base = scenario_defaults(result.config.scenario).leader_base_m
        cell = paper_cell() if base is None else paper_cell(leader_base_m=base)
    summary = summary if summary is not None else summarize(result)

    options = options or RecorderOptions(image_rate_hz=2.0)
    names = {code: str(s.value) for s, code in STATUS_CODES.items()}
    K = result.q_dot_rad_s.shape[0]
    n = result.q_rad.shape[1]
    with_leader = result.q_leader_rad is not None
    streams = [StreamSpec("follower", n, None, cell.follower.model,
                          cell.follower.T_world_base.copy(), target=True, rsi=False,
                          camera_frame=str(cell.follower.model.frames[
                              cell.follower._frame_id].name))]
    if with_leader:
        streams.append(StreamSpec("leader", result.q_leader_rad.shape[1], None,
                                  cell.leader.model, cell.leader.T_world_base.copy(),
                                  target=False, rsi=False))
    writer = RecordingWriter(path, tuple(streams), options, time.time_ns())
    config = asdict(result.config)
    config["extra_objectives"] = [repr(o) for o in result.config.extra_objectives]
    meta = run_metadata(command, config)
    meta["robots"] = robots_metadata({"follower": cell.follower, "leader": cell.leader})
    meta["simulation"] = {"speed_limit_rad_s": json.dumps(result.speed_limit_rad_s.tolist()),
                          "wall_time_s": repr(float(result.wall_time_s)),
                          "leader_simulated": str(with_leader),
                          "clearance": str(result.clearance_m is not None),
                          "compiled": str(result.compiled),
                          "follower_name": result.follower_name,
                          "follower_range_rad": json.dumps(
                              None if result.follower_lower_rad is None else
                              [result.follower_lower_rad.tolist(),
                               result.follower_upper_rad.tolist()])}
    meta["run_summary"] = {"json": json.dumps(summary.to_dict())}
    for name, values in meta.items():
        writer.sink.metadata(name, values)
    Lf = CycleLayout(n)
    clearance = result.clearance_m
    camera = None if video is None else _camera(writer, video, float(result.t_s[0]))
    for k in range(K + 1):
        row = np.full(Lf.width, math.nan)
        row[Lf.T_S], row[Lf.IPOC] = result.t_s[k], k
        row[Lf.Q_MEASURED] = result.q_rad[k]
        row[Lf.ERROR] = result.angle_error_rad[k]
        if result.image is not None:  # the picture's, at its capture cycles
            row[Lf.IMAGE_ERROR] = result.image.image_error_rad[k]
        extra: dict[str, Any] = {"p_true_world_m": result.p_world_m[k].tolist()}
        if k < K:
            row[Lf.Q_COMMAND] = result.q_rad[k + 1]
            row[Lf.P_MEASURED] = result.p_measured_world_m[k]
            code = int(result.status[k])
            extra.update({"q_dot_rad_s": result.q_dot_rad_s[k].tolist(),
                          "status": names.get(code, str(code)), "status_code": code,
                          "task_error": [finite_or_none(x) for x in result.error[k].tolist()]})
        if clearance is not None:
            extra["clearance_m"] = finite_or_none(float(clearance[k]))
        if with_leader:  # the leader first: the transforms of sample k see both at k
            Ll = writer.layouts["leader"]
            lrow = np.full(Ll.width, math.nan)
            lrow[Ll.T_S], lrow[Ll.IPOC] = result.t_s[k], k
            lrow[Ll.Q_MEASURED] = result.q_leader_rad[k]
            writer.take("leader", lrow[None, :])
        writer.take("follower", row[None, :], [extra])
        if camera is not None:
            camera.up_to(float(result.t_s[k]))
    if camera is not None:
        camera.close()
    return writer.close()


class _Camera:
    """The test pattern's frames into the writer, up to a run time."""

    def __init__(self, recording: Any, pattern: Any, fps: float, t0_s: float,
                 writer: RecordingWriter) -> None:
        self.recording, self.pattern, self.fps, self.t0_s = recording, pattern, fps, t0_s
        self.writer = writer
        self.seq = 1

    def up_to(self, t_s: float) -> None:
        while (t := self.t0_s + (self.seq - 1) / self.fps) <= t_s:
            self.recording.add(self.pattern.frame(self.seq, t))
            self.seq += 1
        self.writer.video.drain()

    def close(self) -> None:
        self.recording.close()


def _camera(writer: RecordingWriter, video: SimulatedVideo, t0_s: float) -> _Camera:
    from stereotrack.calibration.marker import CameraIntrinsics
    from stereotrack.recording.video_calibration import eyes_from_intrinsics
    from stereotrack.recording.video_recording import VideoRecording
    from stereotrack.video.synthetic_source import SyntheticSource

    eyes = eyes_from_intrinsics(CameraIntrinsics(), video.size_px, video.eyes, video.baseline_m)
    recording = VideoRecording(writer.video.receive, eyes, video.fps, threaded=False)
    pattern = SyntheticSource(video.size_px, video.eyes, video.fps, stamp_both=True)
    return _Camera(recording, pattern, video.fps, t0_s, writer)
