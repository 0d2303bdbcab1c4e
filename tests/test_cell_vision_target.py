"""``cell check --target vision|fused`` and ``cell run --target``: the follower's target from the
marker its emulated camera measures (rendered from the robots' measured joints in a process of
its own), alone or fused with the leader's joints; refused on a real cell without a camera.

The dry runs are in one process on simulated time: the camera's process is awaited for each
capture's result (they wait for its messages, never for wall time)."""

from __future__ import annotations

import json
import math

import pytest

from stereotrack.cli.main import main


@pytest.mark.parametrize("target", ["vision", "fused"])
def test_cell_check_with_an_image_target_in_process(target, capsys):
    assert main(["cell", "check", "--in-process", "--duration-s", "5", "--target", target,
                 "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["target"] == target
    assert set(out["pointing_error_deg"]) == {target}  # one run: the image target's
    pe = out["pointing_error_deg"][target]
    assert 0.0 < pe["rms"] <= pe["max"] < 2.0
    v = out["vision"][target]
    # 4.7 s of captures every 36 ms (30 fps on the 4 ms cycle), each awaited: ~130
    assert v["images"] > 100 and v["measured"] >= v["images"] - 2 and v["dropped"] == 0
    assert v["accepted"] + v["rejected"] == v["measured"] and v["rejected"] <= 0.1 * v["measured"]
    assert sum(v["rejections"].values()) == v["rejected"] and v["camera_failed"] is None
    lat = v["latency_ms"]
    assert v["latency_clock"] == "simulated" and lat["count"] == v["accepted"]
    assert 60.0 <= lat["median"] <= lat["p99"] <= 64.0 + 1e-6  # 60 ms, to the next cycle
    for key in ("measure_ms", "render_ms"):
        assert math.isfinite(v[key]["median"]) and 0 < v[key]["median"] <= v[key]["p99"]
    assert v["image_error_deg"]["max"] < 2.0 and v["kinematic_error_deg"]["max"] < 2.0
    # every verdict names its cause; the image run's own among them
    assert all(out["checks"].values()) and all(out["causes"][k] for k in out["checks"])
    name = next(k for k in out["checks"] if k.startswith(f"{target} run: the camera"))
    assert f"{v['accepted']} of {v['measured']} measured images accepted" in out["causes"][name]
    assert out["dead_man"] is not None  # the image run's dead-man stop


def test_cell_check_text_names_the_target_and_the_image_counts(capsys):
    assert main(["cell", "check", "--in-process", "--duration-s", "5", "--target",
                 "vision"]) == 0
    text = capsys.readouterr().out
    assert "target vision" in text.splitlines()[0]
    assert "images captured" in text and "capture to estimate median / p99" in text
    verdicts = [line for line in text.splitlines() if line.startswith("[")]
    assert len(verdicts) == 9 and all(": " in line.split("] ", 1)[1] for line in verdicts)


@pytest.mark.parametrize("extra", [[], ["--remote", "udp/127.0.0.1:7447", "--insecure"]])
def test_cell_run_with_an_image_target_and_no_camera_is_refused(extra, capsys):
    assert main(["cell", "run", "--target", "vision", "--duration-s", "1", *extra]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--target" in err and "camera" in err


def test_the_simulated_cell_paced_with_the_emulated_camera():
    """The remote link's simulated cell (``cell run --remote --simulated --target fused``)
    paced on the wall clock, its scripted operator for the station: the images reach the
    target (counted from the camera process's results)."""
    import threading

    from stereotrack.cell import default_cell_file
    from stereotrack.cell.dry_run import figures, scripted_operator
    from stereotrack.remote.sim_cell import SimulatedCell

    cell = default_cell_file()
    sim = SimulatedCell(cell, scripted_operator(cell, 10.0), "fused")
    try:
        sim.run_paced(3.0, threading.Event())
    finally:
        sim.sessions.follower.source.close()
    fig = figures(cell, sim.sessions, sim.estimate, "krc4", sim.follower.report(),
                  sim.leader.report(), None, sim.cycles * sim.period_s)
    v = fig.vision
    assert v is not None and v["target"] == "fused" and v["camera_failed"] is None
    assert v["images"] > 10 and v["accepted"] >= 1 and v["latency_clock"] == "wall"
    assert math.isfinite(fig.pointing_max_deg) and fig.pointing_max_deg < 5.0


def test_cell_run_remote_simulated_takes_the_image_target(monkeypatch, capsys):
    calls = []
    monkeypatch.setattr("stereotrack.remote.cell_side.run_remote_cell",
                        lambda cell, endpoint, **kw: calls.append(kw) or {})
    assert main(["cell", "run", "--remote", "udp/127.0.0.1:7447", "--insecure", "--simulated",
                 "--target", "fused"]) == 0
    assert [(c["simulated"], c["target"]) for c in calls] == [(True, "fused")]


def test_cell_check_refuses_an_unknown_target(capsys):
    with pytest.raises(SystemExit):
        main(["cell", "check", "--target", "camera"])
    assert "--target" in capsys.readouterr().err


def free_port():
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_cell_run_local_with_the_emulated_camera():
    """``cell run --local --target vision`` against two emulated controllers: the images
    reach the follower's target (counted from the run's messages: the captures measured and
    accepted), and the summary says which target and how many were refused."""
    import dataclasses
    from importlib import resources

    from stereotrack.cell.cell_file import parse_cell_file
    from stereotrack.cell.dry_run import emulator_config
    from stereotrack.cell.run import run_cell
    from stereotrack.rsi.emulation.workers import emulator_workers

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    pf, pl = free_port(), free_port()
    text = (text.replace('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"')
            .replace("port = 49152", f"port = {pf}").replace("port = 49153", f"port = {pl}"))
    cell = parse_cell_file(text)
    # no RSI timeout in the emulated robots (a loaded machine's late answers are not the
    # subject); they run until the server's Stop, or 20 s (a Stop answer that came too late)
    with emulator_workers(2, "test-cell-run-vision") as (wf, wl):
        def start():
            wl.start(dataclasses.replace(emulator_config(cell.leader), ipoc_start=7_000_000,
                                         timeout_packets=None), ("127.0.0.1", pl), 20.0)
            wf.start(dataclasses.replace(emulator_config(cell.follower), timeout_packets=None),
                     ("127.0.0.1", pf), 20.0, 0.002)

        summary = run_cell(cell, input_kind="scripted", duration_s=4.0, local=True,
                           on_start=start, scripted_leader_no_operator=True, target="vision")
        f, lead = wf.result(60.0), wl.result(60.0)
    assert f.fault is None and lead.fault is None
    js = summary.to_dict()
    assert js["target"] == "vision" and summary.failure() is None
    v = js["vision"]
    assert v["camera_failed"] is None and v["images"] > 10 and v["measured"] >= 1
    assert v["accepted"] >= 1 and v["rejected"] == sum(v["rejections"].values())
    assert v["latency_clock"] == "wall" and v["latency_ms"]["count"] == v["accepted"]
    assert 0 < v["latency_ms"]["median"] <= v["latency_ms"]["p99"]
    assert "images captured" in summary.format_text()


def test_the_camera_process_never_blocks_and_its_end_is_a_stale_target_not_a_crash():
    """Captures handed over while one is measured: the newest waits, an older waiting one is
    dropped (counted); the process killed: ``failed`` says so, results come back empty and
    submit still returns (the follower's target goes stale: the watchdog holds it)."""
    import time

    import numpy as np

    from stereotrack.cell import default_cell_file
    from stereotrack.cell.assemble import emulated_camera

    cell = default_cell_file()
    cam = emulated_camera(cell)
    try:
        leader = cell.leader_robot()
        follower = cell.follower_robot()
        camera = follower.camera_pose(np.radians(cell.follower.start_deg))
        tool0 = leader.camera_pose(np.radians(cell.leader.start_deg))
        t0 = time.perf_counter()
        for k in range(3):  # one measured, one waiting (replacing the one before it)
            cam.submit(0.1 * k, camera, tool0)
        assert time.perf_counter() - t0 < 0.05 and cam.dropped == 1
        got = []
        for _ in range(2):  # the first, then the waiting one: 2 messages from the process
            cam.wait()
            got += cam.results()
        assert [r.world.t_capture_s for r in got] == [0.0, 0.2]
        assert all(r.world.measurement.ok for r in got)
        assert got[0].measure_s > 0 and got[0].render_s > 0
        cam._proc.kill()
        cam._proc.join(10.0)
        cam.submit(0.3, camera, tool0)
        cam.wait(1.0)
        assert cam.results() == [] and cam.failed is not None
        cam.submit(0.4, camera, tool0)  # still returns
    finally:
        cam.close()


def _small_camera_cell_text(pf: int, pl: int) -> str:
    """The shipped cell file on loopback ports with its camera at 640x480 (the same field of
    view): a plug-in camera renders that fast."""
    from importlib import resources

    text = resources.files("stereotrack.cell").joinpath("cells/paper_lab.toml").read_text()
    for old, new in (("width_px = 1920", "width_px = 640"), ("height_px = 1440", "height_px = 480"),
                     ("fx_px = 2058.7", "fx_px = 686.23"), ("fy_px = 2058.7", "fy_px = 686.23"),
                     ("cx_px = 959.5", "cx_px = 319.5"), ("cy_px = 719.5", "cy_px = 239.5"),
                     ('server_ip = "192.168.1.1"', 'server_ip = "127.0.0.1"'),
                     ("port = 49152", f"port = {pf}"), ("port = 49153", f"port = {pl}")):
        assert old in text, old
        text = text.replace(old, new)
    return text


def test_cell_run_with_a_camera_source_measures_its_frames(monkeypatch):
    """``cell run --target vision --camera MODULE:FACTORY``: a plug-in camera (the marker drawn
    2 m ahead of the rig in every frame, at the cell file's 640x480) against two emulated
    controllers: its frames are placed at the follower's recorded poses and measured in their
    own thread; the target the follower gets is that point (counted from the frames measured
    and accepted, not from wall time)."""
    import dataclasses
    import sys
    import time
    import types

    import numpy as np

    from stereotrack.cell.cell_file import parse_cell_file
    from stereotrack.cell.dry_run import emulator_config
    from stereotrack.cell.run import run_cell
    from stereotrack.cli.cell import _camera_feed
    from stereotrack.rsi.emulation.workers import emulator_workers
    from stereotrack.video.rig import CameraRig
    from stereotrack.vision import MarkerPairRenderer

    pf, pl = free_port(), free_port()
    cell = parse_cell_file(_small_camera_cell_text(pf, pl))
    rig = CameraRig.from_cell(cell)
    T = np.diag([1.0, -1.0, -1.0, 1.0])  # the marker's face toward the rig, 2 m ahead
    T[2, 3] = 2.0

    def make(size_px, eyes, fps):
        assert tuple(size_px) == rig.size_px and eyes == 2
        renderer = MarkerPairRenderer(rig, cell.marker, seed=3)

        def grab():
            time.sleep(1.0 / fps)
            return list(renderer.render([T], corner_noise_px=0.2).eyes)
        return grab

    plugin = types.ModuleType("vision_cam_plugin")
    plugin.make = make
    monkeypatch.setitem(sys.modules, "vision_cam_plugin", plugin)
    camera = _camera_feed("vision_cam_plugin:make", cell)
    # the emulated robots end on the server's Stop, or after 20 s: with the plug-in's drawing
    # and the measuring in this process, the GIL is busy and a Stop answer can come too late
    # for a robot (it then keeps sending to a server that is gone)
    with emulator_workers(2, "test-cell-run-camera") as (wf, wl):
        def start():
            wl.start(dataclasses.replace(emulator_config(cell.leader), ipoc_start=7_000_000,
                                         timeout_packets=None), ("127.0.0.1", pl), 20.0)
            wf.start(dataclasses.replace(emulator_config(cell.follower), timeout_packets=None),
                     ("127.0.0.1", pf), 20.0, 0.002)

        summary = run_cell(cell, input_kind="scripted", duration_s=4.0, local=True,
                           on_start=start, scripted_leader_no_operator=True, target="vision",
                           camera=camera)
        f = wf.result(60.0)
        wl.result(60.0)
    assert f.fault is None and summary.failure() is None
    v = summary.to_dict()["vision"]
    assert v["camera_failed"] is None and v["images"] >= 5 and v["measured"] >= 5
    assert v["accepted"] >= 5 and v["latency_clock"] == "wall"
    assert 0 < v["latency_ms"]["median"] <= v["latency_ms"]["p99"]
    assert v["latency_after_render_ms"] == v["latency_ms"] and v["render_ms"] is None
    assert 0 < v["measure_ms"]["median"] <= v["measure_ms"]["p99"]
    # the picture shows the tracked point (the target point, off the marker's centre) where
    # the plug-in drew it: theta_image = atan2(|p_xy|, p_z), p = T p_marker_point
    from stereotrack.vision import tracked_point_in_marker_m

    p = T[:3, :3] @ tracked_point_in_marker_m(cell.marker, cell.target_point_m) + T[:3, 3]
    theta = math.degrees(math.atan2(math.hypot(p[0], p[1]), p[2]))
    assert abs(v["image_error_deg"]["max"] - theta) < 0.3
    assert camera.no_pose >= 0 and camera._stop.is_set()  # closed with the run


def test_cell_run_camera_needs_an_image_target_and_a_real_source(capsys):
    assert main(["cell", "run", "--camera", "0"]) == 2
    assert "--camera" in capsys.readouterr().err
    assert main(["cell", "run", "--target", "vision", "--camera", "/no/such/camera.avi"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--camera" in err
