"""The soak's cell as processes: the cell server, two emulated controllers, the station, and
the link emulator (threads here) between the station and the cell.

    station (process) --udp--> link emulator (here) --udp--> cell server (process) <--udp-->
                                                             follower, leader (a process each)

:class:`SoakCell` starts them, kills and restarts each (SIGKILL: a crash, not a shutdown),
asks the cell for its :class:`~stereotrack.soak.cell_process.CellStatus`, and keeps each
controller process's :class:`~stereotrack.soak.controller.Progress` (a collector thread), so
that the figures of a killed controller up to its last progress stay.
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import multiprocessing as mp
import os
import signal
import socket
import threading
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.errors import StereotrackError
from stereotrack.soak.trace_file import TraceFile

__all__ = ["ControllerRun", "SoakCell"]

log = logging.getLogger(__name__)

_START_TIMEOUT_S = 120.0
_START_LIMIT_S = 900.0
"""A process that is alive is waited for this long to say it is ready (a fresh install's first
run compiles the fast control cycle first: a minute, several on a loaded machine)."""
LINK_DELAY_S = 0.02
LINK_JITTER_S = 0.005
ROLES = ("follower", "leader")


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class ControllerRun:
    """One RSI session of a controller process: its figures as last reported, its leader
    trace."""

    role: str
    pid: int
    started_s: float
    session: int = 0
    """The process's RSI session (a controller starts RSI again after it stopped)."""
    progress: Any = None
    trace: TraceFile | None = None
    """The leader's trace rows (t [s, perf_counter], q_actual, q_command), on disk
    (:mod:`stereotrack.soak.trace_file`: the soak's memory stays flat)."""
    killed: bool = False
    ended: bool = False


