"""``stereotrack bench``: the control cycle's cost, side by side with the reference, pink and mink.

All candidates run on the KR 16-2 with the same inputs (seeded random configurations, targets
1-2.5 m in front of the camera and target velocities), interleaved in rounds so that a change
in the machine's load affects every candidate alike. Each call is timed on its own
(``perf_counter_ns``, its ~0.05 us included), with Python's garbage collector off during the
timing, as a real-time loop would run:

* fast step: ``FastPointingController.step_into`` (stereographic task, target velocity,
  null-space joint centring, joint-range loop, speed saturation), median, p99, p99.9; the
  table also shows ``step_unchecked`` (the same cycle returning a ControlStep);
* reference step: ``PointingController.step_unchecked`` (numpy on Pinocchio), same settings;
* pink: ``solve_ik`` (FrameTask + PostureTask, daqp); mink: ``solve_ik`` (LookAtTask +
  PostureTask + limits, daqp), both null when not installed (``pip install '.[bench]'``);
* the simulator's closed loop (``run_follower_fast``) and the batch (``run_batch``) in cycles
  per second, best of three; ``stereotrack --help``'s start-up in a subprocess, median of five;
* the collision-avoiding cycle over a crossing run's states (:mod:`stereotrack.collision.
  safe_bench`): the compiled SafePointingController (every cycle, and the priority-switched
  ones), its reference path, and mink's CollisionAvoidanceLimit cycle on the same capsules
  (null without the bench extra);
* the marker measurement per stereo pair (:mod:`stereotrack.vision.pair_cost`: detection in
  both eyes, triangulation, fit) at the simulated camera's resolution (the shipped cell file's
  rig scaled to 640 px wide) with its marker: median and p99 ms (wall) over ``calls / 1000``
  pairs (at least 10), their count, the median CPU ms, the size and the pairs accepted.
"""

from __future__ import annotations

import argparse
import json
import math
import time
from typing import TYPE_CHECKING, Any

from stereotrack.cli.arguments import seed
from stereotrack.cli.robot_arguments import add_robot_arguments
from stereotrack.extra_install import install_command

__all__ = ["register"]

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    import numpy as np

    from stereotrack.fast import FastPointingController
    from stereotrack.robot import Robot

    Inputs = Sequence[tuple[np.ndarray, np.ndarray, np.ndarray, Any]]


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="time the control cycle against the reference, pink, mink",
                       description="Measure the fast control cycle, the reference step, pink "
                       "and mink cycles (interleaved), the simulator's and the batch's "
                       "throughput and the command's start-up time.")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--calls", type=int, default=100_000, help=argparse.SUPPRESS)
    p.add_argument("--seed", type=seed, default=0, help="seed of the random inputs (default 0)")
    add_robot_arguments(p)
    p.set_defaults(func=run)


def _inputs(robot: Robot, rng: np.random.Generator, count: int) -> Inputs:
    """Configurations, targets in front of the camera, target velocities, look-at poses."""
    import numpy as np
    import pinocchio as pin

    from stereotrack.fast.peers import look_at_rotation

    mid = 0.5 * (robot.lower_rad + robot.upper_rad)
    half = 0.5 * (robot.upper_rad - robot.lower_rad)
    home = np.radians([0.0, -90.0, 90.0, 0.0, 45.0, 0.0]) if robot.name == "kr16_2" else mid
    out = []
    while len(out) < count:
        q = np.clip(home + rng.normal(scale=0.3, size=home.size), mid - 0.9 * half,
                    mid + 0.9 * half)
        x, R = robot.camera_pose(q)
        d = rng.normal(size=3)
        d = R[:, 2] + 0.5 * d / np.linalg.norm(d)
        u = d / np.linalg.norm(d)
        p = x + rng.uniform(1.0, 2.5) * u
        p_dot = rng.normal(scale=0.3, size=3)
        pose = pin.SE3(look_at_rotation(R, u), x)
        out.append((np.ascontiguousarray(q), np.ascontiguousarray(p), p_dot, pose))
    return out


