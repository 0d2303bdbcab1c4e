"""Figures as standard JSON: a figure of nothing is null, never NaN."""

from __future__ import annotations


def test_json_figures_are_standard_json() -> None:
    import json
    import math

    from stereotrack.json_figures import dumps

    text = dumps({"p99_us": math.nan, "max": [1.0, math.inf], "n": 3})
    assert json.loads(text) == {"p99_us": None, "max": [1.0, None], "n": 3}
    assert "NaN" not in text and "Infinity" not in text
