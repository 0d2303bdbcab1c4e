"""The station page's guard (remote/page_guard.py): only the tab the station opened may use the
page. The checks one by one, then the attacks of a foreign site over real HTTP against the
served page: a simple cross-origin post (no preflight), a DNS-rebinding request, a request
without the token. A refused request applies nothing and is counted; each reason logged once.
"""

from __future__ import annotations

import importlib.util
import json
import logging
import urllib.error
import urllib.request
from urllib.parse import urlsplit

import pytest

from stereotrack.remote.page_guard import TOKEN_HEADER, PageGuard

PORT = 8090
OWN = {"Host": f"127.0.0.1:{PORT}"}


def _guard():
    return PageGuard(PORT, token="t0ken-of-this-run")


def _with(**extra):
    return {**OWN, **{k.replace("_", "-"): v for k, v in extra.items()}}


def test_the_page_tab_s_own_requests_pass():
    g = _guard()
    assert g.check("GET", "/?token=t0ken-of-this-run", _with(Sec_Fetch_Site="none")) is None
    assert g.check("GET", "/figures.json", _with(
        **{TOKEN_HEADER: g.token}, Sec_Fetch_Site="same-origin")) is None
    assert g.check("GET", "/image.jpg?seq=3&token=t0ken-of-this-run",
                   _with(Sec_Fetch_Site="same-origin")) is None
    assert g.check("POST", "/input", _with(
        **{TOKEN_HEADER: g.token}, Origin=f"http://127.0.0.1:{PORT}",
        Content_Type="application/json", Sec_Fetch_Site="same-origin")) is None
    assert g.check("GET", "/?token=t0ken-of-this-run", {"Host": f"localhost:{PORT}"}) is None
    assert sum(g.refused.values()) == 0
    assert g.url == f"http://127.0.0.1:{PORT}/?token=t0ken-of-this-run"


@pytest.mark.parametrize(("method", "path", "headers", "why"), [
    ("GET", "/", OWN, "token"),
    ("GET", "/?token=guess", OWN, "token"),
    ("GET", "/figures.json", _with(**{TOKEN_HEADER: "t0ken-of-this-ru"}), "token"),
    ("GET", "/?token=t0ken-of-this-run", {"Host": f"evil.example:{PORT}"}, "Host"),
    ("GET", "/?token=t0ken-of-this-run", {}, "Host"),
    ("GET", "/?token=t0ken-of-this-run", {"Host": "127.0.0.1:8091"}, "Host"),
    ("GET", "/figures.json?token=t0ken-of-this-run", _with(Origin="http://evil.example"),
     "Origin"),
    ("GET", "/figures.json?token=t0ken-of-this-run", _with(Sec_Fetch_Site="cross-site"),
     "Sec-Fetch-Site"),
    ("POST", "/input", _with(Origin="http://evil.example", Content_Type="text/plain"), "Origin"),
    ("POST", "/input?token=t0ken-of-this-run", _with(
        Origin=f"http://127.0.0.1:{PORT}", Content_Type="application/json"), "header"),
    ("POST", "/input", _with(**{TOKEN_HEADER: "t0ken-of-this-run"},
                             Origin=f"http://127.0.0.1:{PORT}", Content_Type="text/plain"),
     "Content-Type"),
    ("POST", "/input", _with(**{TOKEN_HEADER: "t0ken-of-this-run"},
                             Content_Type="application/json"), "Origin"),
])
def test_a_foreign_request_is_refused_with_its_reason(method, path, headers, why):
    g = _guard()
    reason = g.check(method, path, headers)
    assert reason is not None and why in reason
    assert sum(g.refused.values()) == 1


def test_each_reason_is_logged_once_and_counted_always(caplog):
    g = _guard()
    with caplog.at_level(logging.WARNING, logger="stereotrack.remote.page_guard"):
        for _ in range(50):
            g.check("POST", "/input", _with(Origin="http://evil.example"))
        for _ in range(5):
            g.check("GET", "/", OWN)
    assert len(caplog.records) == 2
    assert sum(g.refused.values()) == 55 and sorted(g.refused.values()) == [5, 50]


def test_two_runs_do_not_share_a_token():
    a, b = PageGuard(PORT), PageGuard(PORT)
    assert a.token != b.token and len(a.token) >= 32


# -- over HTTP, against the served page ------------------------------------------------------

needs_remote = pytest.mark.skipif(
    any(importlib.util.find_spec(m) is None for m in ("zenoh", "jsonschema")),
    reason="the remote extra is not installed")


class _Pub:
    def put(self, payload):
        pass

    def undeclare(self):
        pass


class _NoSession:
    def declare_publisher(self, key, **_):
        return _Pub()

    def declare_subscriber(self, key, callback):
        return _Pub()


def _request(url, *, method="GET", body=None, headers=()):
    req = urllib.request.Request(url, data=body, method=method, headers=dict(headers))
    try:
        with urllib.request.urlopen(req, timeout=10) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


@needs_remote
def test_the_attacks_on_the_served_page_apply_nothing():
    from stereotrack.cell import load_cell_file
    from stereotrack.remote.page import StationPage
    from stereotrack.remote.page_input import PageInput
    from stereotrack.remote.station import Station

    cell = load_cell_file(None)
    page_input = PageInput(cell.operator.max_speed_m_s)
    body = json.dumps({"v_world_m_s": [0.3, 0, 0], "enabled": True}).encode()
    with Station(_NoSession(), cell.name, page_input.command) as station, \
            StationPage(station, page_input, cell, port=0) as page:
        port = urlsplit(page.url).port
        base = f"http://127.0.0.1:{port}"
        # a foreign site's simple cross-origin post (what fetch(..., mode: "no-cors") sends)
        codes = {_request(base + "/input", method="POST", body=body,
                          headers={"Origin": "http://evil.example",
                                   "Content-Type": "text/plain"})[0] for _ in range(150)}
        assert codes == {403}
        # a DNS-rebinding site: its own name in Host, even with the token (it has not got it,
        # but the Host check alone refuses it)
        code, _ = _request(page.url, headers={"Host": f"evil.example:{port}"})
        assert code == 403
        code, _ = _request(base + "/figures.json", headers={"Host": f"evil.example:{port}"})
        assert code == 403
        # no token: neither the page, nor the figures, nor the picture, nor a post
        for path in ("/", "/figures.json", "/image.jpg"):
            assert _request(base + path)[0] == 403
        assert _request(base + "/input", method="POST", body=body, headers={
            "Origin": base, "Content-Type": "application/json"})[0] == 403
        assert page_input.posts == 0 and station.last_command[1] is False
        # the page's own requests, as its script makes them
        code, html = _request(page.url)
        assert code == 200 and b"station_page.js" in html
        script = f"{base}/station_page.js?token={page.guard.token}"
        code, js = _request(script)
        assert code == 200 and b"X-Stereotrack-Token" in js
        assert _request(base + "/station_page.js")[0] == 403  # the scripts want the token too
        assert _request(f"{base}/nothing.js?token={page.guard.token}")[0] == 404
        code, figures = _request(base + "/figures.json",
                                 headers={TOKEN_HEADER: page.guard.token})
        assert code == 200 and json.loads(figures)["page_refused"] >= 155
        code, _ = _request(base + "/input", method="POST", body=body, headers={
            TOKEN_HEADER: page.guard.token, "Origin": base,
            "Content-Type": "application/json"})
        assert code == 204 and page_input.posts == 1
