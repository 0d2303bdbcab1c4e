"""Estimating the leader's motion from delayed, noisy position measurements."""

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
    "LeaderEstimator",
    "MotionModel",
    "TargetEstimate",
    "UpdateStatus",
    "motion_model",
]
