"""``stereotrack surface run CELL --input``: the real follower's run, here against an emulated
KR C4 sending from loopback (``local``), a person's enabling input held by a test double: the
path runs while it is held, the figures come from what the server saw; a scripted input is
refused before any socket."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from surface_parts import Hand, elbow

import stereotrack as st
from stereotrack.cell import load_cell_file
from stereotrack.cell.dry_run import emulator_config
from stereotrack.cell.surface_robot import run_surface_robot
from stereotrack.rsi.emulation.workers import emulator_workers
from stereotrack.sim.surface_path_run import SurfacePathSettings


def test_the_real_run_follows_the_path_while_the_input_is_held() -> None:
    cell = load_cell_file(None)
    surface, path, patch = elbow()
    cfg = dataclasses.replace(emulator_config(cell.follower), timeout_packets=None)  # loaded CI
    with emulator_workers(1, "surface-robot-test") as (worker,):
        def start(address: tuple[str, int]) -> None:
            worker.start(cfg, address, 60.0, 0.0, cell.follower.model)

        run = run_surface_robot(cell, surface, path, patch, SurfacePathSettings(), Hand(),
                                local=True, listen=("127.0.0.1", 0), on_start=start,
                                first_datagram_s=30.0)
        report = worker.result(30.0)
    out = run.summary()
    assert out["failure"] is None and out["commands_beyond_limits"] == 0
    assert report.fault is None and report.stop_reason == "stop_requested"
    assert out["robot"]["datagrams"] > out["duration_s"] / 0.004 - 50
    assert out["over_patch"]["normal_error_deg"]["max"] < 9.0  # a loaded machine's late answers
    assert np.isfinite(out["mesh_query_us"]["median"]) and out["dead_man_stops"] == []


def test_a_scripted_input_is_refused_on_the_real_follower() -> None:
    surface, path, patch = elbow()
    with pytest.raises(st.InvalidInputError, match="human input"):
        run_surface_robot(load_cell_file(None), surface, path, patch, SurfacePathSettings(),
                          Hand(), input_kind="scripted")
