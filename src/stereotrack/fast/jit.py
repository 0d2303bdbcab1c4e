"""The numba decorators of the compiled path: cached on disk, releasing the GIL.

``cache=True`` writes the machine code next to the sources (``fast/__pycache__``) or, where
that directory is not writable (a read-only install), into numba's per-user cache directory
(``$NUMBA_CACHE_DIR``, else ``~/.cache/numba``), so only the first process compiles. No
``fastmath``: the kernels must give the reference's numbers, NaN checks included.

Every decorated function is recorded in ``DISPATCHERS``: numba checks a cache entry only
against its own source file, so :mod:`stereotrack.fast.compile_cache` drops all entries together
when any file of the package changes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numba

__all__ = ["DISPATCHERS", "inline_kernel", "kernel", "parallel_kernel"]

DISPATCHERS: list[Any] = []
"""Every compiled function of stereotrack.fast, in definition order."""


def kernel(fn: Callable[..., Any]) -> Any:
    """Compile ``fn`` in nopython mode (lazily, on first call), cached, without the GIL."""
    dispatcher = numba.njit(cache=True, nogil=True)(fn)
    DISPATCHERS.append(dispatcher)
    return dispatcher


def inline_kernel(fn: Callable[..., Any]) -> Any:
    """As :func:`kernel`, inlined into its callers (array views it returns cost nothing)."""
    dispatcher = numba.njit(cache=True, nogil=True, inline="always")(fn)
    DISPATCHERS.append(dispatcher)
    return dispatcher


def parallel_kernel(fn: Callable[..., Any]) -> Any:
    """As :func:`kernel`, multi-threaded over its ``numba.prange`` loops."""
    dispatcher = numba.njit(cache=True, nogil=True, parallel=True)(fn)
    DISPATCHERS.append(dispatcher)
    return dispatcher
