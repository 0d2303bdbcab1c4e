"""``[part]`` of the cell file: a shipped sample or a mesh file, its pose in the cell; every
mistake found at load with its key; ``surface run CELL`` paints it unless told another part."""

from __future__ import annotations

import json
import shutil
from importlib import resources

import pytest

from stereotrack.cell.cell_file import CellFileError, parse_cell_file
from stereotrack.cli.main import main
from stereotrack.mesh_samples import SAMPLES, sample_path


def _lab_text() -> str:
    return (resources.files("stereotrack.cell") / "cells" / "paper_lab.toml").read_text()


def test_no_part_table_is_no_part():
    assert parse_cell_file(_lab_text()).part is None


def test_a_sample_takes_its_own_pose_unless_given_one():
    part = parse_cell_file(_lab_text() + '\n[part]\nmesh = "elbow"\n').part
    s = SAMPLES["elbow"]
    assert part.sample == "elbow" and part.path is None
    assert part.pose == (*s.pose_xyz_m, *s.pose_rpy_deg)
    part = parse_cell_file(_lab_text() + '\n[part]\nmesh = "panel"\nxyz_m = [1.1, 0.1, 0.6]\n'
                           'rpy_deg = [0, 0, 10]\n').part
    assert part.pose == (1.1, 0.1, 0.6, 0.0, 0.0, 10.0)


def test_a_mesh_file_is_found_beside_the_cell_file(tmp_path):
    shutil.copy(sample_path("elbow"), tmp_path / "my_elbow.ply")
    part = parse_cell_file(_lab_text() + '\n[part]\nmesh = "my_elbow.ply"\nunits = "mm"\n',
                           base_dir=tmp_path).part
    assert part.sample is None and part.path == (tmp_path / "my_elbow.ply").resolve()
    assert part.units == "mm" and part.pose == (0.0,) * 6


def test_every_mistake_in_the_part_is_said_with_its_key(tmp_path):
    for table, key, words in (
            ('mesh = "elbow"\ncolour = "red"', "part", "unknown"),
            ('mesh = "nowhere.stl"', "part.mesh", "no such file"),
            ('mesh = "part.step"', "part.mesh", "mesh file"),
            ('mesh = "elbow"\nunits = "mm"', "part.units", "shipped sample"),
            ('units = "m"', "part.mesh", "got none"),
            ('mesh = "elbow"\nxyz_m = [1, 2]', "part.xyz_m", "")):
        with pytest.raises(CellFileError) as err:
            parse_cell_file(_lab_text() + f"\n[part]\n{table}\n", base_dir=tmp_path)
        keys = [p.key for p in err.value.problems]
        assert any(k.startswith(key) for k in keys), (table, keys)
        assert words in str(err.value), (table, str(err.value))


def test_surface_run_paints_the_cells_part(tmp_path, capsys):
    cell = tmp_path / "cell.toml"
    cell.write_text(_lab_text() + '\n[part]\nmesh = "elbow"\n')
    small = ["--patch-mm", "100", "60", "--spacing-mm", "50", "--json"]
    assert main(["surface", "run", str(cell), "--emulated", "--in-process", *small]) == 0
    out = json.loads(capsys.readouterr().out)
    s = SAMPLES["elbow"]
    assert out["mesh"] == "elbow.ply" and out["pose"] == [*s.pose_xyz_m, *s.pose_rpy_deg]
    assert out["commands_beyond_limits"] == 0 and out["failure"] is None
    assert out["over_patch"]["normal_error_deg"]["max"] < 3.0
