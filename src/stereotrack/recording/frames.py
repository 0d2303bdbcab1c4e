"""A viewer's run recorded (``stereotrack view --record PATH.mcap``): each frame the viewer
shows, as the follower's and the leader's cycle and the target.

:class:`FrameRecording` wraps the viewer's frame source (:class:`~stereotrack.view.session.
FrameSource`): every :meth:`step` writes the frame (in this process: the viewer is no real-time
loop) through a :class:`~stereotrack.recording.writer.RecordingWriter`; a restarted run goes on
in run time (its times are offset by the end of the runs before). Frame fields: the follower's
measured joints, the leader's, the true target, the controller's target (``p_seen``, the
estimated target when there is one), the angle error, the controller's status.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.recording.cycle_record import CycleLayout
from stereotrack.recording.recorder import robots_metadata, run_metadata
from stereotrack.recording.writer import RecorderOptions, RecordingWriter, StreamSpec

__all__ = ["FrameRecording"]


class FrameRecording:
    """Args: path: the MCAP file; cell: the viewer's two robots; options; config: the run's
    settings (metadata)."""

    def __init__(self, path: str | Path, cell: Any, options: RecorderOptions | None = None,
                 config: Any = None, command: str = "view") -> None:
        from stereotrack.recording.recorder import Recorder

        Recorder(path)  # the path's checks
        self.options = options or RecorderOptions(image_rate_hz=2.0)
        n_f, n_l = cell.follower.n_joints, cell.leader.n_joints
        self.writer = RecordingWriter(path, (
            StreamSpec("follower", n_f, None, cell.follower.model,
                       cell.follower.T_world_base.copy(), target=True, rsi=False),
            StreamSpec("leader", n_l, None, cell.leader.model, cell.leader.T_world_base.copy(),
                       target=False, rsi=False)), self.options, time.time_ns())
        meta = run_metadata(command, config)
        meta["robots"] = robots_metadata({"follower": cell.follower, "leader": cell.leader})
        for name, values in meta.items():
            self.writer.sink.metadata(name, values)
        self._Lf, self._Ll = CycleLayout(n_f), CycleLayout(n_l)
        self._source: Any = None
        self._offset_s = 0.0
        self._t_last = 0.0
        self.frames = 0
        self.report: Any = None

    def wrap(self, source: Any) -> FrameRecording:
        """Record ``source``'s frames (returns the wrapper the viewer steps)."""
        self._source = source
        return self

    # -- the frame source ----------------------------------------------------------------------
    @property
    def period_s(self) -> float:
        return self._source.period_s

    @property
    def finished(self) -> bool:
        return self._source.finished

    @property
    def t_s(self) -> float:
        return self._source.t_s

    def reset(self) -> None:
        self._offset_s = self._t_last + self._source.period_s
        self._source.reset()

    def step(self) -> Any:
        frame = self._source.step()
        t = self._offset_s + float(frame.t_s)
        self._t_last = t
        Lf, Ll = self._Lf, self._Ll
        if frame.q_leader_rad is not None:
            lrow = np.full(Ll.width, math.nan)
            lrow[Ll.T_S], lrow[Ll.IPOC] = t, self.frames
            lrow[Ll.Q_MEASURED] = frame.q_leader_rad
            self.writer.take("leader", lrow[None, :])
        row = np.full(Lf.width, math.nan)
        row[Lf.T_S], row[Lf.IPOC] = t, self.frames
        row[Lf.Q_MEASURED] = frame.q_follower_rad
        row[Lf.ERROR] = frame.angle_error_rad
        if frame.p_seen_world_m is not None:
            row[Lf.P_ESTIMATED] = frame.p_seen_world_m
        self.writer.take("follower", row[None, :], [{
            "status": str(frame.status),
            "p_true_world_m": np.asarray(frame.p_target_world_m, dtype=float).tolist()}])
        self.frames += 1
        return frame

    def close(self) -> Any:
        if self.report is None:
            self.report = self.writer.close()
        return self.report

    def __enter__(self) -> FrameRecording:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
