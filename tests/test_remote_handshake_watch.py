"""Refused handshakes counted and logged once per reason: Zenoh's log lines read (canned ones),
and over real sessions on loopback, in a process of its own (the watch moves its standard
output): a peer with no certificate, one of another CA and an expired one refused at the
handshake, each reason counted and logged once, nothing of Zenoh's log on standard output."""

from __future__ import annotations

import datetime as dt
import importlib.util
import json
import logging
import subprocess
import sys

import pytest

from stereotrack.remote.handshake_watch import HandshakeWatch

CELL = "paper-lab"
LINE = ('\x1b[2m2026-12-22T03:44:43Z\x1b[0m \x1b[33m WARN\x1b[0m acc-0 ThreadId(05) '
        '\x1b[2mzenoh_link_commons::quic::unicast\x1b[0m: QUIC acceptor failed: ConnectionClosed('
        'ConnectionClose { error_code: Code::crypto(30), frame_type: None, reason: b"invalid '
        'peer certificate: {}" }}) at unicast.rs:686. Hint: increase the system open file limit.')


def test_refusals_are_counted_by_reason_and_logged_once(caplog):
    w = HandshakeWatch()
    with caplog.at_level(logging.WARNING):
        for reason in ("UnknownIssuer", "UnknownIssuer", "certificate expired: verification "
                       "time 17 (UNIX), but certificate is not valid after 16 (1 seconds ago)",
                       "UnknownIssuer", "certificate expired: verification time 18 (UNIX), "
                       "but certificate is not valid after 16 (2 seconds ago)"):
            assert w.see_line(LINE.replace("{}", reason).replace("}}", "}"))
        assert not w.see_line("INFO zenoh: Zenoh can be reached at: quic/127.0.0.1:7447")
    assert w.snapshot() == {"UnknownIssuer": 3, "certificate expired": 2} and w.total() == 5
    lines = [r.getMessage() for r in caplog.records]
    assert len(lines) == 2 and "UnknownIssuer" in lines[0] and "expired" in lines[1]


_SCRIPT = r"""
import json, sys, time
from pathlib import Path
from stereotrack.remote.handshake_watch import watch_handshakes
from stereotrack.remote.link_security import LinkSecurity, cell_security
from stereotrack.remote.peer_watch import PeerWatch
from stereotrack.remote.pki import cell_cn, station_key_files
from stereotrack.remote.session import open_session
import zenoh

cell_name, d, other, port = sys.argv[1], Path(sys.argv[2]), Path(sys.argv[3]), sys.argv[4]
endpoint = f"quic/127.0.0.1:{port}"
sec = cell_security(cell_name, d)
cell = open_session(listen=(endpoint,), security=sec)
watch = PeerWatch(cell, sec.peer_cns, sec.revoked_cns, watch_handshakes())

def raw(security):
    cfg = zenoh.Config()
    for path, value in (("mode", '"peer"'), ("scouting/multicast/enabled", "false"),
                        ("scouting/gossip/enabled", "false"), ("listen/endpoints", "[]"),
                        ("connect/endpoints", json.dumps([endpoint + "?rel=0"])),
                        ("connect/timeout_ms", "0"), ("connect/exit_on_failure", "false")):
        cfg.insert_json5(path, value)
    if security is not None:
        for path, value in security.config_items().items():
            cfg.insert_json5(path, value)
    return zenoh.open(cfg)

rogues = [raw(None)] + [raw(LinkSecurity("station", cell_name, station_key_files(p),
                                         (cell_cn(cell_name),)))
                        for p in (other / "stations/op1", d / "stations/late")]
t0 = time.perf_counter()
while len(watch.figures()["handshakes_refused"]) < 3 and time.perf_counter() - t0 < 90:
    time.sleep(0.05)
print(json.dumps(watch.figures()))
for r in rogues:
    r.close()
cell.close()
"""


@pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("zenoh", "jsonschema", "cryptography")),
    reason="the remote extra is not installed")
def test_rogue_handshakes_are_counted_and_logged_once(tmp_path):
    import socket

    from stereotrack.remote.pki import make_cell_keys, make_station_keys

    d, other = tmp_path / "keys", tmp_path / "other"
    make_cell_keys(CELL, d)
    make_station_keys(CELL, d, "late", days=30,
                      not_before=dt.datetime.now(dt.UTC) - dt.timedelta(days=40))
    make_cell_keys(CELL, other)
    make_station_keys(CELL, other, "op1")
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    run = subprocess.run([sys.executable, "-c", _SCRIPT, CELL, str(d), str(other), str(port)],
                         capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    figures = json.loads(run.stdout)  # standard output holds the figures alone
    refused = figures["handshakes_refused"]
    assert len(refused) == 3 and {"UnknownIssuer", "certificate expired"} <= set(refused), refused
    assert figures["admitted"] == figures["refused"] == 0
    logged = [ln for ln in run.stderr.splitlines() if "handshake refused" in ln]
    assert len(logged) == 3 and all(any(r in ln for ln in logged) for r in refused), run.stderr
