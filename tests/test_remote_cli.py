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
                "--duration-s", "--json"):
        assert opt in out


@pytest.mark.parametrize("argv", [
    ["station", "--demo", "--loss", "1.5"],
    ["station", "--demo", "--delay-ms", "nan"],
    ["station", "--demo", "--duration-s", "1"],
    ["station", "--demo", "--duration-s", "10", "--cut-s", "9", "5"],
    ["station", "--connect", "http://x"],
    ["station", "--connect", "udp/127.0.0.1:7447", "--port", "-1"],
    ["station", "--connect", "udp/127.0.0.1:7447", "--duration-s", "0"],
    ["station", "--demo", "--connect", "udp/127.0.0.1:7447"],
    ["cell", "run", "--remote", "udp/127.0.0.1:notaport", "--simulated"],
    ["cell", "run", "--remote", "127.0.0.1:7447", "--simulated"],
])
def test_bad_input_is_one_line_and_exit_2(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own checks: its usage line, then the error line
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "error" in err[-1] and len([x for x in err if "error" in x]) == 1
