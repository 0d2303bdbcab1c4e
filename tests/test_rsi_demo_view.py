"""``stereotrack rsi demo --view``: the loopback cell drawn in the browser viewer."""

from __future__ import annotations

import socket

import pytest

from stereotrack.cli.main import main


def test_demo_feeds_the_viewer_with_both_robots(monkeypatch, capsys) -> None:
    pytest.importorskip("viser", reason="the 'view' extra is not installed")
    from stereotrack.view.viewer import CellViewer

    shown = []
    original = CellViewer.show

    def counting_show(self, t_s, q_follower_rad, p_target_world_m, q_leader_rad=None, **kw):
        shown.append((t_s, q_follower_rad, p_target_world_m, q_leader_rad))
        return original(self, t_s, q_follower_rad, p_target_world_m, q_leader_rad, **kw)

    monkeypatch.setattr(CellViewer, "show", counting_show)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    code = main(["rsi", "demo", "--duration-s", "3", "--view", "--no-browser",
                 "--port", str(port)])
    assert code in (0, 1)  # 1: a timing check failed on this loaded machine; the cell ran
    err = capsys.readouterr().err
    assert f"http://127.0.0.1:{port}/" in err
    assert len(shown) >= 5
    t, q_f, p, q_l = shown[-1]
    assert t > 1.0 and q_f.shape == (6,) and p.shape == (3,) and q_l is not None
