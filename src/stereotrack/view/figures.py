"""The live figures in the viewer's side panel: a read-out and three uPlot charts.

* read-out: run time, angle error, leader speed, the fastest joint's share of its limit, the
  controller's status; an HTML element ``#stereotrack-readout`` whose ``data-*`` attributes
  carry the same numbers (``data-t-s``, ``data-angle-error-deg``, ``data-leader-speed-m-s``,
  ``data-max-joint-speed-pct``, ``data-frames``), so a test or a script can read them from the
  page;
* angle error (deg) against time; joint speeds as % of their limits (A1..A6); leader speed
  (m/s). All over the history's sliding window.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from stereotrack.view.frame import ViewFrame
from stereotrack.view.history import RunHistory

if TYPE_CHECKING:
    import viser

__all__ = ["LiveFigures"]

_JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                  "#7f7f7f")


def _fmt(v: float, spec: str) -> str:
    return "nan" if not math.isfinite(v) else format(v, spec)


class LiveFigures:
    def __init__(self, gui: viser.GuiApi, joint_names: list[str], history: RunHistory,
                 height_px: int = 150) -> None:
        self.history = history
        self._frames = 0
        self._readout = gui.add_html(self._readout_html(None))
        n = len(joint_names)
        empty = np.zeros(2)
        x_scale = {"x": {"time": False, "auto": True}}
        self._angle = gui.add_uplot(
            (empty, empty), ({"label": "t (s)"}, {"label": "angle error (deg)",
                                                  "stroke": "#d62728", "width": 2}),
            title="angle error (deg)", scales=x_scale, height=height_px)
        self._joints = gui.add_uplot(
            (empty, *([empty] * n)),
            ({"label": "t (s)"}, *({"label": f"A{i + 1}", "stroke": _JOINT_COLOURS[i % 8],
                                    "width": 1.5} for i in range(n))),
            title="joint speed (% of limit)",
            scales={**x_scale, "y": {"auto": False, "range": (0.0, 100.0)}}, height=height_px)
        self._leader = gui.add_uplot(
            (empty, empty), ({"label": "t (s)"}, {"label": "leader speed (m/s)",
                                                  "stroke": "#1f77b4", "width": 2}),
            title="leader speed (m/s)", scales=x_scale, height=height_px)

    def _readout_html(self, frame: ViewFrame | None) -> str:
        if frame is None:
            t = err = speed = joint = math.nan
            status = "waiting"
        else:
            t, err = frame.t_s, math.degrees(frame.angle_error_rad)
            speed = frame.leader_speed_m_s
            joint = 100.0 * float(np.max(frame.joint_speed_ratio))
            status = frame.status
        return (
            f'<div id="stereotrack-readout" data-t-s="{_fmt(t, ".3f")}" '
            f'data-angle-error-deg="{_fmt(err, ".6g")}" '
            f'data-leader-speed-m-s="{_fmt(speed, ".4g")}" '
            f'data-max-joint-speed-pct="{_fmt(joint, ".4g")}" data-frames="{self._frames}" '
            'style="font-family: monospace; font-size: 0.8em; line-height: 1.5">'
            f"t {_fmt(t, '8.2f')} s &nbsp; angle error {_fmt(err, '.3f')}&deg;<br>"
            f"leader {_fmt(speed, '.3f')} m/s &nbsp; fastest joint {_fmt(joint, '.0f')}% "
            f"&nbsp; {status}</div>"
        )

    def update(self, frame: ViewFrame) -> None:
        """Redraw from the history, with ``frame`` (the newest) in the read-out."""
        self._frames += 1
        h = self.history.arrays()
        self._readout.content = self._readout_html(frame)
        if h.t_s.size < 2:
            return
        self._angle.data = (h.t_s, h.angle_error_deg)
        self._joints.data = (h.t_s, *h.joint_speed_pct)
        self._leader.data = (h.t_s, h.leader_speed_m_s)
