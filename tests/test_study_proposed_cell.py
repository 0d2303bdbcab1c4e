"""The proposed cell file: the user's text with the follower's base moved, valid, elsewhere."""

from __future__ import annotations

from importlib import resources

import numpy as np
import pytest

from stereotrack.cell.cell_file import default_cell_file, load_cell_file
from stereotrack.errors import InvalidInputError
from stereotrack.study.placements import Placement
from stereotrack.study.proposed_cell import proposed_cell_text, write_proposed_cell

LAB = (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()


def test_only_the_followers_base_changes_and_the_copy_loads(tmp_path):
    p = Placement(7, -1.25, 0.5, 42.0, 0.3)
    path = write_proposed_cell(default_cell_file(), LAB, p, tmp_path / "proposed.toml", "note")
    copy = load_cell_file(path)
    assert np.allclose(copy.follower.base_xyz_m, (-1.25, 0.5, 0.3))
    assert np.allclose(copy.follower.base_rpy_deg, (0.0, 0.0, 42.0))
    original = default_cell_file()
    assert copy.leader == original.leader and copy.operator == original.operator
    changed = [a for a, b in zip(LAB.splitlines(), path.read_text().splitlines()[1:],
                                 strict=True) if a != b]
    assert len(changed) == 2 and all("base_" in line for line in changed)


def test_missing_base_keys_are_added_and_relative_files_made_absolute(tmp_path):
    text = LAB.replace('collision = "paper_lab"', 'collision = "objects.toml"')
    text = "\n".join(line for line in text.splitlines()  # the follower's base lines only
                     if not line.startswith(("base_xyz_m = [0.0,", "base_rpy_deg = [0.0,")))
    (tmp_path / "objects.toml").write_text(
        (resources.files("stereotrack.collision") / "cells" / "paper_lab.toml").read_text())
    out = proposed_cell_text(text, Placement(1, 1.0, 2.0, 3.0, 0.0), 0.0, "n", tmp_path)
    assert f'collision = "{tmp_path / "objects.toml"}"' in out
    assert out.count("base_xyz_m = [1.0000, 2.0000, 0.0000]") == 1


def test_the_users_file_is_never_overwritten(tmp_path):
    cell = tmp_path / "cell.toml"
    cell.write_text(LAB)
    with pytest.raises(InvalidInputError, match="cell file"):
        write_proposed_cell(load_cell_file(cell), LAB, Placement(1, 0.0, 0.0, 0.0, 0.0), cell, "n")
    assert cell.read_text() == LAB
