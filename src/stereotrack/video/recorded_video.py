"""The live video recorded where it is captured: a
:class:`~stereotrack.recording.video_recording.VideoRecording` in the video process
(:mod:`stereotrack.video.sender_process`), its packets passed to the cell process, which hands
them to the recorder's writer (:attr:`stereotrack.recording.recorder.Recorder.video_pipe`).

Encoding each eye for the recording takes milliseconds of CPU per frame; in the cell process it
would hold the interpreter's lock from the RSI loop, so it runs beside the live encoder, off the
control process, and the cell process only forwards bytes.

The eyes' calibration is the cell file's rig (:class:`~stereotrack.video.rig.CameraRig`)
scaled to the source's size; a source with another number of eyes than the rig, or no cell
file, takes the cell's (or the default) intrinsics for each eye
(:func:`~stereotrack.recording.video_calibration.eyes_from_intrinsics`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

__all__ = ["eyes_for", "open_recording"]


def eyes_for(source: Any, cell: Any = None) -> tuple[Any, ...]:
    """Each eye's calibration for ``source``'s frames (module docstring)."""
    from stereotrack.recording.video_calibration import eyes_from_intrinsics

    if cell is not None:
        from stereotrack.video.rig import CameraRig

        rig = CameraRig.from_cell(cell).scaled(tuple(source.size_px))
        if len(rig.eyes) == int(source.eyes):
            return rig.eyes
        return eyes_from_intrinsics(cell.intrinsics, tuple(source.size_px), int(source.eyes),
                                    rig.baseline_m or 0.065)
    from stereotrack.calibration.marker import CameraIntrinsics

    return eyes_from_intrinsics(CameraIntrinsics(), tuple(source.size_px), int(source.eyes))


def open_recording(source: Any, cell: Any, send: Callable[[tuple[Any, ...]], None]) -> Any:
    """The video recording of ``source``'s frames, its packets to ``send`` (started: its
    ``config`` message is the first one sent)."""
    from stereotrack.recording.video_recording import VideoRecording

    return VideoRecording(send, eyes_for(source, cell), float(source.fps))
