"""The cell layout study: where to bolt the follower (``stereotrack study layout``)."""

from stereotrack.study.layout_study import StudyResult, run_study
from stereotrack.study.placements import Placement, PlacementRegion
from stereotrack.study.settings import StudySettings

__all__ = ["Placement", "PlacementRegion", "StudyResult", "StudySettings", "run_study"]
