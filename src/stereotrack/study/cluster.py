"""The Dask cluster a layout study runs on (extra ``study``: dask[distributed]).

* local (default): a ``LocalCluster`` of ``workers`` processes (default: one per core), one
  thread each (the compiled loops hold a core each; processes, not threads, so no lock is
  shared), its dashboard on a free port of 127.0.0.1;
* ``scheduler``: the address of a scheduler the user already runs (``tcp://host:8786``);
  refused with :class:`~stereotrack.errors.SchedulerUnreachableError` if it does not answer
  within ``timeout_s``. Its workers need stereotrack installed (the same version).

:func:`study_client` is a context manager: it always closes the client, and the local cluster
with its worker processes, on the way out (an error, Ctrl-C).
"""

from __future__ import annotations

import logging
import os
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

from stereotrack.errors import InvalidInputError, SchedulerUnreachableError

__all__ = ["SCHEDULER_TIMEOUT_S", "default_workers", "study_client"]

SCHEDULER_TIMEOUT_S = 5.0

log = logging.getLogger(__name__)


def default_workers() -> int:
    """One worker per core this process may use."""
    try:
        return max(len(os.sched_getaffinity(0)), 1)
    except AttributeError:  # not on Linux
        return max(os.cpu_count() or 1, 1)


def _dask() -> Any:
    try:
        import distributed
    except ImportError:
        from stereotrack.view.errors import MissingExtraError

        raise MissingExtraError("dask.distributed", "study", "the layout study") from None
    return distributed


@contextmanager
def study_client(workers: int | None = None, scheduler: str | None = None,
                 timeout_s: float = SCHEDULER_TIMEOUT_S) -> Iterator[Any]:
    """A ``distributed.Client`` (module docstring), closed on exit."""
    distributed = _dask()
    if not logging.getLogger().isEnabledFor(logging.INFO):  # -v shows Dask's own lines
        logging.getLogger("distributed").setLevel(logging.WARNING)
    if scheduler is not None:
        if workers is not None:
            raise InvalidInputError("--workers", "no --workers with --scheduler (the cluster "
                                    "has its own)", f"--workers {workers}")
        try:
            client = distributed.Client(scheduler, timeout=f"{timeout_s}s",
                                        set_as_default=False)
        except (OSError, TimeoutError, ValueError) as exc:
            raise SchedulerUnreachableError(scheduler, timeout_s,
                                            f"{type(exc).__name__}: {exc}") from None
        try:
            yield client
        finally:
            client.close()
        return
    n = default_workers() if workers is None else workers
    if not (isinstance(n, int) and n >= 1):
        raise InvalidInputError("--workers", "an integer >= 1", f"{n!r}")
    cluster = distributed.LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address="127.0.0.1:0", host="127.0.0.1",
                                       silence_logs=logging.ERROR)
    try:
        client = distributed.Client(cluster, set_as_default=False)
        try:
            yield client
        finally:
            client.close()
    finally:
        cluster.close()
