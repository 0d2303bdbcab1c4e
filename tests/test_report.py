"""The report at a reduced size: every section runs, states a verdict, and agrees (or, when a
peer is not installed, says "skipped", never "agrees")."""

from __future__ import annotations

import json

import pytest

from stereotrack.cli.main import main
from stereotrack.report import SECTIONS, build_report


@pytest.fixture(scope="module")
def small_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return out, build_report(out, "small")


def test_every_section_runs_and_agrees(small_report) -> None:
    out, sections = small_report
    assert len(sections) == len(SECTIONS)
    for s in sections:
        if s.skipped:  # mink not installed (CI): skipped, never agrees
            assert not s.agrees and "not installed" in s.verdict and s.mark == "skipped"
        else:
            assert s.agrees, f"{s.title}: {s.verdict}"
        assert s.claim and s.measured and s.verdict
        for fig in s.figures:
            assert fig.exists() and fig.stat().st_size > 1000


def test_report_files(small_report) -> None:
    out, sections = small_report
    numbers = [int(s.title.split(".")[0]) for s in sections]
    assert numbers == sorted(numbers)  # "10." after "9."
    text = (out / "report.md").read_text()
    for s in sections:
        assert s.title in text
    assert "DISAGREES" not in text
    for s in sections:
        assert f"| {s.title} | {s.mark} |" in text
    numbers = json.loads((out / "report.json").read_text())
    assert set(numbers) == {s.title for s in sections}


def test_tracking_section_numbers(small_report) -> None:
    _, sections = small_report
    tracking = next(s for s in sections if s.title.startswith("2."))
    assert tracking.numbers["ratio_max"] >= 20.0
    assert tracking.numbers["ratio_rms"] >= 20.0


def test_report_cli_rejects_unknown_section(capsys) -> None:
    assert main(["report", "--only", "nope", "--out", "/tmp/never"]) == 2
    assert "unknown report section" in capsys.readouterr().err


def test_report_cli_says_skipped_and_exits_3_for_a_skipped_section(tmp_path, capsys,
                                                                   monkeypatch) -> None:
    from stereotrack.report import mink_compare

    monkeypatch.setattr(mink_compare, "mink_missing", lambda: ["mink"])
    assert main(["report", "--small", "--only", "mink_compare", "--out", str(tmp_path)]) == 3
    out = capsys.readouterr().out
    assert "skipped   8. Against mink's LookAtTask" in out and "agrees " not in out
    assert "0 agree, 0 disagree, 1 skipped" in out
    text = (tmp_path / "report.md").read_text()
    assert "| 8. Against mink's LookAtTask | skipped |" in text
    assert "**Verdict: skipped.**" in text


def test_report_with_another_robot_runs_the_generic_sections_and_skips_the_rest(
        tmp_path, capsys) -> None:
    """--robot: the Monte Carlo section runs on that arm; the paper-cell sections are skipped."""
    from importlib import resources

    urdf = resources.files("stereotrack") / "robots" / "kr16_2.urdf"
    with resources.as_file(urdf) as path:  # the KR 16-2 again, as a URDF file: another robot
        code = main(["report", "--small", "--only", "monte_carlo", "approach", "--robot",
                     str(path), "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 3, out
    assert "agrees    3. Global behaviour" in out and "skipped   approach" in out
