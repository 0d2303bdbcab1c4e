"""A study's settings, seeds and content keys."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.study.placements import PlacementRegion
from stereotrack.study.settings import StudySettings, content_key, path_seed, workspace_points

REGION = PlacementRegion((-1.0, 1.0), (-1.0, 1.0))


def test_path_seeds_do_not_depend_on_the_number_of_paths():
    assert [path_seed(0, j) for j in range(3)] == [path_seed(0, j) for j in range(5)][:3]
    assert path_seed(0, 0) != path_seed(1, 0)


def test_how_the_work_is_cut_does_not_change_the_key_what_it_computes_does():
    a = StudySettings(REGION, chunk_placements=2)
    assert content_key(a.describe()) == content_key(StudySettings(REGION).describe())
    assert content_key(a.describe()) != content_key(StudySettings(REGION, paths=3).describe())
    assert content_key(np.arange(3)) == content_key([0, 1, 2])


def test_points_are_seeded_inside_the_box():
    p = workspace_points(np.zeros(3), np.ones(3), 20, 4)
    assert np.array_equal(p, workspace_points(np.zeros(3), np.ones(3), 20, 4))
    assert p.shape == (20, 3) and np.all((p >= 0) & (p <= 1))


@pytest.mark.parametrize("bad", [{"paths": 0}, {"duration_s": 1.0}, {"estimator": "guess"},
                                 {"placements": 2.5}, {"noise_m": -1.0}])
def test_bad_settings_are_refused(bad):
    with pytest.raises(InvalidInputError):
        StudySettings(REGION, **bad)
