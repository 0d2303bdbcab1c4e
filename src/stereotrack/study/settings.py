"""A layout study's settings, and the seeds and keys derived from them.

Everything that decides a number of the study is here (with the cell file's text and the
package's version, :func:`content_key`): two studies with the same settings compute the same
numbers on any number of workers, and a chunk's key (the hash of what it computes) names its
result file, so a resumed study finds the chunks already done.

Path j's seed is ``SeedSequence([seed, PATH_STREAM, j])``'s first word (a 32-bit integer), so
paths do not depend on how many there are; the static workspace points are one seeded draw
(``SeedSequence([seed, POINT_STREAM])``).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.sim.target_estimates import ESTIMATORS
from stereotrack.study.placements import PlacementRegion

__all__ = ["SETTLE_S", "StudySettings", "content_key", "path_seed", "workspace_points"]

PATH_STREAM = 0x9A7
POINT_STREAM = 0x90C
SETTLE_S = 1.0
"""Pointing errors are taken after this time (the tracking scenario's settle_after_s): each
run starts aligned, the first second is the leader getting under way."""


@dataclass(frozen=True)
class StudySettings:
    """What a study computes (the module docstring)."""

    region: PlacementRegion
    placements: int = 200
    """Sampled candidates (ignored with ``grid``)."""
    grid: tuple[int, int, int, int] | None = None
    """Counts along x, y, yaw, height: a grid instead of samples."""
    paths: int = 20
    duration_s: float = 5.0
    seed: int = 0
    estimator: str = "kalman"
    delay_s: float = 0.008
    """Measurement delay: two 4 ms cycles (the leader's position comes over RSI)."""
    noise_m: float = 0.0005
    workspace_points: int = 32
    """Static points of the workspace box the follower must be able to point at."""
    chunk_placements: int = 0
    """Placements per task (0: chosen from the study's size and the workers)."""

    def __post_init__(self) -> None:
        self.region.checked()
        for name in ("placements", "paths", "workspace_points"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v >= 1):
                raise InvalidInputError(f"--{name.replace('_', '-')}", "an integer >= 1", f"{v!r}")
        if not (math.isfinite(self.duration_s) and SETTLE_S < self.duration_s <= 600.0):
            raise InvalidInputError("--duration-s", f"a duration in ({SETTLE_S:g}, 600] s (the "
                                    f"first {SETTLE_S:g} s are not judged)", f"{self.duration_s}")
        if self.estimator not in ESTIMATORS:
            raise InvalidInputError("--estimator", " or ".join(ESTIMATORS), repr(self.estimator))
        for name in ("delay_s", "noise_m"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 <= v < 1):
                raise InvalidInputError(name, "a finite value in [0, 1)", f"{v}")

    def describe(self) -> dict:
        """The settings as plain JSON values (sorted keys: the content key's input)."""
        d = asdict(self)
        d["region"] = {k: list(v) for k, v in self.region._asdict().items()}
        d.pop("chunk_placements")  # how the work is cut does not change a number
        return d


def content_key(*parts: object) -> str:
    """sha256 (hex, first 24 digits) of the parts as canonical JSON."""
    text = json.dumps(parts, sort_keys=True, separators=(",", ":"), default=_plain)
    return hashlib.sha256(text.encode()).hexdigest()[:24]


def _plain(value: object) -> object:
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    raise TypeError(f"not JSON: {type(value).__name__}")


def path_seed(seed: int, j: int) -> int:
    """Path j's seed (module docstring)."""
    return int(np.random.SeedSequence([seed, PATH_STREAM, j]).generate_state(1)[0])


def workspace_points(lo_m: np.ndarray, hi_m: np.ndarray, n: int, seed: int) -> np.ndarray:
    """(n, 3) seeded points uniform in the box [lo, hi] (world, m)."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, POINT_STREAM]))
    return np.asarray(lo_m) + rng.uniform(size=(n, 3)) * (np.asarray(hi_m) - np.asarray(lo_m))
