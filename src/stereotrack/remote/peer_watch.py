"""Who is on the cell's link: Zenoh's link events, each far side named by its certificate's
common name (``Link.auth_identifier``), counted and logged once per name.

* one of the cell's stations (:attr:`~stereotrack.remote.link_security.LinkSecurity.peer_cns`):
  ``admitted`` (logged once, at INFO);
* any other name, a revoked station's among them (:mod:`stereotrack.remote.link_security`:
  its handshake succeeds, the access control lets none of its messages in): ``refused`` and
  one WARNING per name;
* a link with no certificate name (only on an ``--insecure`` link): ``unauthenticated``.

A peer with no certificate, one of another CA or an expired one never has a link: Zenoh's
handshake refuses it, and it never reaches this nor the set-point subscriber; those are counted
by reason from Zenoh's log (:mod:`stereotrack.remote.handshake_watch`, ``handshakes`` here):
:meth:`PeerWatch.figures` gives both, ``handshakes_refused`` the ones since this watch began.
"""

from __future__ import annotations

import logging
import threading
from typing import Any

__all__ = ["PeerWatch"]

log = logging.getLogger(__name__)


class PeerWatch:
    """Args:
        session: the cell's Zenoh session.
        admitted_cns: the stations' certificate names let in.
        revoked_cns: the revoked stations' (for the log's words).
        handshakes: the process's :class:`~stereotrack.remote.handshake_watch.HandshakeWatch`
            (a secure link's), or None.
    """

    def __init__(self, session: Any, admitted_cns: tuple[str, ...],
                 revoked_cns: tuple[str, ...] = (), handshakes: Any = None) -> None:
        self.handshakes = handshakes
        self._handshakes0 = {} if handshakes is None else handshakes.snapshot()
        self.admitted_cns = frozenset(admitted_cns)
        self.revoked_cns = frozenset(revoked_cns)
        self.counts = {"admitted": 0, "refused": 0, "unauthenticated": 0}
        self.names: dict[str, str] = {}
        """Each far side's name -> what it was counted as (the first time)."""
        self._lock = threading.Lock()
        self._listener = session.info.declare_link_events_listener(self._event, history=True)

    def _event(self, event: Any) -> None:
        try:
            import zenoh

            if event.kind != zenoh.SampleKind.PUT:
                return
            self.see(event.link.auth_identifier, str(event.link.dst))
        except Exception as exc:  # noqa: BLE001 (a link event must never end Zenoh's thread)
            log.debug("peer watch: %s", exc)

    def see(self, name: str | None, where: str = "?") -> str:
        """Count a new link's far side (module docstring); returns what it was counted as."""
        key = name or f"(none) {where}"
        with self._lock:
            if key in self.names:
                return self.names[key]
            kind = ("unauthenticated" if not name else
                    "admitted" if name in self.admitted_cns else "refused")
            self.names[key] = kind
            self.counts[kind] += 1
        if kind == "refused":
            why = ("its certificate is revoked" if name in self.revoked_cns
                   else "not one of this cell's stations")
            log.warning("link: refused %s at %s: %s (nothing of it is let in)", name, where, why)
        elif kind == "admitted":
            log.info("link: %s at %s (certificate of the cell's CA)", name, where)
        return kind

    def figures(self) -> dict[str, Any]:
        """The counts, and ``handshakes_refused``: reason -> count since this watch began
        (None when not counted: an insecure link, or the log could not be read)."""
        hs = self.handshakes
        refused = None
        if hs is not None and hs.available:
            refused = {k: n - self._handshakes0.get(k, 0) for k, n in hs.snapshot().items()
                       if n > self._handshakes0.get(k, 0)}
        with self._lock:
            return {**self.counts, "handshakes_refused": refused}

    def close(self) -> None:
        try:
            self._listener.undeclare()
        except Exception as exc:  # noqa: BLE001 (zenoh raises its own ZError on a closed session)
            log.debug("peer watch: undeclare: %s", exc)
