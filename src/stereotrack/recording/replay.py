"""Playing a recording back: the run rebuilt from its messages, its summary recomputed and
compared with the summary the run itself wrote (metadata ``run_summary``), and the run in the
browser viewer (``stereotrack replay PATH.mcap [--view]``).

* A simulator recording (:mod:`stereotrack.recording.simulation`) is rebuilt into the
  :class:`~stereotrack.sim.SimResult` it came from (every array, from the cycle and target
  messages and the metadata) and :func:`stereotrack.sim.summarize` runs on it again.
* An RSI recording (``rsi serve``, ``rsi demo``, ``cell run``) gives each robot's server
  figures again from its cycles: answers, reply latency percentiles (the same computation as
  :class:`~stereotrack.rsi.timing.samples.SampleRing`), late replies, safety clamps by kind,
  lost packets; a monitored leader's answers and reply p99.

Each figure is compared with the run's own: integers exactly, reals to 1e-9 relative (the
pointing error is recorded in degrees). The viewer plays the rebuilt run (an RSI run
resampled at the follower's cycles, the leader's joints interpolated to them).
"""

from __future__ import annotations

import json
import math
from collections import Counter
from typing import Any, NamedTuple

import numpy as np

from stereotrack.errors import InvalidInputError
from stereotrack.recording.reader import Recording

__all__ = ["ReplayCheck", "check_replay", "rebuild_simulation", "viewer_cell", "viewer_run"]


class ReplayCheck(NamedTuple):
    """One figure: the run's own value, the replay's, and whether they agree."""

    name: str
    recorded: Any
    replayed: Any
    agrees: bool


def _agree(a: Any, b: Any) -> bool:
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_agree(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple) and isinstance(b, list | tuple):  # JSON has no tuples
        return len(a) == len(b) and all(_agree(x, y) for x, y in zip(a, b, strict=True))
    if a is None or b is None:
        return a is None and b is None
    if isinstance(a, bool | str) or isinstance(b, bool | str):
        return a == b
    if isinstance(a, int) and isinstance(b, int):
        return a == b
    try:
        fa, fb = float(a), float(b)
    except (TypeError, ValueError):
        return a == b
    if math.isnan(fa) or math.isnan(fb):
        return math.isnan(fa) and math.isnan(fb)
    return math.isclose(fa, fb, rel_tol=1e-9, abs_tol=1e-12)


def check_replay(rec: Recording) -> list[ReplayCheck]:
    """The run's summary against the replay's (module docstring); empty when the recording
    carries no summary (cut off before the end)."""
    own = rec.json_metadata("run_summary")
    if own is None:
        return []
    if rec.metadata.get("simulation"):
        from stereotrack.sim.simulator import summarize

        again = summarize(rebuild_simulation(rec)).to_dict()
        return [ReplayCheck(k, own.get(k), again[k], _agree(own.get(k), again[k]))
                for k in again]
    out = []
    for role, stats in (own.get("robots") or {}).items():
        if stats.get("kind") == "monitored leader":
            again = _monitored(rec, role)
        else:
            again = _server_figures(rec, role)
        for key, value in again.items():
            mine = _lookup(stats, key)
            out.append(ReplayCheck(f"{role}.{key}", mine, value, _agree(mine, value)))
    return out


def _lookup(d: dict[str, Any], dotted: str) -> Any:
    for part in dotted.split("."):
        d = d.get(part) if isinstance(d, dict) else None  # type: ignore[assignment]
    return d


def _server_figures(rec: Recording, role: str) -> dict[str, Any]:
    """A session's figures from its cycles (StatsSummary's names)."""
    rsi = [m for _, m in rec.messages.get(f"/{role}/rsi", [])]
    us = np.array([m["reply_latency_us"] for m in rsi if m.get("reply_latency_us") is not None])
    clamps: Counter[str] = Counter()
    for _, m in rec.messages.get(f"/{role}/cycle", []):
        clamps.update(m.get("clamps") or ())
    out: dict[str, Any] = {"answered": int(us.size),
                           "late_replies": sum(1 for m in rsi if m.get("late")),
                           "clamps": dict(clamps),
                           "lost_robot_packets": int(rsi[-1]["lost_total"]) if rsi else 0}
    if us.size:
        p = np.percentile(us, [50, 90, 99, 99.9])
        out.update({"reply_latency.count": int(us.size), "reply_latency.mean_us": float(
            us.mean()), "reply_latency.p50_us": float(p[0]), "reply_latency.p90_us": float(p[1]),
            "reply_latency.p99_us": float(p[2]), "reply_latency.p999_us": float(p[3]),
            "reply_latency.max_us": float(us.max())})
    return out


def _monitored(rec: Recording, role: str) -> dict[str, Any]:
    rsi = [m for _, m in rec.messages.get(f"/{role}/rsi", [])]
    us = np.array([m["reply_latency_us"] for m in rsi if m.get("reply_latency_us") is not None])
    return {"answered": int(us.size),
            "reply_p99_us": round(float(np.percentile(us, 99)), 1) if us.size else None}


def _tuple(v: Any) -> Any:
    return tuple(v) if isinstance(v, list) else v


