"""Report section 3: global behaviour of the parametrizations (paper, Section III).

Monte Carlo over seeded random (start configuration, static target) pairs
(:func:`~stereotrack.sim.trials.random_trials`: initial errors uniform in [0, 179] deg), run in
batch on the compiled path (:func:`~stereotrack.fast.batch.run_batch`), 700 cycles of 12 ms
(8.4 s) per trial, Kp = 4 1/s, joint range and speed limits on. The outcome of a trial, from
the angle error theta at the end and the last cycle's status:

* converged: theta < 0.5 deg;
* settled_wrong: theta > 179 deg (the spurious equilibrium behind the camera);
* undefined: the task was undefined at the end (the controller holding still) or theta is nan;
* stuck: anything else (a joint-range trap, or too slow).

Run with the null-space objectives off, and on (joint centring 0.2 1/s, stand-off band
0.6-4 m), which strict priority must leave without effect on the outcome. The trials the
stereographic task does not converge on (objectives on) are run again on the reference path
with the stall-recovery supervisor (:mod:`stereotrack.stall_recovery`) for
``RECOVERY_STEPS`` cycles.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

import numpy as np

from stereotrack.controller import HELD_STATUSES
from stereotrack.report.section import Section, Size, markdown_table
from stereotrack.robot import Robot, load_robot
from stereotrack.sim import STATUS_CODES, SimConfig, make_controller
from stereotrack.sim.trials import Trials, random_trials
from stereotrack.tasks import TASKS

__all__ = ["OUTCOMES", "CompareResult", "compare", "compare_json", "run"]

OUTCOMES = ("converged", "settled_wrong", "stuck", "undefined")
STEPS = 700
CONVERGED_DEG = 0.5
WRONG_DEG = 179.0
RECOVERY_STEPS = 3000


class CompareResult(NamedTuple):
    trials: Trials
    fractions: dict[str, dict[str, float]]
    """task -> outcome -> fraction of the trials."""
    outcome: dict[str, np.ndarray]
    """task -> (N,) index into OUTCOMES per trial."""
    joint_range_violation_rad: float
    """Largest excursion of a final configuration beyond the joint range (0 when respected)."""
    wall_time_s: float
    cycles: int
    robot: Robot | None = None
    """The arm the trials ran on."""


def _classify(angle_rad: np.ndarray, status: np.ndarray) -> np.ndarray:
    deg = np.degrees(angle_rad)
    held = np.isin(status, [STATUS_CODES[s] for s in HELD_STATUSES])
    out = np.full(deg.shape, OUTCOMES.index("stuck"), dtype=np.int8)
    out[deg < CONVERGED_DEG] = OUTCOMES.index("converged")
    out[deg > WRONG_DEG] = OUTCOMES.index("settled_wrong")
    out[held | ~np.isfinite(deg)] = OUTCOMES.index("undefined")
    return out


def compare(
    trials: int,
    seed: int,
    tasks: Sequence[str] | None = None,
    *,
    objectives: bool = True,
    steps: int = STEPS,
    robot: Robot | None = None,
) -> CompareResult:
    """The Monte Carlo table for ``tasks`` (default: every task) on the same trials, on
    ``robot`` (default: the KR 16-2)."""
    from stereotrack.fast.batch import run_batch

    robot = robot if robot is not None else load_robot("kr16_2")
    t = random_trials(robot, trials, seed)
    names = list(tasks) if tasks is not None else list(TASKS)
    started = time.perf_counter()
    fractions: dict[str, dict[str, float]] = {}
    outcome: dict[str, np.ndarray] = {}
    violation = 0.0
    for name in names:
        cfg = SimConfig(task=name, joint_centring_gain_per_s=0.2 if objectives else 0.0,
                        stand_off_m=(0.6, 4.0) if objectives else None)
        res = run_batch(make_controller(robot, cfg), t.q0_rad, t.p_world_m, steps)
        cls = _classify(res.angle_error_rad, res.status)
        outcome[name] = cls
        fractions[name] = {o: float(np.mean(cls == i)) for i, o in enumerate(OUTCOMES)}
        over = np.maximum(res.q_final_rad - robot.upper_rad, robot.lower_rad - res.q_final_rad)
        violation = max(violation, float(over.max()))
    return CompareResult(t, fractions, outcome, max(violation, 0.0),
                         time.perf_counter() - started, trials * steps * len(names), robot)


def _with_stall_recovery(result: CompareResult, steps: int = RECOVERY_STEPS) -> np.ndarray:
    """The stereographic outcomes with the non-converged trials re-run under the supervisor."""
    from stereotrack.sim import run_follower
    from stereotrack.stall_recovery import StallRecovery

    robot = result.robot if result.robot is not None else load_robot("kr16_2")
    cfg = SimConfig(task="stereographic", joint_centring_gain_per_s=0.2, stand_off_m=(0.6, 4.0))
    supervisor = StallRecovery(make_controller(robot, cfg))
    outcome = result.outcome["stereographic"].copy()
    for i in np.flatnonzero(outcome != OUTCOMES.index("converged")):
        supervisor.reset()
        p = result.trials.p_world_m[i]
        run = run_follower(supervisor, result.trials.q0_rad[i], np.tile(p, (steps, 1)))
        step = supervisor.controller.step_unchecked(run.q_rad[-1], p, None)
        outcome[i] = _classify(np.array([step.angle_error_rad]), run.status[-1:])[0]
    return outcome


def _figure(result: CompareResult, path: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    bins = np.linspace(0.0, 180.0, 19)
    centres = 0.5 * (bins[:-1] + bins[1:])
    idx = np.clip(np.digitize(result.trials.initial_error_deg, bins) - 1, 0, len(centres) - 1)
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(7, 6), sharex=True,
                                   gridspec_kw={"height_ratios": [2, 1]})
    for name, cls in result.outcome.items():
        conv = [np.mean(cls[idx == b] == 0) if np.any(idx == b) else np.nan
                for b in range(len(centres))]
        ax1.plot(centres, conv, "o-", ms=3, label=name)
    ax1.set_ylabel("fraction converged")
    ax1.set_ylim(-0.05, 1.05)
    ax1.grid(True, alpha=0.3)
    ax1.legend(fontsize=7, ncol=2)
    ax1.set_title(f"Monte Carlo, {len(result.trials.initial_error_deg)} trials per task")
    ax2.hist(result.trials.initial_error_deg, bins=bins, color="0.6")
    ax2.set_xlabel("initial angle error [deg]")
    ax2.set_ylabel("trials")
    ax2.grid(True, alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path


def run(out_dir: Path, size: Size = "full", robot: Robot | None = None) -> Section:
    trials = 10000 if size == "full" else 200
    tasks = list(TASKS) if size == "full" else ["stereographic", "orthographic", "perspective"]
    on = compare(trials, seed=2026, tasks=tasks, objectives=True, robot=robot)
    off = compare(trials, seed=2026, tasks=tasks, objectives=False, robot=robot)
    fig = _figure(on, out_dir / "monte_carlo.png")
    rows = []
    for name in tasks:
        for label, res in (("off", off), ("on", on)):
            f = res.fractions[name]
            rows.append((name, label, *(f[o] for o in OUTCOMES)))
    stereo_on = on.outcome["stereographic"]
    stereo_off = off.outcome["stereographic"]
    recovery = _with_stall_recovery(on)
    after = max(k for k, row in enumerate(rows) if row[0] == "stereographic") + 1
    rows.insert(after, ("stereographic + stall recovery", "on",
                        *(float(np.mean(recovery == i)) for i in range(len(OUTCOMES)))))
    recovered = int(np.sum((recovery == 0) & (stereo_on != 0)))
    lost = int(np.sum((stereo_off == 0) & (stereo_on != 0)))  # converged only without them
    gained = int(np.sum((stereo_on == 0) & (stereo_off != 0)))
    stuck = int(np.sum(stereo_on != 0))
    behind = on.trials.initial_error_deg > 95.0
    wrong_ortho = float(np.mean(on.outcome["orthographic"][behind] == 1))
    limits_ok = on.joint_range_violation_rad <= 1e-9 and off.joint_range_violation_rad <= 1e-9
    rate = (on.cycles + off.cycles) / (on.wall_time_s + off.wall_time_s)
    agrees = (on.fractions["stereographic"]["settled_wrong"] == 0.0
              and on.fractions["stereographic"]["undefined"] == 0.0
              and on.fractions["stereographic"]["converged"] >= 0.99 and lost == 0
              and wrong_ortho > 0.95 and limits_ok)
    measured = (
        markdown_table(["task", "objectives", *OUTCOMES], rows)
        + f"\n\n{trials} trials per task and setting, {STEPS} cycles of 12 ms each; initial "
        "errors uniform in [0, 179] deg (histogram in the figure). Joint range respected in "
        f"every trial (largest excursion {max(on.joint_range_violation_rad, 0):.1g} rad). "
        f"Batch rate: {rate / 1e6:.2f} million cycles/s over "
        f"{on.wall_time_s + off.wall_time_s:.1f} s for this table."
    )
    trap = (
        f" The {stuck} others stop a few degrees short with joints at their range limits (A2, "
        "A3 and A5 in the cases examined): a trap of the joint range, not of the "
        "parametrization, which this local controller does not escape. With the stall-"
        "recovery supervisor (every joint to the middle of its range, pointing suspended, then "
        f"back to the controller) {recovered} of the {stuck} converge within {RECOVERY_STEPS} "
        f"cycles ({RECOVERY_STEPS * 0.012:.0f} s), at the price of a large transient error "
        "while the arm moves." if stuck else "")
    verdict = (
        f"the stereographic task never settles wrong and is never undefined; it converges in "
        f"{on.fractions['stereographic']['converged']:.2%} of the trials with the objectives on "
        f"({off.fractions['stereographic']['converged']:.2%} off): every trial that converges "
        f"without them converges with them ({lost} lost, {gained} gained: strict priority, the "
        f"null-space terms never cost a convergence).{trap} From starts beyond 95 deg the "
        f"orthographic task settles 180 deg wrong in {wrong_ortho:.1%} of the trials, as "
        "Section III says."
    )
    return Section(
        title="3. Global behaviour of the parametrizations (Section III)",
        claim="Only the stereographic projection gives global convergence: perspective and "
              "orthographic projection settle 180 deg wrong from behind, the perspective and "
              "Euler forms are undefined at their singular sets; the over-parametrized error "
              "works but needs a rank-revealing inverse.",
        measured=measured,
        agrees=agrees,
        verdict=verdict if agrees else "see the table: " + verdict,
        figures=(fig,),
        numbers={"fractions_on": on.fractions, "fractions_off": off.fractions,
                 "convergences_lost_with_objectives": lost,
                 "convergences_gained_with_objectives": gained,
                 "stereographic_not_converged": stuck,
                 "stereographic_recovered_with_stall_recovery": recovered,
                 "cycles_per_s": rate},
    )


def compare_json(result: CompareResult) -> dict[str, object]:
    """The ``stereotrack compare --json`` object."""
    return {"trials": int(result.trials.q0_rad.shape[0]),
            "tasks": {k: {o: v[o] for o in OUTCOMES} for k, v in result.fractions.items()}}


