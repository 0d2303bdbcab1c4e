"""The report at a reduced size: every section runs, states a verdict, and agrees."""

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
        assert s.agrees, f"{s.title}: {s.verdict}"
        assert s.claim and s.measured and s.verdict
        for fig in s.figures:
            assert fig.exists() and fig.stat().st_size > 1000


def test_report_files(small_report) -> None:
    out, sections = small_report
    text = (out / "report.md").read_text()
    for s in sections:
        assert s.title in text
    assert "DISAGREES" not in text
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
