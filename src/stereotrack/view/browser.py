"""Headless Chromium driven over the DevTools protocol: open a page, read it, screenshot it.

Used by the browser test and to make the documentation's screenshots. Chromium starts with a
fresh profile in a temporary directory, no network services of its own, and WebGL on the CPU
through ANGLE's SwiftShader (Debian's Chromium 156 falls back to it by itself under
``--headless --disable-gpu``; ``--enable-unsafe-swiftshader`` keeps that working in versions
that only allow the fallback when asked). It listens for DevTools on a port of its choosing on
127.0.0.1 (read from the profile's ``DevToolsActivePort``); commands go over one WebSocket (the
``websockets`` package, a dependency of viser) in flat sessions (``Target.attachToTarget``).
"""

from __future__ import annotations

import base64
import io
import itertools
import json
import logging
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from stereotrack.errors import StereotrackError
from stereotrack.view.extras import require

__all__ = ["CHROMIUM_FLAGS", "BrowserError", "HeadlessChromium", "find_chromium"]

log = logging.getLogger(__name__)

CHROMIUM_FLAGS = (
    "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--enable-unsafe-swiftshader", "--hide-scrollbars",
    "--mute-audio", "--remote-debugging-address=127.0.0.1", "--remote-debugging-port=0",
)

_BINARIES = ("chromium", "chromium-browser", "google-chrome", "google-chrome-stable")


class BrowserError(StereotrackError):
    """Chromium is missing, did not start, or a DevTools command failed or timed out."""


def find_chromium() -> str | None:
    """The path of a Chromium (or Chrome) binary on PATH, or None."""
    for name in _BINARIES:
        path = shutil.which(name)
        if path:
            return path
    return None


class HeadlessChromium:
    """A headless Chromium with one page (a context manager; :meth:`close` ends it).

    Args:
        width_px, height_px: the page's viewport.
        binary: the browser (default: :func:`find_chromium`).
        timeout_s: how long to wait for the browser and for each command.
    """

    def __init__(self, width_px: int = 1280, height_px: int = 800, binary: str | None = None,
                 timeout_s: float = 60.0) -> None:
        binary = binary or find_chromium()
        if binary is None:
            raise BrowserError("no Chromium found (looked for " + ", ".join(_BINARIES) + ")")
        self.timeout_s = timeout_s
        self._ids = itertools.count(1)
        self._dir = Path(tempfile.mkdtemp(prefix="stereotrack-chromium-"))
        self._log = open(self._dir / "chromium.log", "wb")  # noqa: SIM115 (closed in close())
        self._proc: subprocess.Popen[bytes] | None = subprocess.Popen(
            [binary, *CHROMIUM_FLAGS, f"--user-data-dir={self._dir / 'profile'}",
             f"--window-size={width_px},{height_px}", "about:blank"],
            stdout=self._log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self._ws: Any = None
        try:
            self._connect(width_px, height_px)
        except BaseException:
            self.close()
            raise

    def _connect(self, width_px: int, height_px: int) -> None:
        client = require("websockets.sync.client", "view", "driving Chromium")
        port_file = self._dir / "profile" / "DevToolsActivePort"
        deadline = time.monotonic() + self.timeout_s
        while not port_file.is_file() or len(port_file.read_text().splitlines()) < 2:
            if self._proc is not None and self._proc.poll() is not None:
                raise BrowserError(f"Chromium exited with status {self._proc.returncode}: "
                                   f"{self.log_tail()}")
            if time.monotonic() > deadline:
                raise BrowserError(f"Chromium did not open DevTools in {self.timeout_s:g} s")
            time.sleep(0.05)
        port, path = port_file.read_text().splitlines()[:2]
        self._closed_error = require("websockets.exceptions", "view",
                                     "driving Chromium").ConnectionClosed
        self._ws = client.connect(f"ws://127.0.0.1:{port}{path}", max_size=None,
                                  open_timeout=self.timeout_s)
        target = self._call("Target.createTarget", {"url": "about:blank"})["targetId"]
        self._session = self._call("Target.attachToTarget",
                                   {"targetId": target, "flatten": True})["sessionId"]
        self.command("Page.enable")
        self.command("Emulation.setDeviceMetricsOverride", {
            "width": width_px, "height": height_px, "deviceScaleFactor": 1, "mobile": False})

    def log_tail(self, n_chars: int = 2000) -> str:
        """The end of Chromium's own output (for error messages)."""
        try:
            return (self._dir / "chromium.log").read_text(errors="replace")[-n_chars:]
        except OSError:
            return ""

    # -- protocol ------------------------------------------------------------------------------
    def _call(self, method: str, params: dict | None = None, session: str | None = None
              ) -> dict:
        msg_id = next(self._ids)
        msg: dict[str, Any] = {"id": msg_id, "method": method, "params": params or {}}
        if session is not None:
            msg["sessionId"] = session
        self._ws.send(json.dumps(msg))
        deadline = time.monotonic() + self.timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise BrowserError(f"DevTools {method}: no answer in {self.timeout_s:g} s")
            try:
                reply = json.loads(self._ws.recv(timeout=remaining))
            except TimeoutError:
                continue
            if reply.get("id") != msg_id:
                continue  # an event, or the answer to something else
            if "error" in reply:
                raise BrowserError(f"DevTools {method}: {reply['error'].get('message')}")
            return reply.get("result", {})

    def command(self, method: str, params: dict | None = None) -> dict:
        """A DevTools command to the page; its result."""
        return self._call(method, params, self._session)

    # -- page ----------------------------------------------------------------------------------
    def open(self, url: str) -> None:
        self.command("Page.navigate", {"url": url})

    def evaluate(self, expression: str) -> Any:
        """A JavaScript expression's value in the page (promises awaited)."""
        result = self.command("Runtime.evaluate", {"expression": expression,
                                                   "returnByValue": True, "awaitPromise": True})
        if "exceptionDetails" in result:
            raise BrowserError(f"JavaScript error in {expression!r}: "
                               f"{result['exceptionDetails'].get('text')}")
        return result.get("result", {}).get("value")

    def wait_for(self, expression: str, timeout_s: float = 30.0, poll_s: float = 0.2) -> Any:
        """Evaluate until the value is truthy; it, or BrowserError after timeout_s."""
        deadline = time.monotonic() + timeout_s
        while True:
            value = self.evaluate(expression)
            if value:
                return value
            if time.monotonic() > deadline:
                raise BrowserError(f"page: {expression!r} still false after {timeout_s:g} s")
            time.sleep(poll_s)

    def screenshot(self) -> np.ndarray:
        """The viewport as an (H, W, 3) uint8 image."""
        from PIL import Image

        data = self.command("Page.captureScreenshot", {"format": "png"})["data"]
        return np.asarray(Image.open(io.BytesIO(base64.b64decode(data))).convert("RGB"))

    # -- lifetime ------------------------------------------------------------------------------
    def close(self) -> None:
        if self._ws is not None:
            try:
                self._call("Browser.close")
            except (BrowserError, OSError, self._closed_error) as exc:
                log.debug("Browser.close: %s", exc)  # the browser may hang up first
            self._ws.close()
            self._ws = None
        if self._proc is not None:
            try:
                self._proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self._proc.kill()
                self._proc.wait(timeout=10)
            self._proc = None
        self._log.close()
        shutil.rmtree(self._dir, ignore_errors=True)

    def __enter__(self) -> HeadlessChromium:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
