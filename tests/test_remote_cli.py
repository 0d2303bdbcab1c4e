"""``stereotrack station`` and ``cell run --remote``: help, and bad input as one line and exit
status 2 (the runs themselves are tests/test_remote_chain.py's and the CLI's)."""

from __future__ import annotations

import pytest

from stereotrack.cli.main import main


def test_station_help_lists_the_demo_options(capsys):
    with pytest.raises(SystemExit) as e:
        main(["station", "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    for opt in ("--demo", "--connect", "--port", "--delay-ms", "--jitter-ms", "--loss", "--cut-s",
                "--duration-s", "--json", "--keys", "--insecure", "--rate-mbit-s", "--video",
                "--video-size"):
        assert opt in out
    assert "no authentication, no encryption" in " ".join(out.split())


def test_cell_keys_writes_the_ca_the_cell_and_a_station(tmp_path, capsys):
    import os
    import stat

    pytest.importorskip("cryptography")
    d = tmp_path / "keys"
    assert main(["cell", "keys", "--out", str(d)]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[:3] == [str(d / n) for n in ("ca.crt", "cell.crt", "cell.key")]
    assert out[-1].startswith("valid 36")
    assert main(["cell", "keys", "--out", str(d), "--station", "op1"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[1] == str(d / "stations" / "op1" / "station.crt")
    assert stat.S_IMODE(os.stat(d / "stations" / "op1" / "station.key").st_mode) == 0o600
    assert main(["cell", "keys", "--out", str(d)]) == 2  # a second CA only with --force
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [
    ["station", "--demo", "--loss", "1.5"],
    ["station", "--demo", "--delay-ms", "nan"],
    ["station", "--demo", "--duration-s", "1"],
    ["station", "--demo", "--duration-s", "10", "--cut-s", "9", "5"],
    ["station", "--demo", "--video", "synthetic", "--video-size", "1281x720"],
    ["station", "--demo", "--video", "synthetic", "--video-size", "big"],
    ["station", "--demo", "--rate-mbit-s", "0"],
    ["cell", "run", "--video", "synthetic", "--local"],
    ["station", "--connect", "http://x"],
    ["station", "--connect", "udp/127.0.0.1:7447", "--port", "-1"],
    ["station", "--connect", "udp/127.0.0.1:7447", "--duration-s", "0"],
    ["station", "--demo", "--connect", "udp/127.0.0.1:7447"],
    ["cell", "run", "--remote", "udp/127.0.0.1:notaport", "--simulated"],
    ["cell", "run", "--remote", "127.0.0.1:7447", "--simulated"],
    # security: no keys, keys and --insecure, a plain endpoint with keys, keys for the demo
    ["cell", "run", "--remote", "quic/127.0.0.1:7447", "--simulated"],
    ["cell", "run", "--remote", "udp/127.0.0.1:7447", "--simulated", "--keys", "/nonexistent"],
    ["cell", "run", "--remote", "udp/127.0.0.1:7447", "--simulated", "--insecure", "--keys",
     "/nonexistent"],
    ["station", "--connect", "quic/127.0.0.1:7447"],
    ["station", "--connect", "quic/127.0.0.1:7447", "--keys", "/nonexistent"],
    ["station", "--demo", "--keys", "/nonexistent"],
    ["cell", "keys", "--out", "/nonexistent/x", "--station", "op1"],
    ["cell", "keys", "--out", "/tmp", "--station", "bad name"],
])
def test_bad_input_is_one_line_and_exit_2(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own checks: its usage line, then the error line
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "error" in err[-1] and len([x for x in err if "error" in x]) == 1
