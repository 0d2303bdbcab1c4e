"""The compiled fast path: one control cycle, the follower's closed loop and a batch of trials.

Importing this package imports numba (about 0.3 s); nothing compiles until a controller is
built: the first process compiles and caches the machine code (tens of seconds, logged as a
WARNING), later processes load it in well under a second.
"""

from stereotrack.fast.batch import BatchResult, run_batch
from stereotrack.fast.controller import STATUSES, FastPointingController
from stereotrack.fast.follower import FastFollowerRun, run_follower_fast

__all__ = [
    "STATUSES",
    "BatchResult",
    "FastFollowerRun",
    "FastPointingController",
    "run_batch",
    "run_follower_fast",
]
