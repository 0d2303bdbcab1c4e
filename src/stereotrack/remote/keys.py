"""The link's key expressions: what each side publishes, under one prefix per cell.

    stereotrack/<cell>/station/setpoint   station -> cell   the operator's set-points (JSON)
    stereotrack/<cell>/cell/status        cell -> station   mode, pointing error, clamps,
                                                            faults, link quality (JSON)
    stereotrack/<cell>/cell/state         cell -> station   both robots' joints, the target (JSON)
    stereotrack/<cell>/cell/image         cell -> station   the follower camera (header + JPEG)
    stereotrack/<cell>/station/video/offer      station -> cell   a viewer's WebRTC offer (SDP)
    stereotrack/<cell>/cell/video/answer        cell -> station   the cell's answer (SDP)
    stereotrack/<cell>/station/video/presented  station -> cell   the frames a viewer presented

The video's signalling rides on the link (its mutual TLS and access control: the station's
keys under ``station/``, the cell's under ``cell/``), so no other port faces the link for it;
the media itself goes by WebRTC (DTLS-SRTP) between the cell and the viewer.

``<cell>`` is the cell file's name (one Zenoh network may carry several cells: a message of
another cell is foreign and dropped). The payloads are in :mod:`stereotrack.remote.schemas`.
"""

from __future__ import annotations

import re
from typing import NamedTuple

from stereotrack.errors import InvalidInputError

__all__ = ["LinkKeys", "link_keys"]

_NAME = re.compile(r"^[A-Za-z0-9_.-]{1,64}$")


class LinkKeys(NamedTuple):
    setpoint: str
    status: str
    state: str
    image: str
    video_offer: str
    video_answer: str
    video_presented: str


def link_keys(cell_name: str) -> LinkKeys:
    """The key expressions of a cell (its name: letters, digits, ``_ . -``)."""
    if not isinstance(cell_name, str) or not _NAME.match(cell_name):
        raise InvalidInputError("cell name", "1-64 letters, digits, '_', '.' or '-'",
                                repr(cell_name))
    prefix = f"stereotrack/{cell_name}"
    return LinkKeys(f"{prefix}/station/setpoint", f"{prefix}/cell/status",
                    f"{prefix}/cell/state", f"{prefix}/cell/image",
                    f"{prefix}/station/video/offer", f"{prefix}/cell/video/answer",
                    f"{prefix}/station/video/presented")
