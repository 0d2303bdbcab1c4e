"""``stereotrack bench`` with a tiny size: it runs, prints the JSON fields, and the table."""

from __future__ import annotations

import json

from stereotrack.cli.main import main

FIELDS = ["step_us", "reference_step_us", "pink_step_us", "mink_step_us",
          "speedup_vs_reference", "speedup_vs_pink", "speedup_vs_mink", "sim_cycles_per_s",
          "batch_cycles_per_s", "help_startup_s", "safe_step_us", "switched_step_us",
          "reference_safe_step_us", "reference_switched_step_us", "mink_safe_step_us",
          "mink_safe_step_p99_us", "speedup_safe_vs_mink", "speedup_safe_vs_reference",
          "safe_pairs", "mink_safe_pairs", "vision_pair_ms", "vision_pairs", "vision_pair_cpu_ms",
          "vision_pair_size_px", "vision_pairs_accepted", "robot", "compiled_path"]


def test_bench_json_has_exactly_the_fields(capsys):
    assert main(["bench", "--json", "--calls", "40"]) == 0
    result = json.loads(capsys.readouterr().out)
    assert list(result) == FIELDS
    assert set(result["step_us"]) == {"median", "p99", "p999"}
    assert 0 < result["step_us"]["median"] <= result["step_us"]["p99"] <= result["step_us"]["p999"]
    for key in ("reference_step_us", "speedup_vs_reference", "sim_cycles_per_s",
                "batch_cycles_per_s", "help_startup_s"):
        assert result[key] > 0, key
    for peer in ("pink", "mink"):  # null exactly when the peer is not installed
        assert (result[f"{peer}_step_us"] is None) == (result[f"speedup_vs_{peer}"] is None)
    assert set(result["safe_step_us"]) == {"median", "p99", "p999"}
    assert set(result["switched_step_us"]) == {"median", "p99"}
    assert 0 < result["safe_step_us"]["median"] <= result["safe_step_us"]["p99"]
    assert result["speedup_safe_vs_reference"] > 0
    assert result["safe_pairs"] == 146
    assert (result["mink_safe_step_us"] is None) == (result["speedup_safe_vs_mink"] is None)
    assert (result["mink_safe_step_us"] is None) == (result["mink_step_us"] is None)
    # the marker measured per stereo pair at the simulated camera's size: finite, positive
    v = result["vision_pair_ms"]
    assert result["vision_pairs"] == 10 and result["vision_pair_size_px"] == [640, 480]
    assert 0 < v["median"] <= v["p99"] < 1e4 and result["vision_pair_cpu_ms"] > 0
    assert result["vision_pairs_accepted"] == 10


def test_bench_prints_a_table(capsys):
    assert main(["bench", "--calls", "20"]) == 0
    out = capsys.readouterr().out
    for word in ("fast", "reference", "pink", "mink", "speed-up", "simulator", "batch", "--help",
                 "collision-avoiding cycle", "switched (compiled)", "mink (collision)",
                 "marker measurement per stereo pair"):
        assert word in out


def test_bench_refuses_a_useless_size(capsys):
    assert main(["bench", "--calls", "3"]) == 2
    assert "--calls" in capsys.readouterr().err
