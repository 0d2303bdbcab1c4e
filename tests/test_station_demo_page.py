"""``stereotrack station --demo`` serves the station's page for its run (one command to see
the view): the address with its token on stderr, the page and its figures answering while the
demo runs, stdout the figures alone (--json stays one JSON object)."""

from __future__ import annotations

import importlib.util
import json
import os
import re
import subprocess
import sys
import time
import urllib.request
from pathlib import Path

import pytest

pytestmark = pytest.mark.skipif(any(importlib.util.find_spec(m) is None
                                    for m in ("zenoh", "jsonschema")),
                                reason="the remote extra is not installed")

SRC = Path(__file__).resolve().parents[1] / "src"


def test_the_demo_serves_the_page_and_keeps_json_clean():
    from stereotrack.remote.page_guard import TOKEN_HEADER

    env = {**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{os.environ.get('PYTHONPATH', '')}"}
    code = ("import sys; from stereotrack.cli.main import main; sys.exit(main(['station', "
            "'--demo', '--duration-s', '6', '--no-local', '--insecure', '--json', "
            "'--delay-ms', '20', '--jitter-ms', '0', '--loss', '0']))")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)
    try:
        url, said = None, []
        for line in proc.stderr:  # the address comes before the motion starts
            said.append(line)
            m = re.search(r"(http://127\.0\.0\.1:\d+/\?token=[\w-]+)", line)
            if m:
                url = m.group(1)
                break
        assert url is not None, "no page address on stderr: " + "".join(said)[-2000:]
        token = url.split("token=")[1]
        base = url.split("/?")[0]
        with urllib.request.urlopen(url, timeout=30) as r:
            assert b"station_picture.js" in r.read()
        figures = None
        for _ in range(200):  # until the cell's news reaches the page (the link is up)
            req = urllib.request.Request(base + "/figures.json", headers={TOKEN_HEADER: token})
            with urllib.request.urlopen(req, timeout=30) as r:
                figures = json.loads(r.read())
            if figures["status_age_ms"] is not None:
                break
            assert proc.poll() is None, "the demo ended before the page had news"
            time.sleep(0.1)
        assert figures is not None and figures["status_age_ms"] is not None
        assert figures["stale_after_s"] == 1.0 and figures["scene"] is not None
        out, err = proc.communicate(timeout=300)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 0, err[-2000:]
    report = json.loads(out)  # stdout: the figures alone
    assert report["setpoints"]["applied"] > 0