def rebuild_simulation(rec: Recording) -> Any:
    """The SimResult a simulator recording came from."""
    from stereotrack.sim.simulator import SimConfig, SimResult

    sim = rec.metadata.get("simulation")
    cfg = rec.json_metadata("config")
    if not sim or cfg is None:
        raise InvalidInputError("recording", "a simulator recording (simulate --record)",
                                str(rec.path))
    cfg = {k: _tuple(v) for k, v in cfg.items()}
    cfg["extra_objectives"] = ()
    config = SimConfig(**cfg)
    f = rec.trace("follower")
    K = f.t_s.size - 1
    cycles = f.cycles
    targets = [m for _, m in rec.messages.get("/target", [])]
    if len(targets) != K + 1:
        raise InvalidInputError("recording", f"{K + 1} target messages", str(len(targets)))
    leader = rec.trace("leader").q_measured_rad if sim.get("leader_simulated") == "True" else None
    clearance = (np.array([math.nan if m.get("clearance_m") is None else m["clearance_m"]
                           for m in cycles]) if sim.get("clearance") == "True" else None)
    limits = json.loads(sim.get("follower_range_rad", "null"))
    return SimResult(
        config, f.t_s, f.q_measured_rad,
        np.array([m["q_dot_rad_s"] for m in cycles[:K]], dtype=float).reshape(K, -1),
        np.array([[math.nan if x is None else x for x in m["task_error"]]
                  for m in cycles[:K]], dtype=float).reshape(K, -1),
        np.array([m["status_code"] for m in cycles[:K]], dtype=int),
        np.array([m["p_true_world_m"] for m in targets], dtype=float),
        np.array([m["p_measured_world_m"] for m in targets[:K]], dtype=float).reshape(K, 3),
        np.radians(f.pointing_error_deg), leader,
        np.array(json.loads(sim["speed_limit_rad_s"]), dtype=float),
        float(sim["wall_time_s"]), clearance,
        compiled=sim.get("compiled") == "True",
        follower_lower_rad=None if limits is None else np.array(limits[0], dtype=float),
        follower_upper_rad=None if limits is None else np.array(limits[1], dtype=float),
        follower_name=sim.get("follower_name", ""))


def viewer_cell(rec: Recording) -> Any:
    """The cell the recording's robots stood in (the shipped robots by name; else KR 16-2)."""
    import logging

    from stereotrack.robot import KNOWN_ROBOTS, load_robot
    from stereotrack.sim.cell import Cell

    robots = {}
    for role in ("follower", "leader"):
        spec = json.loads(rec.metadata.get("robots", {}).get(role, "{}") or "{}")
        name = spec.get("name", "kr16_2")
        if name not in KNOWN_ROBOTS:
            logging.getLogger(__name__).warning("robot %r is not shipped: showing a KR 16-2",
                                                name)
            name = "kr16_2"
        T = np.array(spec.get("T_world_base", np.eye(4).tolist()), dtype=float)
        robots[role] = load_robot(name, T_world_base=T)
    return Cell(robots["follower"], robots["leader"])


def viewer_run(rec: Recording, cell: Any) -> Any:
    """A SimResult to play in the viewer: the simulator's own, or an RSI run's follower cycles
    with the leader's joints interpolated to them."""
    from stereotrack.sim.simulator import SimConfig, SimResult

    if rec.metadata.get("simulation"):
        return rebuild_simulation(rec)
    f = rec.trace("follower")
    if f.t_s.size < 2:
        raise InvalidInputError("recording", "at least 2 follower cycles", str(f.t_s.size))
    t = f.t_s - f.t_s[0]
    period = float(np.median(np.diff(t)))
    q = _fill(f.q_measured_rad)
    K = t.size - 1
    q_dot = np.diff(q, axis=0) / np.maximum(np.diff(t), 1e-9)[:, None]
    targets = {m["t_s"]: m for _, m in rec.messages.get("/target", [])}
    p = np.array([_point(targets.get(ts)) for ts in f.t_s.tolist()], dtype=float)
    p = _fill(p)
    q_leader = None
    if "leader" in rec.roles():
        lt = rec.trace("leader")
        ql = _fill(lt.q_measured_rad)
        if lt.t_s.size:
            q_leader = np.column_stack([np.interp(f.t_s, lt.t_s, ql[:, j])
                                        for j in range(ql.shape[1])])
    err = np.radians(np.nan_to_num(f.pointing_error_deg, nan=0.0))
    return SimResult(SimConfig(scenario="tracking", period_s=period), t, q, q_dot,
                     np.zeros((K, 2)), np.zeros(K, dtype=int), p, p[:K], err, q_leader,
                     cell.follower.speed_limit_rad_s, 0.0, None)


def _point(m: dict[str, Any] | None) -> list[float]:
    for key in ("p_measured_world_m", "p_estimated_world_m", "p_true_world_m"):
        v = None if m is None else m.get(key)
        if v is not None and all(x is not None for x in v):
            return v
    return [math.nan] * 3


def _fill(a: np.ndarray) -> np.ndarray:
    """Rows with NaN take the previous good row (the first good one at the start)."""
    a = a.copy()
    good = np.all(np.isfinite(a), axis=1)
    if not good.any():
        return np.nan_to_num(a)
    last = a[np.argmax(good)].copy()
    for k in range(a.shape[0]):
        if good[k]:
            last = a[k]
        else:
            a[k] = last
    return a
