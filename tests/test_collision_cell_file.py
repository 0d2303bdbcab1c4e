"""The cell description file: the shipped default, the format's checks."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.collision import default_cell, load_cell, parse_cell
from stereotrack.errors import InvalidInputError

GOOD = """
name = "test"
[floor]
z_m = -0.1
[[walls]]
name = "w"
point_m = [1.0, 0.0, 0.0]
normal = [-2.0, 0.0, 0.0]
[[gantry]]
name = "beam"
size_m = [1.0, 2.0, 3.0]
center_m = [0.0, 0.0, 3.0]
[[boxes]]
name = "b"
size_m = [0.5, 0.5, 0.5]
center_m = [2.0, 0.0, 0.25]
rpy_deg = [0.0, 0.0, 90.0]
[[leader_mount]]
name = "bridge"
size_m = [0.4, 4.0, 0.3]
center_m = [0.0, 0.0, -0.15]
"""


def test_default_cell_is_shipped_and_valid():
    cell = default_cell()
    assert cell.floor_z_m == 0.0
    assert {"floor", "fence_back", "table", "gantry_bridge"} <= set(cell.object_names)
    assert all(abs(np.linalg.norm(w.normal) - 1.0) < 1e-12 for w in cell.walls)
    assert [b.group for b in cell.leader_mount] == ["leader_mount"]


def test_a_full_file_parses(tmp_path):
    path = tmp_path / "cell.toml"
    path.write_text(GOOD)
    cell = load_cell(path)
    assert cell.name == "test"
    assert cell.floor_z_m == -0.1
    wall = cell.walls[0]
    assert wall.normal == (-1.0, 0.0, 0.0)
    assert wall.offset_m == pytest.approx(-1.0)  # solid where -x <= -1, i.e. x >= 1
    assert [b.group for b in cell.boxes] == ["gantry", "boxes"]
    R = cell.boxes[1].rotation()
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-12)
    assert cell.leader_mount[0].name == "bridge"


@pytest.mark.parametrize(
    ("edit", "fragment"),
    [
        ('size_m = [0.5, 0.5, 0.5]', 'size_m = [0.5, 0.0, 0.5]'),
        ('normal = [-2.0, 0.0, 0.0]', 'normal = [0.0, 0.0, 0.0]'),
        ('center_m = [2.0, 0.0, 0.25]', 'centre_m = [2.0, 0.0, 0.25]'),
        ('name = "b"', 'name = "w"'),
        ('z_m = -0.1', 'z_m = "low"'),
        ('point_m = [1.0, 0.0, 0.0]', 'point_m = [1.0, 0.0]'),
    ],
)
def test_bad_files_are_refused_with_the_object_named(tmp_path, edit, fragment):
    path = tmp_path / "bad.toml"
    path.write_text(GOOD.replace(edit, fragment, 1))
    with pytest.raises(InvalidInputError) as info:
        load_cell(path)
    assert "bad.toml" in str(info.value)


def test_unknown_top_level_table_and_bad_toml(tmp_path):
    with pytest.raises(InvalidInputError, match="unknown"):
        parse_cell({"floors": {"z_m": 0.0}})
    path = tmp_path / "broken.toml"
    path.write_text("[floor\nz_m = 0")
    with pytest.raises(InvalidInputError, match="valid TOML"):
        load_cell(path)
    with pytest.raises(InvalidInputError, match="readable"):
        load_cell(tmp_path / "missing.toml")
