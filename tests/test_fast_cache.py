"""The compiled path's on-disk cache: a later process loads instead of compiling, a first compile
says so, and a change to any source of the package drops every stale entry."""

from __future__ import annotations

import logging
import subprocess
import sys

import numba

from stereotrack import load_robot, make_task
from stereotrack.fast import FastPointingController, compile_cache

_CHILD = """
import logging, sys
logging.basicConfig(level=logging.INFO, stream=sys.stderr)
from stereotrack import load_robot, make_task
from stereotrack.fast import FastPointingController
FastPointingController(load_robot("kr16_2"), make_task("stereographic"))
"""


def test_a_second_process_loads_the_compiled_cycle():
    FastPointingController(load_robot("kr16_2"), make_task("stereographic"))  # cache written
    child = subprocess.run([sys.executable, "-c", _CHILD], capture_output=True, text=True,
                           check=True, timeout=300)
    assert "loaded fast control cycle" in child.stderr
    assert "compiling" not in child.stderr


def test_warm_says_when_it_compiles(caplog):
    dispatcher = numba.njit(lambda x: x + 1.0)  # no cache entry
    with caplog.at_level(logging.INFO, logger="stereotrack.fast.compile_cache"):
        compile_cache.warm(dispatcher, (1.0,), "test kernel")
        compile_cache.warm(dispatcher, (1.0,), "test kernel")  # compiled: silent
    messages = [r.getMessage() for r in caplog.records]
    assert sum("compiling the test kernel" in m for m in messages) == 1
    assert sum(m.startswith("compiled test kernel") for m in messages) == 1


def test_changed_sources_drop_the_package_entries(tmp_path, monkeypatch):
    names = ["cycle.control_cycle-76.py311.nbi", "cycle.control_cycle-76.py311.1.nbc",
             "kinematics.camera_state_into-45.py311.nbi", "elsewhere.f-1.py311.nbi"]
    for name in names:
        (tmp_path / name).write_bytes(b"")
    (tmp_path / compile_cache._STAMP_NAME).write_text("an older digest\n")
    monkeypatch.setattr(compile_cache, "cache_dirs", lambda: [str(tmp_path)])
    monkeypatch.setitem(compile_cache._state, "prepared", False)
    compile_cache.prepare()
    assert sorted(p.name for p in tmp_path.glob("*.nb?")) == ["elsewhere.f-1.py311.nbi"]
    digest = (tmp_path / compile_cache._STAMP_NAME).read_text().strip()
    assert digest == compile_cache._sources_digest()
    (tmp_path / names[0]).write_bytes(b"")  # same sources now: entries are kept
    monkeypatch.setitem(compile_cache._state, "prepared", False)
    compile_cache.prepare()
    assert (tmp_path / names[0]).exists()
