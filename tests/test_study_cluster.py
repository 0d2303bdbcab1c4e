"""The study's Dask client: an unreachable scheduler is a clear error, quickly."""

from __future__ import annotations

import socket
import time

import pytest

pytest.importorskip("distributed", reason="the 'study' extra is not installed")

from stereotrack.errors import InvalidInputError, SchedulerUnreachableError  # noqa: E402
from stereotrack.study.cluster import default_workers, study_client  # noqa: E402


def _closed_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]  # nothing listens there once closed


def test_an_unreachable_scheduler_is_refused_within_its_timeout():
    address = f"tcp://127.0.0.1:{_closed_port()}"
    started = time.monotonic()
    with (pytest.raises(SchedulerUnreachableError, match="127.0.0.1") as exc,
          study_client(scheduler=address, timeout_s=1.0)):
        pass
    assert exc.value.address == address and exc.value.timeout_s == 1.0
    assert time.monotonic() - started < 30.0  # bounded by the timeout, not by TCP's


def test_workers_and_a_scheduler_together_are_refused():
    with (pytest.raises(InvalidInputError, match="--workers"),
          study_client(workers=2, scheduler="tcp://127.0.0.1:1")):
        pass


def test_one_worker_per_core_by_default():
    assert default_workers() >= 1
