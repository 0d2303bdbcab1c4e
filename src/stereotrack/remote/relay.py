"""The link emulator: a UDP relay in user space between two Zenoh peers (this machine's kernel
has no netem), with delay, jitter, loss, loss bursts, cuts, freezes and a rate limit.

    station peer --udp--> [relay: listen_port]  --udp--> cell peer (its listen endpoint)
                 <------- [one upstream socket per station address] <-----

Each datagram, in each direction, at time t after :meth:`LinkEmulator.start`:

* dropped while a cut is on (``cuts``: (start_s, length_s) windows);
* dropped with probability ``loss``, or ``burst_loss`` while a burst is on: a two-state
  (Gilbert-Elliott) chain entered with probability ``burst_enter`` per datagram and left with
  ``burst_exit``; and with the probability of any ``loss_windows`` (start_s, length_s, loss) it
  is in;
* held while a freeze is on (``freezes``), delivered when it ends (a frozen link, then a flood);
* delivered at t + delay + U(-jitter, +jitter) (never before t), in order unless ``reorder``;
  duplicated with probability ``duplicate``; with ``rate_kbit``, serialised at that rate
  behind the datagrams before it (more than ``queue_s`` of backlog: tail-dropped).

The windows count from :meth:`LinkEmulator.start`, or from :meth:`LinkEmulator.arm` when the
relay was started unarmed (the demo arms it once the link is up and the motion starts); until
armed there are no windows, duplicates nor reordering either (a duplicated datagram in Zenoh's
UDP handshake was seen to delay the session's opening by some 27 s). Seeded
(``seed``), its counters readable (:class:`RelayCounters`). A context manager: two
threads (receive, deliver) end with it and the sockets are closed. A station address that has
sent nothing for ``idle_close_s`` (a station that ended: a new one comes from a new port) has
its upstream socket closed, so a relay that outlives many stations keeps its files flat
(datagrams still queued for it are dropped, counted as not sent).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import random
import select
import socket
import threading
import time
from dataclasses import dataclass, field

from stereotrack.errors import InvalidInputError

__all__ = ["LinkEmulator", "LinkSettings", "RelayCounters"]

log = logging.getLogger(__name__)

_MAX_DATAGRAM = 65535
IDLE_CLOSE_S = 30.0
"""A station address silent this long has its upstream socket closed (module docstring)."""


@dataclass(frozen=True)
class LinkSettings:
    delay_s: float = 0.0
    jitter_s: float = 0.0
    loss: float = 0.0
    burst_enter: float = 0.0
    burst_exit: float = 0.2
    burst_loss: float = 0.0
    cuts: tuple[tuple[float, float], ...] = ()
    freezes: tuple[tuple[float, float], ...] = ()
    loss_windows: tuple[tuple[float, float, float], ...] = ()
    reorder: bool = False
    duplicate: float = 0.0
    rate_kbit: float | None = None
    queue_s: float = 1.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("delay_s", "jitter_s", "queue_s"):
            v = getattr(self, name)
            if not (v >= 0 and v < 60):
                raise InvalidInputError(name, "0 <= value < 60 s", f"{v}")
        for name in ("loss", "burst_enter", "burst_exit", "burst_loss", "duplicate"):
            v = getattr(self, name)
            if not (0.0 <= v <= 1.0):
                raise InvalidInputError(name, "a probability in [0, 1]", f"{v}")
        for w in (*self.cuts, *self.freezes, *(x[:2] for x in self.loss_windows)):
            if not (len(w) == 2 and w[0] >= 0 and w[1] >= 0):
                raise InvalidInputError("window", "(start_s >= 0, length_s >= 0)", f"{w}")
        if self.rate_kbit is not None and not self.rate_kbit > 0:
            raise InvalidInputError("rate_kbit", "a rate > 0 kbit/s", f"{self.rate_kbit}")


@dataclass
class RelayCounters:
    """Datagrams per direction ("up": station -> cell, "down": cell -> station)."""

    received: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    delivered: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    lost: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    cut: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    held: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    queue_dropped: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})
    duplicated: dict[str, int] = field(default_factory=lambda: {"up": 0, "down": 0})


def _inside(t: float, windows: tuple[tuple[float, float], ...]) -> tuple[float, float] | None:
    for start, length in windows:
        if start <= t < start + length:
            return start, length
    return None


class LinkEmulator:
    """Args:
        target: the cell peer's UDP address (its Zenoh listen endpoint).
        settings: the impairments (module docstring).
        listen: where the station's peer connects (port 0: any free port; see ``address``).
        armed: the windows count from the start (else from :meth:`arm`).
        rt_priority: the relay's threads run SCHED_FIFO at this where permitted.
        rate_shared_with: another emulator whose rate limit this one shares (one link, one
            queue per direction: the demo's media and its Zenoh link, each with its own
            target).
    """

    def __init__(self, target: tuple[str, int], settings: LinkSettings | None = None,
                 listen: tuple[str, int] = ("127.0.0.1", 0), armed: bool = True,
                 rt_priority: int | None = None,
                 rate_shared_with: LinkEmulator | None = None,
                 idle_close_s: float = IDLE_CLOSE_S) -> None:
        self.rt_priority = rt_priority
        self.idle_close_s = float(idle_close_s)
        self.target = (str(target[0]), int(target[1]))
        self.settings = settings or LinkSettings()
        self.counters = RelayCounters()
        self._rng = random.Random(self.settings.seed)
        self._front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._front.bind(listen)
        self.address: tuple[str, int] = self._front.getsockname()
        self._upstream: dict[tuple[str, int], socket.socket] = {}
        self._client_of: dict[socket.socket, tuple[str, int]] = {}
        self._heard: dict[tuple[str, int], float] = {}
        """When each station address last sent a datagram (monotonic s)."""
        self._next_sweep = 0.0
        self.closed_idle = 0
        """Upstream sockets closed for a silent station address (module docstring)."""
        self._queue: list[tuple[float, int, str, bytes, socket.socket, tuple[str, int]]] = []
        self._order = itertools.count()
        self._last_delivery = {"up": 0.0, "down": 0.0}
        self._busy_until = ({"up": 0.0, "down": 0.0} if rate_shared_with is None
                            else rate_shared_with._busy_until)
        self._burst = {"up": False, "down": False}
        self._cv = threading.Condition()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self.t0_s = time.monotonic()
        self.armed = armed

    # -- life cycle --------------------------------------------------------------------------
    def start(self) -> LinkEmulator:
        self.t0_s = time.monotonic()
        for target in (self._receive_loop, self._deliver_loop):
            th = threading.Thread(target=self._realtime, args=(target,), daemon=True,
                                  name=f"link-emulator-{target.__name__}")
            th.start()
            self._threads.append(th)
        log.info("link emulator on %s:%d -> %s:%d: %s", *self.address, *self.target,
                 self.settings)
        return self

    def _realtime(self, loop: object) -> None:
        """Run a thread's loop at ``rt_priority`` (SCHED_FIFO where permitted): the emulated
        link should add no stalls of its own on a loaded machine."""
        from stereotrack.rsi.timing.realtime import realtime_priority

        with realtime_priority(self.rt_priority):
            loop()  # type: ignore[operator]

    def arm(self) -> None:
        """The impairments' windows count from now."""
        self.t0_s = time.monotonic()
        self.armed = True

    def close(self) -> None:
        self._stop.set()
        with self._cv:
            self._cv.notify_all()
        for th in self._threads:
            th.join(timeout=2.0)
        for s in (self._front, *self._upstream.values()):
            s.close()

    def __enter__(self) -> LinkEmulator:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set_settings(self, settings: LinkSettings) -> None:
        """Change the impairments now (their windows stay relative to :meth:`start`)."""
        self.settings = settings

    # -- the two threads ---------------------------------------------------------------------
    def _receive_loop(self) -> None:
        while not self._stop.is_set():
            socks = [self._front, *self._upstream.values()]
            try:
                ready, _, _ = select.select(socks, [], [], 0.1)
            except (OSError, ValueError):
                return
            for s in ready:
                try:
                    data, sender = s.recvfrom(_MAX_DATAGRAM)
                except OSError:
                    continue
                if s is self._front:
                    self._heard[sender] = time.monotonic()
                    up = self._upstream.get(sender)
                    if up is None:
                        up = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                        up.bind((self.address[0], 0))
                        self._upstream[sender] = up
                        self._client_of[up] = sender
                    self._admit("up", data, up, self.target)
                else:
                    self._admit("down", data, self._front, self._client_of[s])
            self._close_idle(time.monotonic())

    def _close_idle(self, now: float) -> None:
        """Close the upstream socket of each station address silent for ``idle_close_s``
        (module docstring); looked at once a second, in the receive thread (which alone
        changes the sockets while the relay runs)."""
        if now < self._next_sweep:
            return
        self._next_sweep = now + 1.0
        for sender, heard in list(self._heard.items()):
            if now - heard > self.idle_close_s:
                del self._heard[sender]
                up = self._upstream.pop(sender, None)
                if up is not None:
                    del self._client_of[up]
                    up.close()
                    self.closed_idle += 1
                    log.info("link emulator: %s:%d silent for %.0f s: its socket closed",
                             *sender, self.idle_close_s)

    def _admit(self, way: str, data: bytes, out: socket.socket, to: tuple[str, int]) -> None:
        now = time.monotonic()
        t = now - self.t0_s
        st = self.settings
        c = self.counters
        c.received[way] += 1
        if not self.armed:
            t = -1.0  # before every window
        if _inside(t, st.cuts):
            c.cut[way] += 1
            return
        rng = self._rng
        if self._burst[way]:
            self._burst[way] = rng.random() >= st.burst_exit
        else:
            self._burst[way] = rng.random() < st.burst_enter
        p = st.burst_loss if self._burst[way] else st.loss
        for start, length, loss in st.loss_windows:
            if start <= t < start + length:
                p = max(p, loss)
        if p > 0 and rng.random() < p:
            c.lost[way] += 1
            return
        release = now
        frozen = _inside(t, st.freezes)
        if frozen is not None:
            release = self.t0_s + frozen[0] + frozen[1]
            c.held[way] += 1
        due = release + st.delay_s + (rng.uniform(-st.jitter_s, st.jitter_s)
                                      if st.jitter_s > 0 else 0.0)
        due = max(due, release)
        if st.rate_kbit is not None:
            start = max(due, self._busy_until[way])
            if start - due > st.queue_s:
                c.queue_dropped[way] += 1
                return
            due = start + len(data) * 8.0 / (st.rate_kbit * 1e3)
            self._busy_until[way] = due
        if not (st.reorder and self.armed):
            due = max(due, self._last_delivery[way])
            self._last_delivery[way] = due
        copies = 2 if (self.armed and st.duplicate > 0 and rng.random() < st.duplicate) else 1
        c.duplicated[way] += copies - 1
        with self._cv:
            for _ in range(copies):
                heapq.heappush(self._queue, (due, next(self._order), way, data, out, to))
            self._cv.notify()

    def _deliver_loop(self) -> None:
        while not self._stop.is_set():
            with self._cv:
                while not self._stop.is_set():
                    now = time.monotonic()
                    if self._queue and self._queue[0][0] <= now:
                        break
                    wait = (self._queue[0][0] - now) if self._queue else 0.1
                    self._cv.wait(timeout=min(max(wait, 0.0), 0.1))
                if self._stop.is_set():
                    return
                due_items = []
                now = time.monotonic()
                while self._queue and self._queue[0][0] <= now:
                    due_items.append(heapq.heappop(self._queue))
            for _, _, way, data, out, to in due_items:
                try:
                    out.sendto(data, to)
                    self.counters.delivered[way] += 1
                except OSError as exc:
                    log.debug("link emulator: %s datagram not sent: %s", way, exc)
