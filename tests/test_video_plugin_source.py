"""The plug-in camera, ``module:factory``: a frame grabber or a source of its own, checked at
open and frame by frame; a camera that stops and resumes; what else comes back is refused."""

from __future__ import annotations

import textwrap
import threading
import time

import numpy as np
import pytest

from stereotrack.video.frame import VideoFrame
from stereotrack.video.plugin_source import PluginSource
from stereotrack.video.source_errors import CameraSourceError

TIMEOUT_S = 20.0
PLUGIN = textwrap.dedent('''
    import threading
    import numpy as np
    from stereotrack.video.frame import VideoFrame

    running = threading.Event()
    running.set()
    calls = {"n": 0, "closed": 0, "bad_every": 0, "raise_at": -1}

    class Grabber:
        fps = 40.0

        def __init__(self, size_px=(64, 48), eyes=1):
            self.w, self.h = size_px
            self.eyes = eyes

        def __call__(self):
            if not running.wait(0.05):
                return None
            calls["n"] += 1
            k = calls["n"]
            if k == calls["raise_at"]:
                raise OSError("the camera's cable")
            w = self.w * (2 if self.eyes == 2 else 1)
            if calls["bad_every"] and k % calls["bad_every"] == 0:
                w += 2
            img = np.full((self.h, w, 3), k % 256, np.uint8)
            if self.eyes == 2:
                img[:, self.w:] = 255 - k % 256
            return img

        def close(self):
            calls["closed"] += 1

    def grabber(size_px=(64, 48), eyes=1):
        return Grabber(size_px, eyes)

    def bare():
        return lambda: [np.zeros((48, 64, 3), np.uint8)] * 2

    class OwnSource:
        fps, eyes, size_px = 25.0, 1, (64, 48)

        def __init__(self):
            self.seq = 0
            self.closed = False

        def read(self, timeout_s):
            self.seq += 1
            shape = (48, 64, 3) if self.seq % 2 else (40, 64, 3)
            return VideoFrame(self.seq, float(self.seq), (np.zeros(shape, np.uint8),))

        def close(self):
            self.closed = True

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            self.close()

    def nothing():
        return 42

    def broken():
        raise RuntimeError("no licence")
''')


@pytest.fixture
def plugin(tmp_path, monkeypatch):
    (tmp_path / "camplug.py").write_text(PLUGIN)
    monkeypatch.syspath_prepend(str(tmp_path))
    import importlib

    import camplug

    importlib.reload(camplug)
    yield camplug


def frames(src, n):
    out = []
    while len(out) < n:
        f = src.read(TIMEOUT_S)
        assert f is not None
        out.append(f)
    return out


def test_a_frame_grabber_delivers_frames_with_increasing_capture_times(plugin):
    with PluginSource("camplug:grabber", size_px=(64, 48)) as src:
        assert (src.eyes, src.size_px, src.fps) == (1, (64, 48), 40.0)
        got = frames(src, 10)
    assert plugin.calls["closed"] == 1
    t = [f.t_capture_s for f in got]
    assert all(b > a for a, b in zip(t, t[1:], strict=False))
    assert [f.seq for f in got] == sorted(f.seq for f in got)


def test_side_by_side_from_a_grabber_and_the_size_learnt_from_the_first_frame(plugin):
    with PluginSource("camplug:grabber", eyes=2) as src:
        assert (src.eyes, src.size_px) == (2, (64, 48))
        (f,) = frames(src, 1)
    assert int(f.eyes[0][0, 0, 0]) + int(f.eyes[1][0, 0, 0]) == 255
    with PluginSource("camplug:bare") as src:
        assert (src.eyes, src.size_px) == (2, (64, 48))


def test_a_camera_that_stops_and_resumes(plugin):
    with PluginSource("camplug:grabber", size_px=(64, 48)) as src:
        frames(src, 3)
        plugin.running.clear()
        while src.read(0.3) is not None:  # what was queued before the stop
            pass
        assert src.read(0.3) is None
        plugin.running.set()
        (f,) = frames(src, 1)
        assert f.seq > 3


def test_wrong_frames_and_grabber_errors_are_dropped_and_counted(plugin):
    plugin.calls.update(bad_every=3, raise_at=5)
    with PluginSource("camplug:grabber", size_px=(64, 48)) as src:
        got = frames(src, 8)
        assert all(f.size_px == (64, 48) for f in got)
        assert src.stats.rejected >= 2 and src.stats.errors == 1


def test_a_plugin_that_is_a_source_is_read_through_and_checked(plugin):
    with PluginSource("camplug:OwnSource") as src:
        assert (src.eyes, src.size_px, src.fps) == (1, (64, 48), 25.0)
        got = frames(src, 3)
        assert all(f.eyes[0].shape == (48, 64, 3) for f in got)
        assert src.rejected >= 2
        inner = src._source
    assert inner.closed


@pytest.mark.parametrize(("spec", "asked", "match"), [
    ("camplug:nothing", {}, "got int"),
    ("camplug:broken", {}, "no licence"),
    ("camplug:missing", {}, "has no 'missing'"),
    ("no_such_module_xyz:f", {}, "cannot import"),
    ("camplug", {}, "module:factory"),
    ("camplug:OwnSource", {"size_px": (640, 480)}, "gives 64x48"),
    ("camplug:OwnSource", {"eyes": 2}, "gives 1 eye"),
])
def test_what_is_not_a_camera_is_refused(plugin, spec, asked, match):
    with pytest.raises(CameraSourceError, match=match):
        PluginSource(spec, **asked)


def test_a_grabber_that_never_delivers_is_refused_at_open(plugin):
    plugin.running.clear()
    with pytest.raises(CameraSourceError, match="no valid frame within"):
        PluginSource("camplug:grabber", open_timeout_s=0.3)
    assert plugin.calls["closed"] == 1


def test_a_grabbers_own_video_frame_keeps_its_capture_time(tmp_path, monkeypatch):
    stamps = iter(range(100, 100_000))

    def grab():
        time.sleep(0.002)  # a camera blocks until its next frame
        return VideoFrame(1, float(next(stamps)), (np.zeros((48, 64, 3), np.uint8),))

    mod = type(threading)("own_clock_cam")
    mod.grab_factory = lambda: grab
    monkeypatch.setitem(__import__("sys").modules, "own_clock_cam", mod)
    with PluginSource("own_clock_cam:grab_factory", size_px=(64, 48)) as src:
        got = frames(src, 3)
    t = [f.t_capture_s for f in got]
    assert all(v >= 100.0 and v == int(v) for v in t)  # the grabber's clock, not the loop's
    assert all(b > a for a, b in zip(t, t[1:], strict=False))
    assert all(b.seq > a.seq for a, b in zip(got, got[1:], strict=False))