def _percentiles_us(ns: list[int]) -> dict[str, float] | None:
    import numpy as np

    if not ns:
        return None
    a = np.asarray(ns, dtype=float) / 1e3
    return {"median": float(np.median(a)), "p99": float(np.percentile(a, 99)),
            "p999": float(np.percentile(a, 99.9))}


def _time_calls(
    fn: Callable[..., Any], args: Sequence[tuple[Any, ...]], count: int, start: int,
    sink: list[int],
) -> None:
    """Call fn(*args[i]) for count inputs from start on, each timed on its own."""
    clock = time.perf_counter_ns
    m = len(args)
    for i in range(start, start + count):
        a = args[i % m]
        t0 = clock()
        fn(*a)
        sink.append(clock() - t0)


def _help_startup_s(runs: int = 5) -> float:
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    script = Path(sys.executable).with_name("stereotrack")
    cmd = [str(script)] if script.exists() else [shutil.which("stereotrack") or "stereotrack"]
    if not Path(cmd[0]).exists():
        cmd = [sys.executable, "-m", "stereotrack.cli.main"]
    times = []
    for _ in range(runs):
        t0 = time.perf_counter()
        subprocess.run([*cmd, "--help"], check=True, capture_output=True)
        times.append(time.perf_counter() - t0)
    return sorted(times)[len(times) // 2]


def _throughput(
    robot: Robot, fast: FastPointingController, rng: np.random.Generator, calls: int
) -> tuple[float, float]:
    import numpy as np

    from stereotrack.fast.batch import run_batch
    from stereotrack.fast.follower import run_follower_fast

    K = max(calls, 1000)
    t = np.arange(K) * fast.period_s
    w = 2.0 * np.pi * np.array([0.13, 0.09, 0.17])
    p = np.array([1.8, 0.0, 1.2]) + np.array([0.3, 0.5, 0.2]) * np.sin(w * t[:, None])
    p_dot = np.array([0.3, 0.5, 0.2]) * w * np.cos(w * t[:, None])
    mid = 0.5 * (robot.lower_rad + robot.upper_rad)
    q0 = np.radians([0.0, -90.0, 90.0, 0.0, 45.0, 0.0]) if robot.name == "kr16_2" else mid
    sim = []
    for _ in range(3):
        t0 = time.perf_counter()
        run_follower_fast(fast, q0, p, p_dot)
        sim.append(K / (time.perf_counter() - t0))
    N, steps = max(calls // 10, 200), 200
    half = 0.5 * (robot.upper_rad - robot.lower_rad)
    Q0 = mid + rng.uniform(-0.8, 0.8, size=(N, robot.n_joints)) * half
    P = np.array([1.5, 0.0, 1.0]) + rng.normal(scale=0.7, size=(N, 3))
    batch = []
    for _ in range(3):
        t0 = time.perf_counter()
        run_batch(fast, Q0, P, steps)
        batch.append(N * steps / (time.perf_counter() - t0))
    return max(sim), max(batch)


def _ratio(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a / b


def run(args: argparse.Namespace) -> int:
    import gc
    import logging

    import numpy as np

    from stereotrack.cli.robot_arguments import robot_from_args
    from stereotrack.controller import PointingController
    from stereotrack.errors import InvalidInputError
    from stereotrack.fast import FastPointingController
    from stereotrack.fast.peers import mink_cycle, missing, pink_cycle
    from stereotrack.objectives import JointCentring
    from stereotrack.tasks import make_task

    if args.calls < 20:
        raise InvalidInputError("--calls", "at least 20", f"{args.calls}")
    log = logging.getLogger("stereotrack.bench")
    robot = robot_from_args(args)
    period_s, gain = 0.004, 2.0
    reference = PointingController(robot, make_task("stereographic"), gain_per_s=gain,
                                   period_s=period_s, speed_limit_fraction=0.5,
                                   objectives=[JointCentring(robot.lower_rad, robot.upper_rad)])
    fast = FastPointingController.from_reference(reference)
    if not fast.compiled:
        log.warning("the compiled path cannot take %s (%s): the fast rows time the reference "
                    "path", robot.name, fast.fallback_reason)
    rng = np.random.default_rng(args.seed)
    inputs = _inputs(robot, rng, 512)
    q0 = inputs[0][0]
    out = np.empty(robot.n_joints)

    short = [(q, p, v) for q, p, v, _ in inputs]
    candidates = {  # name: (function, its arguments per input, calls)
        "fast": (fast.step_into, [(q, p, v, out) for q, p, v, _ in inputs], args.calls),
        "fast_step": (fast.step_unchecked, short, max(args.calls // 20, 20)),
        "reference": (reference.step_unchecked, short, max(args.calls // 20, 20)),
    }
    absent = {}
    for name, make, mods in (
        ("pink", lambda: pink_cycle(robot, q0, period_s), ("pink", "qpsolvers", "daqp")),
        ("mink", lambda: mink_cycle("kr16_2", q0, period_s, gain)
         if robot.name == "kr16_2" else None, ("mink", "mujoco", "qpsolvers", "daqp")),
    ):
        cycle = make()
        if cycle is None and name == "mink" and robot.name != "kr16_2":
            absent[name] = ["a MuJoCo model of this robot (the KR 16-2 only)"]
        elif cycle is None:
            absent[name] = missing(*mods)
            log.warning("%s not installed (missing %s): its row is null; install the extra "
                        "'bench' with %s", name, ", ".join(absent[name]),
                        install_command("bench"))
        else:
            candidates[name] = (cycle, inputs, max(args.calls // 50, 20))
    samples: dict[str, list[int]] = {name: [] for name in candidates}
    for fn, fn_args, _ in candidates.values():  # warm-up: caches, lazy imports, first solves
        _time_calls(fn, fn_args, 20, 0, [])
    rounds = 20
    gc.collect()
    gc.disable()
    try:
        for r in range(rounds):
            for name, (fn, fn_args, total) in candidates.items():
                per = total // rounds + (1 if r < total % rounds else 0)
                _time_calls(fn, fn_args, per, r * (total // rounds), samples[name])
    finally:
        gc.enable()
    stats = {name: _percentiles_us(s) for name, s in samples.items()}
    sim, batch = _throughput(robot, fast, rng, args.calls)
    safe = _safe_bench(args.calls)
    vision = _vision_bench(args.calls)
    median = {name: (s["median"] if s else None) for name, s in stats.items()}
    fast_us = median["fast"]
    result = {
        "step_us": stats["fast"],
        "reference_step_us": median["reference"],
        "pink_step_us": median.get("pink"),
        "mink_step_us": median.get("mink"),
        "speedup_vs_reference": _ratio(median["reference"], fast_us),
        "speedup_vs_pink": _ratio(median.get("pink"), fast_us),
        "speedup_vs_mink": _ratio(median.get("mink"), fast_us),
        "sim_cycles_per_s": sim,
        "batch_cycles_per_s": batch,
        "help_startup_s": _help_startup_s(),
        **safe,
        **vision,
        "robot": robot.name,
        "compiled_path": fast.compiled,
    }
    if args.json:
        print(json.dumps(result))
        return 0
    _print_table(result, stats, samples, absent)
    return 0


def _print_table(
    result: dict[str, Any], stats: dict[str, Any], samples: dict[str, list[int]],
    absent: dict[str, list[str]],
) -> None:
    import numba

    def fmt(v: float | None, unit: str = "") -> str:
        return "null" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.3g}{unit}"

    print(f"{result['robot']} ({'compiled' if result['compiled_path'] else 'reference'} path), "
          "stereographic task + target velocity + joint centring + speed limit")
    print(f"{'candidate':<12}{'calls':>8}{'median':>10}{'p99':>10}{'p99.9':>10}  [us]")
    for name in ("fast", "fast_step", "reference", "pink", "mink"):
        s = stats.get(name)
        if s is None:
            why = ", ".join(absent.get(name, [])) or "n/a"
            print(f"{name:<12}{'-':>8}{'null':>10}  (not installed: {why})")
            continue
        print(f"{name:<12}{len(samples[name]):>8}{s['median']:>10.2f}{s['p99']:>10.2f}"
              f"{s['p999']:>10.2f}")
    print("(fast: step_into; fast_step: step_unchecked, building the ControlStep like the "
          "reference)")
    print(f"speed-up vs reference {fmt(result['speedup_vs_reference'], 'x')}, "
          f"vs pink {fmt(result['speedup_vs_pink'], 'x')}, "
          f"vs mink {fmt(result['speedup_vs_mink'], 'x')}")
    print(f"simulator: {result['sim_cycles_per_s']:,.0f} cycles/s (one core)")
    print(f"batch: {result['batch_cycles_per_s']:,.0f} cycles/s "
          f"({numba.get_num_threads()} threads)")
    print(f"stereotrack --help: {result['help_startup_s']:.3f} s")
    _print_safe(result, fmt)
    _print_vision(result)


def _vision_bench(calls: int) -> dict[str, Any]:
    from stereotrack.cell import default_cell_file
    from stereotrack.vision.pair_cost import pair_cost

    c = pair_cost(default_cell_file(), max(calls // 1000, 10))
    return {"vision_pair_ms": {"median": c["median"], "p99": c["p99"]},
            "vision_pairs": c["count"], "vision_pair_cpu_ms": c["cpu_median"],
            "vision_pair_size_px": c["size_px"], "vision_pairs_accepted": c["accepted"]}


def _print_vision(result: dict[str, Any]) -> None:
    w, h = result["vision_pair_size_px"]
    p = result["vision_pair_ms"]
    print(f"marker measurement per stereo pair (detection + triangulation + fit, 2 x {w}x{h}): "
          f"median {p['median']:.2f} ms, p99 {p['p99']:.2f} ms over {result['vision_pairs']} "
          f"pairs ({result['vision_pairs_accepted']} accepted), CPU median "
          f"{result['vision_pair_cpu_ms']:.2f} ms")


def _safe_bench(calls: int) -> dict[str, Any]:
    from stereotrack.collision.safe_bench import percentiles_us, safe_cycle_bench

    b = safe_cycle_bench(safe_calls=max(calls // 5, 200), reference_calls=max(calls // 100, 20),
                         mink_calls=max(calls // 100, 20))
    safe = percentiles_us(b.safe_ns)
    mink = percentiles_us(b.mink_ns)
    return {
        "safe_step_us": safe,
        "switched_step_us": percentiles_us(b.switched_ns, p999=False),
        "reference_safe_step_us": percentiles_us(b.reference_ns),
        "reference_switched_step_us": percentiles_us(b.reference_switched_ns, p999=False),
        "mink_safe_step_us": None if mink is None else mink["median"],
        "mink_safe_step_p99_us": None if mink is None else mink["p99"],
        "speedup_safe_vs_mink": _ratio(None if mink is None else mink["median"],
                                       None if safe is None else safe["median"]),
        "speedup_safe_vs_reference": _ratio(percentiles_us(b.reference_ns)["median"],
                                            None if safe is None else safe["median"]),
        "safe_pairs": b.n_pairs,
        "mink_safe_pairs": b.mink_pairs,
    }


def _print_safe(result: dict[str, Any], fmt: Callable[..., str]) -> None:
    print(f"collision-avoiding cycle, crossing run, {result['safe_pairs']} pairs "
          f"(mink: {result['mink_safe_pairs']})")
    print(f"{'candidate':<22}{'median':>10}{'p99':>10}{'p99.9':>10}  [us]")
    rows = (("safe (compiled)", result["safe_step_us"]),
            ("switched (compiled)", result["switched_step_us"]),
            ("safe (reference)", result["reference_safe_step_us"]),
            ("switched (reference)", result["reference_switched_step_us"]))
    for name, s in rows:
        if s is None:
            print(f"{name:<22}{'null':>10}")
            continue
        print(f"{name:<22}{s['median']:>10.2f}{s['p99']:>10.2f}"
              f"{s.get('p999', float('nan')):>10.2f}")
    print(f"{'mink (collision)':<22}{fmt(result['mink_safe_step_us']):>10}"
          f"{fmt(result['mink_safe_step_p99_us']):>10}")
    print(f"safe cycle speed-up vs mink {fmt(result['speedup_safe_vs_mink'], 'x')}, "
          f"vs its reference path {fmt(result['speedup_safe_vs_reference'], 'x')}")
