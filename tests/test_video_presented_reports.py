"""The presented-frame reports over a lossy link: the station sends each frame in REPEAT + 1
reports running (best-effort, a report can be lost), the cell counts each frame once; so a
lost report no longer reads as frames "not presented" (a false congestion: 13 % of frames
"unshown" on a 3 % link, the picture's size held down)."""

from __future__ import annotations

import random
from types import SimpleNamespace

from stereotrack.remote.keys import link_keys
from stereotrack.remote.station_video import REPEAT, StationVideo
from stereotrack.remote.video_codec import decode_video
from stereotrack.video.rtc_sender import _Viewer


class _Session:
    """Zenoh's declare_* calls, the published payloads kept."""

    def __init__(self) -> None:
        self.put: list[tuple[str, bytes]] = []

    def declare_publisher(self, key, **_kw):  # noqa: ANN001, ANN201
        return SimpleNamespace(put=lambda payload: self.put.append((key, payload)),
                               undeclare=lambda: None)

    def declare_subscriber(self, key, _handler):  # noqa: ANN001, ANN201
        return SimpleNamespace(undeclare=lambda: None)


def test_each_frame_goes_in_four_reports_and_is_counted_once_despite_lost_reports():
    session = _Session()
    keys = link_keys("lab")
    sv = StationVideo(session, keys, "lab", lambda: 0.25)
    viewer = _Viewer("v1", None, None)
    rng = random.Random(3)
    sent, counted, lost_reports = [], [], 0
    for batch in range(200):  # 200 reports of 8 frames (a quarter second at 30 fps each)
        frames = [(3000 * (8 * batch + k), 10.0 + (8 * batch + k) / 30) for k in range(8)]
        sent += [r for r, _ in frames]
        sv.presented("v1", frames)
        key, payload = session.put.pop()
        assert key == keys.video_presented and not session.put
        msg = decode_video("video_presented", payload, "lab")
        assert len(msg.frames) == 8 * min(batch + 1, REPEAT + 1)
        assert msg.frames[-1] == (frames[-1][0], frames[-1][1] - 0.25)  # the cell's clock
        # one report in five lost; not the last REPEAT (their frames would come again in
        # reports after the run's end)
        if batch < 200 - REPEAT and rng.random() < 0.2:
            lost_reports += 1
            continue
        counted += [r for r, _ in msg.frames if viewer.first_report(r)]
    assert lost_reports > 20
    assert sorted(counted) == sent  # every frame once, none twice
    assert sv.presented_sent == len(sent)


def test_the_cell_forgets_old_frames_but_never_counts_a_recent_one_twice():
    v = _Viewer("v", None, None)
    assert all(v.first_report(r) for r in range(1000))
    assert not any(v.first_report(r) for r in range(400, 1000))  # the latest 600: seen
    assert v.first_report(0)  # long gone: new again
    assert len(v._reported_set) == len(v.reported_rtp) == 600