class SoakCell:
    """Args: cell: the cell file; folder: the recordings' folder; seed: the operator's."""

    def __init__(self, cell: Any, folder: Path, seed: int = 0, record_options: Any = None) -> None:
        from stereotrack.remote.relay import LinkSettings

        self.cell = cell
        self.folder = Path(folder)
        self.seed = seed
        self.record_options = record_options
        self.ctx = mp.get_context("spawn")
        self.ports = (free_udp_port(), free_udp_port())
        self.source_ports = {"follower": free_udp_port(), "leader": free_udp_port()}
        self.zenoh_port = free_udp_port()
        self.link_settings = LinkSettings(delay_s=LINK_DELAY_S, jitter_s=LINK_JITTER_S,
                                          seed=seed)
        self.relay: Any = None
        self.runs: list[ControllerRun] = []
        self.unscheduled: list[tuple[str, str]] = []
        """Controllers whose RSI stopped on their own (role, why), started again."""
        self.station_starts = 0
        self.done: Any = None
        self._procs: dict[str, Any] = {}
        self._pipes: dict[str, Any] = {}
        self._stops: dict[str, Any] = {}
        self._lock = threading.Lock()
        self._collecting = threading.Event()
        self._collector: threading.Thread | None = None
        self._epoch_s = time.perf_counter()
        self._ending = False
        self._traces = 0

    # -- start -------------------------------------------------------------------------------
    def start(self) -> None:
        from stereotrack.remote.relay import LinkEmulator
        from stereotrack.soak.cell_process import RT_PRIORITY, cell_main

        parent, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=cell_main, name="soak-cell", args=(  # its writer: a child
            self.cell, f"udp/127.0.0.1:{self.zenoh_port}", self.ports, str(self.folder),
            self.record_options, child))
        proc.start()
        child.close()
        self._procs["cell"], self._pipes["cell"] = proc, parent
        if _ready(parent, proc) != "ready":
            raise StereotrackError("the soak's cell server did not start")
        self.relay = LinkEmulator(("127.0.0.1", self.zenoh_port), self.link_settings,
                                  rt_priority=RT_PRIORITY).start()
        self._collector = threading.Thread(target=self._collect, name="soak-collector",
                                           daemon=True)
        self._collector.start()
        for role in ROLES:
            self.start_controller(role)
        self.start_station()

    def start_controller(self, role: str) -> ControllerRun:
        from stereotrack.cell.dry_run import emulator_config
        from stereotrack.soak.controller import controller_main

        spec = self.cell.follower if role == "follower" else self.cell.leader
        config = emulator_config(spec)
        if role == "leader":
            config = dataclasses.replace(config, ipoc_start=7_000_000)
        parent, child = self.ctx.Pipe()
        stop = self.ctx.Event()
        phase = 0.0 if role == "follower" else spec.period_s / 2
        target = ("127.0.0.1", self.ports[ROLES.index(role)])
        proc = self.ctx.Process(target=controller_main, name=f"soak-{role}", daemon=True,
                                args=(config, spec.model, target, self.source_ports[role], child,
                                      stop, phase, self._epoch_s))
        proc.start()
        child.close()
        if _ready(parent, proc) != "ready":
            raise StereotrackError(f"the soak's {role} controller did not start")
        run = ControllerRun(role, proc.pid, time.perf_counter())
        with self._lock:
            self._procs[role], self._pipes[role], self._stops[role] = proc, parent, stop
            self.runs.append(run)
        return run

    def start_station(self) -> None:
        from stereotrack.soak.station import station_main

        parent, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=station_main, name="soak-station", daemon=True, args=(
            self.cell, f"udp/127.0.0.1:{self.relay.address[1]}", self.seed + self.station_starts,
            child))
        proc.start()
        child.close()
        self.station_starts += 1
        self._procs["station"], self._pipes["station"] = proc, parent

    def station_up(self, timeout_s: float = _START_TIMEOUT_S) -> bool:
        """Wait for the station's first figures (the cell's status came through the link)."""
        pipe = self._pipes["station"]
        return bool(pipe.poll(timeout_s) and pipe.recv() is not None)

    def station_command(self, *msg: Any) -> Any:
        pipe = self._pipes["station"]
        pipe.send(msg)
        return pipe.recv() if pipe.poll(30.0) else None

    # -- the controllers' figures ------------------------------------------------------------
    def _collect(self) -> None:
        from multiprocessing.connection import wait

        while not self._collecting.is_set():
            with self._lock:
                pipes = {self._pipes[r]: r for r in ROLES if r in self._pipes}
                current = {r: run for run in self.runs for r in ROLES if run.role == r}
            ready = wait(list(pipes), timeout=0.1) if pipes else []
            for conn in ready:
                role = pipes[conn]
                run = current[role]
                try:
                    p = conn.recv()
                except (EOFError, OSError):
                    run.ended = True
                    with self._lock:
                        if self._pipes.get(role) is conn:
                            del self._pipes[role]
                    continue
                if p.session != run.session:  # RSI started again in the same process
                    run = ControllerRun(role, run.pid, time.perf_counter(), p.session)
                    with self._lock:
                        self.runs.append(run)
                run.progress = p
                if p.final and p.stop_reason not in (None, "stop_requested"):
                    why = (f"{p.fault or p.stop_reason} after {p.cycles} cycles, {p.late} late "
                           f"({p.overruns} of them its own overruns)")
                    log.warning("soak: the %s controller's RSI stopped on its own (%s): the "
                                "program starts it again", role, why)
                    self.unscheduled.append((role, why))
                if role == "leader" and p.trace:  # to disk: an hour's rows are 19 MB
                    rows = np.array(p.trace, dtype=float)
                    if run.trace is None:
                        run.trace = TraceFile(self.folder / f"leader-trace-{self._traces:03d}"
                                              ".f64", rows.shape[1])
                        self._traces += 1
                    run.trace.append(rows)
                if p.final:
                    run.ended = True
            if not pipes:
                time.sleep(0.1)

    def current_run(self, role: str) -> ControllerRun:
        with self._lock:
            return [r for r in self.runs if r.role == role][-1]

    def supervise(self) -> None:
        """Start a new controller process where one ended on its own (not killed by a fault);
        said in the report. (RSI stopping on its own is restarted in the process itself.)"""
        if self._ending:
            return
        for role in ROLES:
            run = self.current_run(role)
            proc = self._procs[role]
            if run.killed or proc.is_alive():
                continue
            proc.join(1.0)
            log.warning("soak: the %s controller's process ended (exit code %s): starting a "
                        "new one", role, proc.exitcode)
            self.unscheduled.append((role, f"process ended, exit code {proc.exitcode}"))
            self.start_controller(role)

    def controllers_up(self) -> bool:
        """Both controllers' current processes run."""
        return all(self._procs[r].is_alive() for r in ROLES)

    # -- faults ------------------------------------------------------------------------------
    def kill(self, name: str) -> int:
        """SIGKILL a process of the cell (``follower``, ``leader``, ``station``); its pid."""
        proc = self._procs[name]
        if name in ROLES:
            self.current_run(name).killed = True
        os.kill(proc.pid, signal.SIGKILL)
        proc.join(10.0)
        return int(proc.pid)

    def pids(self, status: Any = None) -> dict[str, int | None]:
        out: dict[str, int | None] = {"soak": os.getpid()}
        for name, proc in self._procs.items():
            out[name] = proc.pid if proc.is_alive() else None
        if status is not None:
            out["writer"] = status.writer_pid
        return out

    def status(self) -> Any:
        """The cell's :class:`~stereotrack.soak.cell_process.CellStatus` now."""
        pipe = self._pipes["cell"]
        pipe.send(("status",))
        while True:
            if not pipe.poll(60.0):
                raise StereotrackError("the soak's cell server does not answer")
            tag, st = pipe.recv()
            if tag == "done":
                self.done = st
            if tag in ("status", "done"):
                return st

    # -- the end -----------------------------------------------------------------------------
    def stop(self) -> Any:
        """Brake both robots to rest, Stop, then everything ends; the cell's last status."""
        self._ending = True
        pipe = self._pipes.get("cell")
        last = None
        try:
            if pipe is not None and self._procs["cell"].is_alive():
                t_end = time.perf_counter() + 60.0
                with contextlib.suppress(EOFError, OSError):  # the cell died: its status is gone
                    pipe.send(("stop",))
                    while time.perf_counter() < t_end and pipe.poll(5.0):
                        tag, st = pipe.recv()
                        last = st or last
                        if tag == "done":
                            break
            if "station" in self._procs and self._procs["station"].is_alive():
                self.station_command("stop")
        finally:
            for stop in self._stops.values():
                stop.set()
            for name, proc in self._procs.items():
                proc.join(10.0 if name == "station" else 60.0)
                if proc.is_alive():
                    proc.terminate()
                    proc.join(5.0)
            time.sleep(0.3)
            self._collecting.set()
            if self._collector is not None:
                self._collector.join(5.0)
            if self.relay is not None:
                self.relay.close()
        return last


def _ready(pipe: Any, proc: Any) -> Any:
    """What a starting process first says (``"ready"`` or ``("ready", ...)``: its first item),
    waited for while it is alive, up to :data:`_START_LIMIT_S`; None if it ended or was silent."""
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < _START_LIMIT_S:
        if pipe.poll(1.0):
            try:
                said = pipe.recv()
            except EOFError:
                return None
            return said[0] if isinstance(said, tuple) else said
        if not proc.is_alive():
            return None
    return None
