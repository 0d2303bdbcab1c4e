"""The Foxglove layout shipped with the package (``foxglove_layout.json``): the cell in 3D (both
robots' link frames from ``/tf``, and their URDFs with the frame prefixes ``follower/`` and
``leader/`` once the URDF file is set in the layer: ``stereotrack robot-urdf --out DIR`` writes
``DIR/kr16_2.urdf`` with visual meshes), the follower camera's picture, the pointing
error, the reply latency of both robots with the robots' Delay, the joints, and the log.

:func:`layout` builds it with ``foxglove.layouts`` (foxglove-sdk, extra ``record``); the shipped
file is its JSON (``python -m stereotrack.recording.layout`` writes it again).
"""

from __future__ import annotations

import json
import sys
from importlib import resources
from typing import Any

__all__ = ["LAYOUT_FILE", "layout", "shipped_layout"]

LAYOUT_FILE = "foxglove_layout.json"


def _plot(fl: Any, title: str, series: list[tuple[str, str]]) -> Any:
    return fl.PlotPanel(title=title, config=fl.PlotConfig(paths=[
        fl.PlotSeries(value=path, label=label, timestamp_method="receiveTime")
        for path, label in series]))


def layout() -> dict[str, Any]:
    """The layout as a JSON object."""
    import foxglove.layouts as fl

    def urdf(role: str) -> Any:
        return fl.BaseRendererUrdfLayerSettings(
            layer_id="foxglove.Urdf", instance_id=f"urdf-{role}", label=f"{role} (KR 16-2)",
            source_type="filePath", file_path="", frame_prefix=f"{role}/")

    cell = fl.ThreeDeePanel(title="cell", config=fl.ThreeDeeConfig(
        follow_tf="world", fixed_frame="world",
        layers={"grid": fl.BaseRendererGridLayerSettings(layer_id="foxglove.Grid",
                                                         instance_id="grid"),
                "urdf-follower": urdf("follower"), "urdf-leader": urdf("leader")}))
    camera = fl.ImagePanel(title="follower camera", config=fl.ImageConfig(
        image_mode=fl.ImageModeConfig(image_topic="/follower/camera/image")))
    error = _plot(fl, "pointing error [deg]", [
        ("/follower/cycle.pointing_error_deg", "pointing error"),
        ("/follower/cycle.image_pointing_error_deg", "in the picture")])
    timing = _plot(fl, "reply latency [us], robot Delay", [
        ("/follower/rsi.reply_latency_us", "follower reply"),
        ("/leader/rsi.reply_latency_us", "leader reply"),
        ("/follower/rsi.robot_delay", "follower Delay"),
        ("/leader/rsi.robot_delay", "leader Delay")])
    joints = _plot(fl, "follower joints [rad]", [
        (f"/follower/cycle.q_measured_rad[{j}]", f"A{j + 1}") for j in range(6)])
    logs = fl.LogPanel(title="log", config=fl.LogConfig(topic_to_render="/log"))

    def split(direction: str, *items: tuple[float, Any]) -> Any:
        return fl.SplitContainer(direction=direction, items=[
            fl.SplitItem(proportion=p, content=c) for p, c in items])

    root = split("row", (2, split("column", (3, cell), (2, camera))),
                 (2, split("column", (1, error), (1, timing), (1, joints), (1, logs))))
    return json.loads(fl.Layout(content=root).to_json())


def shipped_layout() -> dict[str, Any]:
    """The shipped file's layout."""
    return json.loads((resources.files("stereotrack.recording") / LAYOUT_FILE).read_text(
        encoding="utf-8"))


if __name__ == "__main__":
    from pathlib import Path

    target = Path(__file__).with_name(LAYOUT_FILE)
    target.write_text(json.dumps(layout(), indent=2) + "\n", encoding="utf-8")
    print(target, file=sys.stderr)
