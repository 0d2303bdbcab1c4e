"""Analyses of the paper's claims: singular view points (Sections IV, VI, Proposition 1) and the
dynamics near the projection point (Section VII)."""

from stereotrack.analysis.projection_point import (
    ApproachResult,
    FinitenessCheck,
    approach_projection_point,
    eq32_limit,
    finiteness_near_projection_point,
)
from stereotrack.analysis.singularity import (
    SingularViewPoint,
    ViewPointCheck,
    factored_view_matrix,
    singular_view_point,
    tangent_basis,
    task_jacobian_singular_values,
    verify_singular_view_point,
    view_matrix,
)
from stereotrack.analysis.singularity_search import (
    SingularConfiguration,
    classify_singularity,
    find_singular_configurations,
)

__all__ = [
    "ApproachResult",
    "FinitenessCheck",
    "SingularConfiguration",
    "SingularViewPoint",
    "ViewPointCheck",
    "approach_projection_point",
    "classify_singularity",
    "eq32_limit",
    "factored_view_matrix",
    "finiteness_near_projection_point",
    "find_singular_configurations",
    "singular_view_point",
    "tangent_basis",
    "task_jacobian_singular_values",
    "verify_singular_view_point",
    "view_matrix",
]
