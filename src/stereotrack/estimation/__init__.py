"""Estimating the leader's motion from delayed, noisy position measurements, alone or fused
with the leader's commanded motion and the image measurement."""

from stereotrack.estimation.fused_estimator import (
    FusedEstimate,
    FusedStatus,
    FusedTargetEstimator,
    FusionSettings,
    Source,
    UpdateResult,
)
from stereotrack.estimation.leader_estimator import (
    EstimatorStatus,
    LeaderEstimator,
    TargetEstimate,
    UpdateStatus,
)
from stereotrack.estimation.models import MODELS, MotionModel, motion_model

__all__ = [
    "MODELS",
    "EstimatorStatus",
    "FusedEstimate",
    "FusedStatus",
    "FusedTargetEstimator",
    "FusionSettings",
    "LeaderEstimator",
    "MotionModel",
    "Source",
    "TargetEstimate",
    "UpdateResult",
    "UpdateStatus",
    "motion_model",
]
