"""``stereotrack surface run``: the JSON's keys, a small simulated run that converges (normal
and stand-off errors small after the approach), bad input with one clear line."""

from __future__ import annotations

import json

import numpy as np
import pytest

from stereotrack.cli.main import main

SMALL = ["surface", "run", "--simulate", "--patch-mm", "100", "60", "--spacing-mm", "60",
         "--speed-mm-s", "200", "--json"]
KEYS = {"normal_error_deg", "standoff_error_mm", "speed_error_pct", "coverage", "cycle_us",
        "path_length_m", "duration_s", "over_patch", "clamped_cycles", "cycles_per_s"}


def test_small_run_on_the_panel_converges(capsys) -> None:
    assert main(SMALL) == 0
    out = json.loads(capsys.readouterr().out)
    assert KEYS <= set(out)
    for key in ("normal_error_deg", "standoff_error_mm", "speed_error_pct"):
        assert set(out[key]) == {"max", "rms"}
    assert set(out["coverage"]) == {"min", "max", "std"}
    assert set(out["cycle_us"]) == {"median", "p99"}
    assert out["normal_error_deg"]["max"] < 0.5
    assert out["standoff_error_mm"]["max"] < 1.0
    assert out["speed_error_pct"]["rms"] < 15.0
    assert 0.3 < out["coverage"]["min"] <= 1.0 <= out["coverage"]["max"] < 2.0
    assert out["path_length_m"] == pytest.approx(0.4, abs=0.1)


def test_the_paint_map_is_written(tmp_path, capsys) -> None:
    """``--png``: a colour map of the paint over the patch, its dots in the scale's colours."""
    import matplotlib.image

    png = tmp_path / "paint.png"
    assert main([*SMALL, "--png", str(png)]) == 0
    assert str(png) in capsys.readouterr().err
    img = matplotlib.image.imread(png)[..., :3]
    assert img.shape[0] > 300 and img.shape[1] > 500
    rgb = {tuple(c) for c in (255 * img.reshape(-1, 3)).astype(int)}
    # viridis' greens and blues (the dots, the colour bar), not only the axes' greys
    coloured = [c for c in rgb if max(c) - min(c) > 60]
    assert len(coloured) > 100, len(coloured)


@pytest.mark.parametrize(("extra", "message"), [
    (["--mesh", "/nonexistent/part.stl"], "not found"),
    (["--pose", "1", "0", "nan", "0", "0", "0"], "--pose"),
    (["--standoff-mm", "0"], "--standoff-mm"),
    (["--standoff-mm", "-5"], "--standoff-mm"),
    (["--spacing-mm", "nan"], "--spacing-mm"),
    (["--pose", "6", "0", "0.65", "0", "0", "0"], "reach"),
    (["--png", "map.jpg"], "--png"),
])
def test_bad_input_says_one_line(capsys, extra: list[str], message: str) -> None:
    assert main([*SMALL, *extra]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err and message in err[-1] and err[-1].startswith("stereotrack surface run: error")


def test_an_empty_mesh_and_no_simulate_are_refused(tmp_path, capsys) -> None:
    empty = tmp_path / "empty.obj"
    empty.write_text("v 0 0 0\n")
    assert main([*SMALL, "--mesh", str(empty)]) == 2
    assert "triangle" in capsys.readouterr().err
    assert main(["surface", "run"]) == 2
    assert "--simulate" in capsys.readouterr().err


def test_another_robot_from_its_urdf_paints_the_panel(capsys) -> None:
    """``--robot URDF`` with ``--simulate``: a UR5 (example-robot-data) holds the tool, the
    panel placed in its reach; without ``--q0-deg`` it is asked for, over RSI refused."""
    from other_arms import example_robot_data_urdf

    ur5 = example_robot_data_urdf("ur_description/urdf/ur5_robot.urdf")
    if ur5 is None:
        pytest.skip("example-robot-data is not installed (test extra)")
    ur = ["--robot", str(ur5), "--pose", "0.45", "0.1", "0.0", "0", "0", "0"]
    assert main([*SMALL, *ur, "--q0-deg", "0", "-90", "90", "-90", "-90", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["normal_error_deg"]["max"] < 0.5 and out["standoff_error_mm"]["max"] < 1.0
    assert out["commands_beyond_limits"] == 0
    assert main([*SMALL, *ur]) == 2
    assert "--q0-deg" in capsys.readouterr().err
    assert main(["surface", "run", "--emulated", "--robot", str(ur5)]) == 2
    assert "--robot" in capsys.readouterr().err


def test_the_run_is_recorded_and_reads_back(tmp_path, capsys) -> None:
    """``--record``: every sample of the run with its normal error and the path's fields, the
    printed figures and the paint in the metadata; a file already there is refused before the
    run."""
    pytest.importorskip("mcap")
    from stereotrack.recording.reader import read_recording

    path = tmp_path / "paint.mcap"
    assert main([*SMALL, "--record", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    rec = read_recording(path)
    assert rec.complete and rec.roles() == ["follower"]
    trace = rec.trace("follower")
    assert trace.t_s.size == out["cycles"] + 1 and np.all(np.diff(trace.t_s) > 0)
    on = np.array([m["on_path"] for m in trace.cycles])
    err = trace.pointing_error_deg[on & np.isfinite(trace.pointing_error_deg)]
    assert err.max() == pytest.approx(out["normal_error_deg"]["max"], rel=1e-6)
    stand = np.array([m["standoff_error_m"] for m in trace.cycles], dtype=float)[on]
    assert 1e3 * np.nanmax(np.abs(stand)) == pytest.approx(out["standoff_error_mm"]["max"],
                                                           rel=1e-6)
    assert rec.json_metadata("surface_summary")["coverage"] == out["coverage"]
    paint = rec.json_metadata("surface_paint")
    assert len(paint["thickness"]) == len(paint["vertices_world_m"]) == out["patch_vertices"]
    assert rec.metadata["run"]["command"] == "surface run"
    assert "/tf" in rec.messages or any(t.startswith("/tf") for t in rec.messages)
    assert main([*SMALL, "--record", str(path)]) == 2  # there already: refused
    assert "--record" in capsys.readouterr().err


def test_the_viewer_shows_the_part_its_paint_and_the_path(capsys, monkeypatch) -> None:
    """``--view``: the run played back, the part's mesh, one coloured point per patch vertex
    (the paint map's colours: thicker is yellower), the sprayed path's segments."""
    pytest.importorskip("viser", reason="the 'view' extra is not installed")
    import socket

    from stereotrack.view import part_scene

    shown = {}
    add = part_scene.add_part

    def spy(viewer, surface, patch, thickness, path):  # noqa: ANN001, ANN202
        shown.update(add(viewer, surface, patch, thickness, path), n=len(patch),
                     faces=len(surface.faces), thickness=thickness)
        return shown

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    monkeypatch.setattr(part_scene, "add_part", spy)
    assert main([*SMALL, "--view", "--no-browser", "--port", str(port),
                 "--view-seconds", "2"]) == 0
    assert f"http://127.0.0.1:{port}/" in capsys.readouterr().err
    assert {"/part", "/paint", "/path"} <= set(shown)
    colours = part_scene.paint_colours(shown["thickness"])
    assert colours.shape == (shown["n"], 3)
    order = np.argsort(shown["thickness"])  # viridis: red+green grow with the value
    rg = colours[order, 0].astype(int) + colours[order, 1]
    assert rg[-1] > rg[0]
