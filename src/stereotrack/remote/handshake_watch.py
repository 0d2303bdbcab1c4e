"""Peers that Zenoh's handshake refuses (no certificate, one of another CA, an expired one):
counted and logged once per reason.

Such a peer never has a link, so neither :class:`~stereotrack.remote.peer_watch.PeerWatch` nor
the set-point subscriber ever sees it; only Zenoh's own log says so, one line per refused
handshake, written by its Rust side to the process's standard output::

    WARN ... zenoh_link_commons::quic::unicast: QUIC acceptor failed: ConnectionClosed(...
    reason: b"invalid peer certificate: UnknownIssuer" }) ...

:func:`watch_handshakes` turns that log on for the link acceptor alone
(``zenoh.init_log_from_env_or``, process-wide and once; a ``RUST_LOG`` of the user's wins) and
reads it: file descriptor 1 becomes a pipe whose reading thread counts each refusal by its
reason (``UnknownIssuer``: another CA's or a self-made certificate; ``Expired``; ``no
certificate``: the peer presented none; ...) and logs the first of each reason once, at
WARNING; every other line of Zenoh's goes to standard error (a log's place). Python's own
``sys.stdout`` is pointed at the real standard output first, so the command's output (its
``--json``) never goes through the pipe and holds nothing of Zenoh's. Where the descriptors
cannot be moved, it logs why at INFO and counts nothing (``available`` False).
"""

from __future__ import annotations

import io
import logging
import os
import re
import sys
import threading

__all__ = ["HandshakeWatch", "watch_handshakes"]

log = logging.getLogger(__name__)

_LOG_FILTER = "zenoh_link_commons=warn,zenoh_link_quic=warn,zenoh_link_tls=warn,zenoh=off"
_ANSI = re.compile(r"\x1b\[[0-9;]*m")
_REFUSED = re.compile(r"(?:QUIC|TLS) acceptor failed")
_REASON = re.compile(r'reason: b?"([^"]*)"')


class HandshakeWatch:
    """The refused handshakes counted since the watch began (module docstring)."""

    def __init__(self) -> None:
        self.counts: dict[str, int] = {}
        self.available = False
        self._lock = threading.Lock()

    def total(self) -> int:
        with self._lock:
            return sum(self.counts.values())

    def snapshot(self) -> dict[str, int]:
        with self._lock:
            return dict(self.counts)

    def see_line(self, line: str) -> bool:
        """Count ``line`` if it is a refused handshake; True if it was."""
        text = _ANSI.sub("", line)
        if not _REFUSED.search(text):
            return False
        m = _REASON.search(text)
        reason = m.group(1) if m else "handshake failed"
        # "certificate expired: verification time ... (N seconds ago)": its kind, not its times
        reason = reason.removeprefix("invalid peer certificate: ").split(":")[0].strip()
        with self._lock:
            first = reason not in self.counts
            self.counts[reason] = self.counts.get(reason, 0) + 1
        if first:
            log.warning("link: a peer's handshake refused: %s (no link, nothing of it let in; "
                        "further refusals for this reason are counted, not logged)", reason)
        return True


_WATCH: HandshakeWatch | None = None
_START = threading.Lock()


def watch_handshakes() -> HandshakeWatch:
    """This process's watch, started on the first call (module docstring)."""
    global _WATCH
    with _START:
        if _WATCH is None:
            _WATCH = HandshakeWatch()
            _start(_WATCH)
        return _WATCH


def _start(watch: HandshakeWatch) -> None:
    try:
        sys.stdout.flush()
        real = os.dup(1)
        r, w = os.pipe()
    except (OSError, AttributeError, ValueError) as exc:
        log.info("link: refused handshakes not counted (%s)", exc)
        return
    out = io.TextIOWrapper(io.FileIO(real, "w", closefd=False), line_buffering=True,
                           encoding=getattr(sys.stdout, "encoding", None) or "utf-8")
    sys.stdout = out
    os.dup2(w, 1)
    os.close(w)
    threading.Thread(target=_read, args=(watch, r), name="zenoh-handshake-log",
                     daemon=True).start()
    import zenoh

    zenoh.init_log_from_env_or(_LOG_FILTER)
    watch.available = True


def _read(watch: HandshakeWatch, r: int) -> None:
    """The pipe's reader: refusals counted, every other line to standard error."""
    with open(r, "rb", buffering=0) as pipe:
        buf = b""
        while chunk := pipe.read(65536):
            buf += chunk
            *lines, buf = buf.split(b"\n")
            for raw in lines:
                try:
                    if not watch.see_line(raw.decode("utf-8", errors="replace")):
                        os.write(2, raw + b"\n")
                except Exception as exc:  # noqa: BLE001 (the reader must outlive a bad line)
                    log.debug("handshake watch: %s", exc)
