"""When the compiled path compiles, say so; keep numba's on-disk cache consistent.

numba (``cache=True``) stores each compiled function under the cache directory of its source
file and reuses it in a later process if that one file is unchanged. A kernel inlines the
helpers (and constants) of the other files of :mod:`stereotrack.fast`, so a change to any of
them must drop every entry: :func:`prepare` compares a digest of all the package's sources (and
numba's version) with the one stored next to the cache and deletes the package's entries when
they differ. Every entry point calls it (through :func:`warm`) before its first kernel call.

:func:`warm` compiles (or loads) one kernel for its argument types before the first real call,
logging a WARNING that it is compiling when no cache entry exists (a first run takes tens of
seconds; later processes load the machine code in well under a second).
"""

from __future__ import annotations

import hashlib
import logging
import os
import time
from pathlib import Path
from typing import Any

import numba

from stereotrack.fast.jit import DISPATCHERS

__all__ = ["cache_dirs", "prepare", "warm"]

logger = logging.getLogger(__name__)

_STAMP_NAME = "stereotrack-fast.sources.sha256"
_state = {"prepared": False}


def _sources_digest() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _cache_path(dispatcher: Any) -> str | None:
    cache = getattr(dispatcher, "_cache", None)
    return getattr(cache, "_cache_path", None)


def cache_dirs() -> list[str]:
    """The directories numba caches the compiled path in (usually one)."""
    return sorted({p for p in map(_cache_path, DISPATCHERS) if p})


def prepare() -> None:
    """Once per process, before any kernel runs: if any source of the package changed since the
    cache was written, delete every cache entry of the package (numba's ``.nbi``/``.nbc``)."""
    if _state["prepared"]:
        return
    _state["prepared"] = True
    digest = _sources_digest()
    modules = {path.stem for path in Path(__file__).parent.glob("*.py")}
    for directory in cache_dirs():
        stamp = Path(directory) / _STAMP_NAME
        try:
            current = stamp.read_text().strip() if stamp.is_file() else ""
            if current == digest:
                continue
            for entry in Path(directory).glob("*.nb[ic]"):
                if entry.name.split(".", 1)[0] in modules:
                    entry.unlink(missing_ok=True)
            stamp.write_text(digest + "\n")
        except OSError as exc:  # a read-only cache: numba then compiles in memory
            logger.info("numba cache %s not usable (%s)", directory, exc)


def _has_entry(dispatcher: Any) -> bool:
    try:
        return bool(dispatcher._cache._cache_file._load_index())
    except (AttributeError, OSError, EOFError, ValueError):
        return False


def warm(dispatcher: Any, args: tuple[Any, ...], what: str) -> None:
    """Compile or load ``dispatcher`` by calling it once on ``args`` (example inputs)."""
    if dispatcher.signatures:
        return
    prepare()
    if not _has_entry(dispatcher):
        where = _cache_path(dispatcher) or "memory only"
        logger.warning("compiling the %s (first run only, up to a minute; cached in %s)",
                       what, where)
    t0 = time.perf_counter()
    dispatcher(*args)
    dt = time.perf_counter() - t0
    stats = dispatcher.stats
    loaded = sum(stats.cache_hits.values()) > 0
    logger.info("%s %s in %.2f s (pid %d)", "loaded" if loaded else "compiled", what, dt,
                os.getpid())
