"""``stereotrack cell check``: the commissioning dry run's verdict (runs: :mod:`~stereotrack.cell.
dry_run`).

The cell file against two emulated controllers, a scripted operator, one run per target
estimate on the same motion; the verdict table checks, each verdict with its cause in one line
(what was measured against what bound; :class:`~stereotrack.rsi.emulation.run_verdict.Verdict`):

* the runs did their job: both robots followed for the run's duration (answered in at least
  ``MIN_ANSWERED_FRACTION`` of the cycles it implies, none stopped before the end: an emulated
  controller stopped at its RSI Timeout is named with the time it stopped, and its late answers
  split into its own overruns and the server's);
* the target in view: the follower's pointing error after the first second below half the
  camera's smaller field of view, in every run and through the dead-man stop;
* the commanded-motion feedforward at least ``FEEDFORWARD_GAIN`` times better than the
  measured-only Kalman estimate, in max and RMS;
* the dead-man: the leader stopped within its braking bound;
* no command beyond the speed limits (both robots), no robot fault, no late answer from the
  server (the robots' late answers less the emulated controllers' own overruns, which the cause
  gives apart: a real controller has none);
* no disagreement between the cell file, the generated controller files and the server's
  expectations;
* with an image target (``--target vision|fused``: one run, the follower's target from the
  marker its emulated camera measures, :mod:`stereotrack.cell.vision_target`): at least
  ``MIN_ACCEPTED_FRACTION`` of the measured images accepted, the camera's process alive to
  the end; the cause gives the count, the refusals by reason and the capture-to-estimate
  latency (median, p99).

The cell file's doubtful values (:mod:`stereotrack.cell.plausibility`) are shown above the
verdicts, one line each (they do not fail it: they may be the reason a check fails).

:meth:`CheckReport.to_dict` is the ``--json`` object: ``controller``, ``duration_s``,
``pointing_error_deg`` (per estimate ``{"max", "rms"}``), ``min_clearance_m``,
``max_joint_speed_ratio``, ``late_packets``, ``faults``, ``dead_man`` (``stop_time_s``,
``stop_distance_m``, ``braking_bound_m``, ``max_pointing_error_deg``), ``disagreements``,
``checks`` (name: passed), ``causes`` (name: the cause's line),
``cell_file_warnings`` (``source:line: key: message`` each), ``target`` (leader, vision or
fused: where the follower's target came from) and ``vision`` (per image run: images, measured,
accepted, rejected and by reason, dropped, ``latency_ms`` capture to estimate and
``latency_clock``, ``measure_ms`` detection + triangulation per pair, ``render_ms``, the
picture's pointing error ``image_error_deg``; empty for the leader's target).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from stereotrack.cell.dry_run import RunFigures
from stereotrack.cell.vision_target import figures_text, ms_text
from stereotrack.rsi.emulation.run_verdict import (
    MIN_ANSWERED_FRACTION,
    Verdict,
    followed,
    late_text,
)

__all__ = ["FEEDFORWARD_GAIN", "MIN_ACCEPTED_FRACTION", "TARGET_RUNS", "CheckReport",
           "check_cell", "in_view_deg"]

FEEDFORWARD_GAIN = 2.0
MIN_ACCEPTED_FRACTION = 0.9
"""Of the images measured in an image run, at least this share accepted by the filter."""
TARGET_RUNS = {"leader": ("commanded", "kalman", "none"), "vision": ("vision",),
               "fused": ("fused",)}
"""``--target``: the runs (target estimates) of the dry run."""


def in_view_deg() -> float:
    """Half the default camera's smaller field of view (:class:`stereotrack.view.pinhole.
    PinholeCamera`): a target within it is in the picture."""
    from stereotrack.view.pinhole import PinholeCamera

    cam = PinholeCamera()
    h = math.radians(cam.fov_deg) / 2
    v = math.atan(math.tan(h) * cam.height_px / cam.width_px)
    return math.degrees(min(h, v))


@dataclass(frozen=True)
class CheckReport:
    controller: str
    duration_s: float
    runs: dict[str, RunFigures]
    disagreements: tuple[str, ...] = ()
    files_dir: str | None = None
    extra: dict[str, Any] = field(default_factory=dict)
    cell_file_warnings: tuple[str, ...] = ()
    target: str = "leader"
    """Where the follower's target came from (:data:`TARGET_RUNS`)."""

    @property
    def commanded(self) -> RunFigures | None:
        """The run the dead-man and the clearance are shown for: the commanded feedforward's
        (the leader's target), else the image run."""
        return self.runs.get("commanded") or next(iter(self.runs.values()), None)

    def verdicts(self) -> list[Verdict]:
        """Every check with its cause in one line (module docstring); the first says whether
        the runs did their job at all (both robots followed to the end)."""
        runs = self.runs
        view = in_view_deg()
        out = [self._followed()]
        worst = max(runs.items(), key=lambda kv: _nan_high(kv[1].pointing_max_deg), default=None)
        name = f"target in view (pointing error < {view:.1f} deg after 1 s, every run)"
        if worst is None:
            out.append(Verdict(name, False, "no run"))
        else:
            e, r = worst
            out.append(Verdict(name, r.pointing_max_deg < view,
                               f"no pointing error measured after the first second ({e} run)"
                               if math.isnan(r.pointing_max_deg) else
                               f"largest {r.pointing_max_deg:.3f} deg ({e} run) against "
                               f"{view:.1f} deg"))
        c, k = runs.get("commanded"), runs.get("kalman")
        if c is not None and k is not None:
            ok = (c.pointing_max_deg * FEEDFORWARD_GAIN <= k.pointing_max_deg
                  and c.pointing_rms_deg * FEEDFORWARD_GAIN <= k.pointing_rms_deg)
            out.append(Verdict(
                f"commanded feedforward >= {FEEDFORWARD_GAIN:g}x better than Kalman (max, RMS)",
                ok, "no pointing error measured after the first second (" + " and ".join(
                    e for e, r in (("commanded", c), ("kalman", k))
                    if math.isnan(r.pointing_max_deg)) + " run)"
                if math.isnan(c.pointing_max_deg) or math.isnan(k.pointing_max_deg) else
                f"commanded max {c.pointing_max_deg:.3f} / RMS {c.pointing_rms_deg:.4f} deg "
                f"against Kalman's {k.pointing_max_deg:.3f} / {k.pointing_rms_deg:.4f} deg: "
                f"{_ratio(k.pointing_max_deg, c.pointing_max_deg)} and "
                f"{_ratio(k.pointing_rms_deg, c.pointing_rms_deg)} better"
                + ("" if ok or not (c.late_packets or k.late_packets) else
                   f" (late answers meanwhile: commanded run {c.late_packets}, Kalman run "
                   f"{k.late_packets})")))
        if self.commanded is not None:  # the commanded run, or the image run
            out += self._dead_man(self.commanded, view)
        fastest = max(runs.items(), key=lambda kv: kv[1].max_joint_speed_ratio, default=None)
        out.append(Verdict("no command beyond the speed limits", fastest is not None and all(
            r.max_joint_speed_ratio <= 1.0 for r in runs.values()), "no run" if fastest is None
            else f"largest step {fastest[1].max_joint_speed_ratio:.3f} of the speed limit "
                 f"({fastest[0]} run) against 1"))
        faulty = [(e, r) for e, r in runs.items() if r.faults]
        out.append(Verdict("no fault", not faulty, "none" if not faulty else
                           f"{faulty[0][0]} run: {'; '.join(faulty[0][1].faults)}"))
        out.append(self._late())
        out += [_vision_verdict(e, r.vision) for e, r in runs.items() if r.vision is not None]
        n = len(self.disagreements)
        out.append(Verdict("cell file, controller files and server agree", not n,
                           "no disagreement" if not n else
                           f"{n} disagreement(s), the first: {self.disagreements[0]}"))
        return out

    def _late(self) -> Verdict:
        """No late answer from the server: the robots' late answers less the emulated
        controllers' own overruns (cycles their process was not scheduled in time to send: a
        real controller has none), which the cause gives apart."""
        name = ("no late answer from the server (the robots' late answers less the emulated "
                "controllers' own overruns)")
        runs = self.runs
        late = [(e, r) for e, r in runs.items() if r.late_packets]
        server_late = [(e, r) for e, r in late if not r.robots or any(
            rep.late > rep.overruns for rep in r.robots.values())]
        if not late:
            return Verdict(name, True, f"0 late answers in {len(runs)} runs")
        e, r = (server_late or late)[0]
        cause = f"{e} run: " + ("; ".join(f"{role} {late_text(rep)}"
                                          for role, rep in r.robots.items() if rep.late)
                                or f"{r.late_packets} late answers")
        more = len(server_late or late) - 1
        if more:
            cause += f" (and {more} more run(s) like it)"
        if not server_late:
            cause += " (not counted: a real controller has no overruns)"
        return Verdict(name, not server_late, cause)

    def _followed(self) -> Verdict:
        """Both robots followed for the run's duration in every run (run_verdict.followed)."""
        results = [(e, followed(r.robots, self.duration_s, r.period_s))
                   for e, r in self.runs.items() if r.robots and r.period_s > 0]
        name = (f"both robots followed for each run's {self.duration_s:g} s (answered >= "
                f"{MIN_ANSWERED_FRACTION:.0%} of the cycles, no stop before the end)")
        if not results:
            return Verdict(name, False, "no run reported its robots")
        for e, v in results:
            if not v.passed:
                return Verdict(name, False, f"{e} run: {v.cause}")
        T = next(iter(self.runs.values())).period_s
        least = {role: min(r.robots[role].valid_answers for r in self.runs.values())
                 for role in ("follower", "leader")}
        return Verdict(name, True, f"at least {least['follower']} (follower) and "
                       f"{least['leader']} (leader) of {self.duration_s / T:.0f} cycles "
                       f"answered in every run, none stopped before the end")

    def _dead_man(self, c: RunFigures, view: float) -> list[Verdict]:
        stop_name = "dead-man: the leader stopped within its braking bound"
        view_name = "dead-man: the target stayed in view"
        d = c.dead_man
        if d is None:
            why = "no dead-man stop measured: " + (
                "the input was never cut" if c.cut_at_s is None else
                f"the input was to be cut at {c.cut_at_s:.2f} s")
            leader = c.robots.get("leader")
            if leader is not None and leader.stop_reason not in (None, "stop_requested"):
                why += (f", but the emulated leader had stopped at {leader.cycles * c.period_s:.2f}"
                        f" s ({leader.stop_reason}: {leader.fault or late_text(leader)})")
            why += f"; the leader's tool travelled {c.leader_travel_m:.2f} m"
            return [Verdict(stop_name, False, why), Verdict(view_name, False, why)]
        cut = f"input cut at {d.cut_at_s:.2f} s at {d.speed_at_cut_m_s:.3f} m/s"
        return [
            Verdict(stop_name, d.stop_distance_m <= d.braking_bound_m,
                    f"stopped in {d.stop_time_s:.3f} s over {d.stop_distance_m:.4f} m against "
                    f"the braking bound {d.braking_bound_m:.4f} m ({cut})"),
            Verdict(view_name, d.max_pointing_error_deg < view,
                    "no pointing error measured from the cut to 2 s after the stop"
                    if math.isnan(d.max_pointing_error_deg) else
                    f"largest pointing error {d.max_pointing_error_deg:.3f} deg from the cut to "
                    f"2 s after the stop, against {view:.1f} deg")]

    def checks(self) -> dict[str, bool]:
        return {v.name: v.passed for v in self.verdicts()}

    @property
    def passed(self) -> bool:
        return all(v.passed for v in self.verdicts())

    def to_dict(self) -> dict[str, Any]:
        runs = list(self.runs.values())
        c = self.commanded
        d = None if c is None or c.dead_man is None else c.dead_man
        verdicts = self.verdicts()
        return {
            "controller": self.controller,
            "duration_s": self.duration_s,
            "pointing_error_deg": {k: {"max": r.pointing_max_deg, "rms": r.pointing_rms_deg}
                                   for k, r in self.runs.items()},
            "min_clearance_m": min((r.min_clearance_m for r in runs), default=math.inf),
            "max_joint_speed_ratio": max((r.max_joint_speed_ratio for r in runs), default=0.0),
            "late_packets": sum(r.late_packets for r in runs),
            "faults": sorted({f for r in runs for f in r.faults}),
            "dead_man": None if d is None else {
                "stop_time_s": d.stop_time_s, "stop_distance_m": d.stop_distance_m,
                "braking_bound_m": d.braking_bound_m,
                "max_pointing_error_deg": d.max_pointing_error_deg,
                "speed_at_cut_m_s": d.speed_at_cut_m_s, "cut_at_s": d.cut_at_s},
            "disagreements": list(self.disagreements),
            "cell_file_warnings": list(self.cell_file_warnings),
            "leader_travel_m": {k: r.leader_travel_m for k, r in self.runs.items()},
            "checks": {v.name: v.passed for v in verdicts},
            "causes": {v.name: v.cause for v in verdicts},
            "target": self.target,
            "vision": {k: r.vision for k, r in self.runs.items() if r.vision is not None},
        }

    def format_text(self) -> str:
        lines = [f"cell check: {self.controller}, {self.duration_s:g} s per run, "
                 f"{len(self.runs)} run(s) on the same scripted operator motion, target "
                 f"{self.target}"]
        lines.append(f"  {'target estimate':16s} {'max [deg]':>10s} {'RMS [deg]':>10s} "
                     f"{'clearance [m]':>14s} {'speed ratio':>12s} {'late':>5s}  faults")
        for k, r in self.runs.items():
            lines.append(f"  {k:16s} {_num(r.pointing_max_deg, 10, 3)} "
                         f"{_num(r.pointing_rms_deg, 10, 4)} "
                         f"{r.min_clearance_m:14.3f} {r.max_joint_speed_ratio:12.3f} "
                         f"{r.late_packets:5d}  {'; '.join(r.faults) or '-'}")
        c = self.commanded
        if c is not None and c.dead_man is not None:
            d = c.dead_man
            lines.append(f"  dead-man: input cut at {d.cut_at_s:.2f} s at {d.speed_at_cut_m_s:.3f}"
                         f" m/s: stopped in {d.stop_time_s:.3f} s over {d.stop_distance_m:.4f} m"
                         f" (braking bound {d.braking_bound_m:.4f} m); pointing error meanwhile "
                         f"at most {d.max_pointing_error_deg:.3f} deg")
        if c is not None:
            lines.append(f"  closest pair: {c.clearance_pair[0]} - {c.clearance_pair[1]}; the "
                         f"leader's tool travelled {c.leader_travel_m:.2f} m")
        for k, r in self.runs.items():
            if r.vision is not None:
                lines.append(f"  {k}: {figures_text(r.vision)}")
        for text in self.disagreements:
            lines.append(f"  disagreement: {text}")
        if self.files_dir:
            lines.append(f"  controller files: {self.files_dir}")
        for text in self.cell_file_warnings:
            lines.append(f"  cell file warning: {text}")
        lines += [v.line() for v in self.verdicts()]
        return "\n".join(lines)


def _vision_verdict(estimate: str, v: dict[str, Any]) -> Verdict:
    """At least MIN_ACCEPTED_FRACTION of the measured images accepted, the camera alive."""
    name = (f"{estimate} run: the camera measured the marker (>= {MIN_ACCEPTED_FRACTION:.0%} of "
            f"the measured images accepted, its process alive to the end)")
    measured, accepted = v["measured"], v["accepted"]
    ok = (measured > 0 and accepted >= MIN_ACCEPTED_FRACTION * measured
          and v["camera_failed"] is None)
    refused = ", ".join(f"{k} {n}" for k, n in v["rejections"].items())
    cause = (f"{accepted} of {measured} measured images accepted"
             + (f" (refused: {refused})" if refused else "")
             + f", {v['images']} captured, {v['dropped']} dropped before measured; capture to "
               f"estimate median / p99 {ms_text(v['latency_ms'])}"
             + ("" if v["latency_clock"] == "wall" else " (simulated time)"))
    if v["camera_failed"] is not None:
        cause = f"{v['camera_failed']}; {cause}"
    return Verdict(name, ok, cause)


def _nan_high(x: float) -> float:
    """NaN (nothing measured) sorts as the worst."""
    return math.inf if math.isnan(x) else x


def _num(x: float, width: int, decimals: int) -> str:
    """A figure, or '-' where nothing was measured (NaN)."""
    return f"{x:{width}.{decimals}f}" if math.isfinite(x) else f"{'-':>{width}}"


def _ratio(worse: float, better: float) -> str:
    return f"{worse / better:.1f}x" if better > 0 and math.isfinite(worse / better) else "-"


def check_cell(cell: Any, duration_s: float = 60.0, *, controller: str | None = None,
               in_process: bool = False, files_dir: Any = None, seed: int = 0,
               on_live: Any = None, record: Any = None, realtime: Any = None,
               target: str = "leader") -> CheckReport:
    """The dry run (module docstring): the controller files generated into ``files_dir`` (a
    temporary folder when None), linted and read back against the cell file; the server takes
    its RSI contexts from the generated ethernet XML and the emulated controllers their
    settings from the generated files; then one run per estimate (``record``: the runs'
    recorders over loopback, :func:`~stereotrack.cell.dry_run.run_loopback`; ``realtime``: the
    server's and the emulated controllers' real-time settings over loopback; ``target``: the
    runs of :data:`TARGET_RUNS`)."""
    import dataclasses
    import tempfile
    from pathlib import Path

    from stereotrack.cell.controller_files import check_robot_files, write_robot_files
    from stereotrack.cell.controller_files.layout import RobotNames
    from stereotrack.cell.controller_files.readback import read_back
    from stereotrack.cell.dry_run import (
        _with_controller,
        emulator_config,
        run_in_process,
        run_loopback,
    )
    from stereotrack.cell.toml_checks import problem_line
    from stereotrack.errors import InvalidInputError, StereotrackError
    from stereotrack.rsi.pc.factory import resolve_context
    from stereotrack.rsi.protocol.codec import Mode

    if target not in TARGET_RUNS:
        raise InvalidInputError("target", " or ".join(TARGET_RUNS), repr(target))
    estimates = TARGET_RUNS[target]
    cell = _with_controller(cell, controller)
    with tempfile.TemporaryDirectory(prefix="stereotrack-cell-") as tmp:
        out = Path(files_dir) if files_dir is not None else Path(tmp)
        write_robot_files(cell, out)
        problems = list(check_robot_files(cell, out))
        ethernet, emulated = {}, {}
        for spec in (cell.follower, cell.leader):
            folder = out / spec.role
            xml = folder / RobotNames.of(spec.role).ethernet
            try:
                values = read_back(folder, spec.role)
                resolve_context(xml, Mode(spec.mode), None, True)
            except StereotrackError as exc:
                problems.append(f"{spec.role}: the server cannot take the generated files: {exc}")
                continue
            ethernet[spec.role] = xml
            e = values.ethernet
            emulated[spec.role] = dataclasses.replace(
                emulator_config(dataclasses.replace(
                    spec, start_deg=values.start_deg, timeout_packets=values.timeout_packets,
                    precision=values.precision, monitor_deg=max(values.monitor_deg),
                    correction_window_deg=values.window_deg if math.isfinite(values.window_deg)
                    else spec.correction_window_deg)),
                sentype=e.sentype, correction_tag=e.correction_tag, stop_tag=e.stop_tag,
                mode=values.mode, holdon=e.correction_holdon)
        if in_process:
            runs = [run_in_process(cell, duration_s, est, seed) for est in estimates]
        else:
            runs = run_loopback(cell, duration_s, estimates, seed=seed,
                                ethernet_configs=ethernet or None,
                                emulated=emulated or None, on_live=on_live, record=record,
                                realtime=realtime)
        return CheckReport(cell.follower.controller, duration_s, {r.estimate: r for r in runs},
                           tuple(problems), str(out) if files_dir is not None else None,
                           cell_file_warnings=tuple(problem_line(cell.source, w)
                                                    for w in cell.warnings), target=target)
