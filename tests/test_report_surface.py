"""Report section 7 at the small size: the analytic surfaces, both shipped parts and the mesh
sphere against the analytic one, each with its figures and numbers, agreeing."""

from __future__ import annotations

from stereotrack.report import surface


def test_section_7_covers_the_parts_and_the_mesh_sphere(tmp_path) -> None:
    section = surface.run(tmp_path, "small")
    assert section.agrees, section.verdict
    assert [f.name for f in section.figures] == ["surface_task.png", "surface_parts.png",
                                                 "surface_mesh_sphere.png"]
    for fig in section.figures:
        assert fig.stat().st_size > 10_000
    parts = section.numbers["parts"]
    assert set(parts) == {"panel", "elbow"}
    for figures in parts.values():
        assert figures["commands_beyond_limits"] == 0
        assert figures["over_patch"]["normal_error_deg"]["max"] < 3.0
        assert figures["coverage"]["std"] < 0.15
    sphere = section.numbers["mesh_sphere"]
    assert sphere["analytic"]["normal_error_deg"]["max"] < 0.05
    assert sphere["mesh"]["normal_error_deg"]["rms"] < 1.0
    for name in ("panel", "elbow", "mesh", "analytic"):
        assert name in section.measured
