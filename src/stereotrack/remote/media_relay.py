"""The demo's video media through the link emulator: the SDP rewritten so that the viewer and
the cell can meet only through an emulator instance (the station's ``sdp_filter``).

    viewer (browser, or the demo's receiver) --udp--> [emulator: front] --udp--> cell's ICE
                                              <------ [its upstream socket] <--- candidate

* **offer** (viewer -> cell): its ICE candidates are taken out (and no end-of-candidates
  said), so the cell never sends to the viewer directly: it learns the viewer's address only
  from the checks that reach it through the emulator (a peer-reflexive candidate: the
  emulator's upstream socket), and answers there.
* **answer** (cell -> viewer): the cell's first IPv4 UDP host candidate becomes the target of
  a new emulator instance (one per viewer: each peer connection has its own port); the answer
  keeps that one candidate with the emulator's address in its place.

Each instance has the demo link's settings and shares its rate limit
(``rate_shared_with``: one link, one queue each way, the video and the set-points in it);
its windows (cuts, freezes, loss windows) count from the demo's arming (:meth:`arm`).
The DTLS fingerprints are left as they are: the media stays encrypted end to end, and the
emulator sees only SRTP.
"""

from __future__ import annotations

import logging
import re
import threading

from stereotrack.errors import InvalidInputError
from stereotrack.remote.relay import LinkEmulator, LinkSettings

__all__ = ["MediaRelay", "strip_candidates"]

log = logging.getLogger(__name__)

_CANDIDATE = re.compile(
    r"^a=candidate:(\S+) (\d+) (udp|UDP) (\d+) (\d+\.\d+\.\d+\.\d+) (\d+) typ host(.*)$")


def strip_candidates(sdp: str) -> str:
    """The SDP without its ICE candidates and end-of-candidates lines."""
    lines = [ln for ln in sdp.splitlines()
             if not ln.startswith(("a=candidate:", "a=end-of-candidates"))]
    return "\r\n".join(lines) + "\r\n"


class MediaRelay:
    """Module docstring. Args: settings: the demo link's impairments; share: the demo's Zenoh
    link emulator (its rate limit shared); rt_priority: as the emulator's."""

    def __init__(self, settings: LinkSettings, *, share: LinkEmulator | None = None,
                 rt_priority: int | None = None) -> None:
        self.settings = settings
        self.share = share
        self.rt_priority = rt_priority
        self.emulators: dict[str, LinkEmulator] = {}
        self._lock = threading.Lock()
        self._t0_s: float | None = None
        self._seed = 1000 + settings.seed

    def offer(self, sdp: str) -> str:
        return strip_candidates(sdp)

    def answer(self, sdp: str, vid: str) -> str:
        lines = sdp.splitlines()
        found = next(((k, m) for k, ln in enumerate(lines)
                      if (m := _CANDIDATE.match(ln)) is not None), None)
        if found is None:
            raise InvalidInputError("answer", "an IPv4 UDP host candidate", "none in the SDP")
        k, m = found
        with self._lock:
            self._seed += 1
            settings = LinkSettings(**{**self.settings.__dict__, "seed": self._seed})
            emu = LinkEmulator((m.group(5), int(m.group(6))), settings,
                               armed=self._t0_s is not None, rt_priority=self.rt_priority,
                               rate_shared_with=self.share).start()
            if self._t0_s is not None:
                emu.t0_s = self._t0_s
            old = self.emulators.pop(vid, None)
            self.emulators[vid] = emu
        if old is not None:
            old.close()
        host, port = emu.address
        lines[k] = (f"a=candidate:{m.group(1)} {m.group(2)} {m.group(3)} {m.group(4)} {host} "
                    f"{port} typ host{m.group(7)}")
        out = [ln for j, ln in enumerate(lines)
               if j == k or not ln.startswith(("a=candidate:", "a=end-of-candidates"))]
        out = [re.sub(r"^c=IN IP4 \S+", f"c=IN IP4 {host}", ln) for ln in out]
        at = out.index(lines[k]) + 1
        out.insert(at, "a=end-of-candidates")
        log.info("video: viewer %s's media through the link emulator %s:%d -> %s:%s", vid,
                 host, port, m.group(5), m.group(6))
        return "\r\n".join(out) + "\r\n"

    def arm(self, t0_s: float) -> None:
        """The windows count from ``t0_s`` (the Zenoh link emulator's, ``time.monotonic``)."""
        with self._lock:
            self._t0_s = t0_s
            for emu in self.emulators.values():
                emu.t0_s, emu.armed = t0_s, True

    def counters(self) -> dict[str, dict[str, int]]:
        """The instances' counters, summed."""
        out: dict[str, dict[str, int]] = {}
        for emu in list(self.emulators.values()):
            for name, per_way in emu.counters.__dict__.items():
                acc = out.setdefault(name, {"up": 0, "down": 0})
                for way, n in per_way.items():
                    acc[way] += n
        return out

    def close(self) -> None:
        with self._lock:
            emus, self.emulators = list(self.emulators.values()), {}
        for emu in emus:
            emu.close()
