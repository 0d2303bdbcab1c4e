"""The Makefile's install (used by `make demo` and `make test`) installs every extra that a
command in the guides (README.md, docs/*.md) needs, and a missing extra's error names the exact
install command."""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

from stereotrack.extra_install import extra_requirements, install_command

ROOT = Path(__file__).resolve().parents[1]

NEEDS: dict[str, re.Pattern[str]] = {
    "teleop": re.compile(r"--input[ =]gamepad"),
    "view": re.compile(r"--view\b|stereotrack view\b"),
    "record": re.compile(r"--record\b|stereotrack (inspect|replay)\b"),
    "calibrate": re.compile(r"stereotrack cell calibrate\b"),
    "remote": re.compile(r"--remote\b|stereotrack station\b"),
    "bench": re.compile(r"stereotrack bench\b"),
    "study": re.compile(r"stereotrack study\b"),
    "ros2": re.compile(r"--ros2\b"),
}
"""Extra -> what in a guide's command line needs it."""

ON_REQUEST = {"bench"}
"""Extras the Makefile leaves out on purpose: the commands run without them and print their
peer rows as missing, and README.md says how to add them (``make demo EXTRAS=...,bench``)."""


def makefile_extras() -> set[str]:
    text = (ROOT / "Makefile").read_text(encoding="utf-8")
    found = re.search(r"^EXTRAS \?= (\S+)$", text, re.MULTILINE)
    assert found is not None, "the Makefile has no EXTRAS line"
    assert "-e '.[$(EXTRAS)]'" in text, "the install line does not install $(EXTRAS)"
    return set(found.group(1).split(","))


def guide_lines() -> list[tuple[str, str]]:
    out = []
    for path in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        out += [(path.name, line) for line in path.read_text(encoding="utf-8").splitlines()
                if "stereotrack " in line or "--input" in line]
    return out


@pytest.mark.parametrize("extra", sorted(NEEDS))
def test_every_extra_a_guide_uses_is_installed_by_make(extra):
    users = [(name, line) for name, line in guide_lines() if NEEDS[extra].search(line)]
    assert users, f"no guide uses the extra {extra!r}: the pattern is stale"
    if extra in ON_REQUEST:
        readme = (ROOT / "README.md").read_text(encoding="utf-8")
        assert f",{extra}`" in readme and extra not in makefile_extras()
    else:
        assert extra in makefile_extras(), f"{users[0]} needs the extra {extra!r}"


def test_every_extra_of_pyproject_is_accounted_for():
    text = (ROOT / "pyproject.toml").read_text(encoding="utf-8")
    section = text.split("[project.optional-dependencies]", 1)[1].split("\n[", 1)[0]
    declared = set(re.findall(r"^(\w+) = \[", section, re.MULTILINE))
    assert declared == makefile_extras() | ON_REQUEST


def test_the_install_command_names_this_interpreter_and_the_extras_packages():
    if not extra_requirements("teleop"):
        pytest.skip("stereotrack's metadata is not installed")
    assert install_command("teleop") == f"{sys.executable} -m pip install 'pygame>=2.5'"


def test_a_missing_gamepad_package_names_the_install_command(monkeypatch, capsys):
    from stereotrack.cli import main

    monkeypatch.setitem(sys.modules, "pygame", None)  # import pygame -> ImportError
    assert main(["cell", "run", "--input", "gamepad"]) == 2
    err = capsys.readouterr().err
    assert "the extra 'teleop'" in err and install_command("teleop") in err
    assert "Traceback" not in err
