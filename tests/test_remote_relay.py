"""The link emulator (a UDP relay on loopback): delay and jitter, order, loss, cut, freeze,
duplicates, both directions."""

from __future__ import annotations

import socket
import struct
import threading
import time

import numpy as np
import pytest

from stereotrack.errors import InvalidInputError
from stereotrack.remote.relay import LinkEmulator, LinkSettings


def _exchange(settings, n=150, period_s=0.005, reply=False):
    """Send n numbered datagrams station -> cell through the relay (the cell echoes them with
    ``reply``); returns [(k, t_sent since the relay's start, t_received - t_sent)] at the cell
    (or back at the station), the relay's counters and every datagram's send time (since the
    relay's start: a loaded machine sends fewer than n / period_s a second)."""
    cell = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    cell.bind(("127.0.0.1", 0))
    station = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    station.bind(("127.0.0.1", 0))
    got = []
    done = threading.Event()

    def echo():  # the cell answers each datagram, in a thread of its own
        cell.settimeout(0.02)
        while not done.is_set():
            try:
                data, back = cell.recvfrom(100)
            except TimeoutError:
                continue
            cell.sendto(data, back)

    def receive():
        rx = station if reply else cell
        rx.settimeout(0.02)
        while not done.is_set():
            try:
                data, _ = rx.recvfrom(100)
            except TimeoutError:
                continue
            k, t_sent = struct.unpack(">Id", data)
            got.append((k, t_sent, time.monotonic() - t_sent))

    if reply:
        threading.Thread(target=echo, daemon=True).start()
    th = threading.Thread(target=receive, daemon=True)
    th.start()
    sent = []
    with LinkEmulator(cell.getsockname(), settings) as relay:
        for k in range(n):
            t = time.monotonic()
            station.sendto(struct.pack(">Id", k, t), relay.address)
            sent.append(t - relay.t0_s)
            time.sleep(period_s)
        time.sleep(0.3 + 2 * settings.delay_s + settings.jitter_s)
        done.set()
        th.join()
        counters = relay.counters
        got = [(k, t - relay.t0_s, d) for k, t, d in got]
    cell.close()
    station.close()
    return got, counters, np.array(sent)


def test_delay_and_jitter_keep_the_order():
    got, c, _ = _exchange(LinkSettings(delay_s=0.05, jitter_s=0.01))
    k = [g[0] for g in got]
    delay = np.array([g[2] for g in got])
    assert k == sorted(k) and len(k) == 150
    assert 0.039 <= np.percentile(delay, 5) and np.median(delay) < 0.07
    assert c.delivered["up"] == 150


def test_loss_cut_and_duplicates_are_counted():
    got, c, sent = _exchange(LinkSettings(loss=0.2, cuts=((0.3, 0.2),), duplicate=0.1, seed=2),
                             n=250)
    k = np.array([g[0] for g in got])
    t_sent = np.array([g[1] for g in got])
    in_cut = int(np.sum((sent >= 0.3) & (sent < 0.5)))
    assert in_cut >= 5 and abs(c.cut["up"] - in_cut) <= 2  # edges: admitted a little later
    assert not np.any((t_sent > 0.301) & (t_sent < 0.499))
    assert 0.1 < c.lost["up"] / c.received["up"] < 0.3
    assert c.duplicated["up"] > 10 and len(k) > len(set(k.tolist()))


def test_a_freeze_holds_then_floods():
    got, c, sent = _exchange(LinkSettings(delay_s=0.01, freezes=((0.2, 0.3),)), n=120)
    held = [(t, d) for _, t, d in got if 0.2 <= t < 0.5]
    in_freeze = int(np.sum((sent >= 0.2) & (sent < 0.5)))
    assert in_freeze >= 5 and abs(c.held["up"] - in_freeze) <= 2  # edges: admitted later
    assert len(held) == c.held["up"] or abs(len(held) - c.held["up"]) <= 2
    thaw = np.array([t + d for t, d in held if t < 0.49])  # arrival, since the relay's start
    assert np.all(thaw >= 0.5 + 0.01 - 1e-3) and np.ptp(thaw) < 0.1  # together at the thaw


def test_the_way_back_goes_through_the_relay_too():
    got, c, _ = _exchange(LinkSettings(delay_s=0.03), n=50, reply=True)
    rtt = np.array([g[2] for g in got])
    assert len(got) == 50 and np.min(rtt) >= 0.059
    assert c.delivered["down"] == 50


@pytest.mark.parametrize("bad", [dict(delay_s=-1), dict(loss=1.5), dict(cuts=((1.0, -1.0),)),
                                 dict(rate_kbit=0)])
def test_bad_settings(bad):
    with pytest.raises(InvalidInputError):
        LinkSettings(**bad)


def test_a_silent_station_address_has_its_socket_closed():
    """A station that ended (its address silent for idle_close_s) leaves no socket behind: the
    relay's upstream sockets stay as many as the stations that still talk, while one that
    keeps sending keeps its own (waits for the relay's count, not for a time)."""
    cell = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    cell.bind(("127.0.0.1", 0))
    gone, alive = (socket.socket(socket.AF_INET, socket.SOCK_DGRAM) for _ in range(2))
    try:
        with LinkEmulator(cell.getsockname(), LinkSettings(), idle_close_s=0.3) as relay:
            gone.sendto(b"last", relay.address)
            while relay.closed_idle == 0:
                alive.sendto(b"still here", relay.address)
                time.sleep(0.02)
            assert relay.closed_idle == 1
            assert [port for _, port in relay._upstream] == [alive.getsockname()[1]]
            alive.sendto(b"through", relay.address)
            cell.settimeout(5.0)
            while cell.recvfrom(100)[0] != b"through":
                pass
    finally:
        for s in (cell, gone, alive):
            s.close()
