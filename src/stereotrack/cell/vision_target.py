"""The follower's target from its own camera (``--target vision``), or from the camera and the
leader's joints in one filter (``--target fused``): a target source of the follower's session
(:mod:`stereotrack.rsi.pc.targets`).

Each cycle, in the follower's ``position_at(t)`` (after its answer went out: off the answer
path), on the server's clock:

1. a capture every ``camera_period_s`` (the cell file's ``fps``) at t_c, the follower's last
   datagram: the follower's camera pose T_world_camera = FK_f(q_f) at its measured joints
   q_f, and the leader's tool0 T_world_tool0 = FK_l(q_l) at its last measured joints (the
   emulated camera: :class:`~stereotrack.vision.emulated_camera_process.EmulatedCameraProcess`,
   which renders, measures and turns into the world in a process of its own; the capture is
   handed over, never waited for); a real camera captures by itself
   (:class:`~stereotrack.cell.camera_feed.CameraFeed`): each cycle's T_world_camera is
   recorded for it instead, to place its frames at their capture;
2. the captures measured since, into the fused estimator
   (:class:`~stereotrack.estimation.FusedTargetEstimator`) at their capture time t_c (late and
   out of order as they come);
3. ``fused``: a fresh leader datagram's joints every ``joints_period_s`` (12 ms: every third
   4 ms cycle; an image that comes back 60 ms late re-runs the filter over every measurement
   since its capture, and at every cycle that would be ~2 x 15 updates in the follower's
   cycle), p_b = T_world_base FK_l(q_l) p_tool on the base the cell file believes (t the
   datagram's), and the leader's commanded tool velocity (its last commanded step, as
   :class:`~stereotrack.rsi.pc.driven_leader.DrivenLeaderTarget` has it);
4. the filter's prediction to t is the target (p, p_dot); none before the first estimate.

Latency: for each accepted image, t_available - t_c, t_available the instant ``position_at``
returns the first estimate that includes it (the controller's step is made from that estimate
there): capture stamp to the estimate in the controller's hands. It includes the emulated
camera's rendering of the pair; ``latency_after_render_ms`` leaves it out (the pair's pixels
ready to the estimate: what a real camera's frame, stamped at its exposure and delivered
after its readout, would add its own transfer to). On simulated time
(``lockstep_latency_s``, ``cell check --in-process``) the process's results are awaited once
that long has passed since the capture: the latency is then simulated, not measured.

The watchdog sees the estimate's age beyond the filter's own staleness,
age = max(0, t - t_last_position - stale_s): it holds the follower only once the filter has
coasted past its ``stale_s`` (the filter's status says the rest).

Counts (:meth:`figures`): images captured, measured, accepted by the filter, refused (by the
measurement's reason, or the filter's gate), dropped (replaced before they were measured); the
picture's pointing error theta_image (the angle between the camera's view axis and the
measured direction of the tracked point, :mod:`stereotrack.vision.world_measurement`) per
measured image, and the kinematic pointing error at each capture (the angle between the
view axis e3 and the direction of the leader's tool point d = x_l + R_l p_tool - x_c, from
both robots' measured joints: atan2(|e3 x d|, e3 . d)).
"""

from __future__ import annotations

import math
import time
from collections import deque
from typing import Any

import numpy as np

from stereotrack.rsi.pc.targets import TargetState
from stereotrack.vision.latency_figures import percentiles_ms

__all__ = ["IMAGE_TARGETS", "JOINTS_PERIOD_S", "SAMPLES_KEPT", "VisionTarget", "figures_text",
           "ms_text"]

IMAGE_TARGETS = ("vision", "fused")
JOINTS_PERIOD_S = 0.012
"""``fused``: the leader's joints (and command) into the filter this often (module docstring)."""
SAMPLES_KEPT = 120_000
"""The figures' samples kept (latencies, costs, pointing errors): the last ~hour of a 30 fps
camera (a cell runs for hours; the counts are the whole run's)."""
_STALE_MARGIN_S = 0.1
"""The filter's staleness: an image period and this (a result late, not missing)."""


class VisionTarget:
    """The image target source (module docstring).

    Args:
        camera: the camera's process (``submit``, ``results``, ``in_flight_t_s``, ``wait``,
            ``close``).
        leader: the leader's session (its last measured joints, its commanded step).
        leader_robot: the leader as the cell file places it (tool0 carries the target).
        p_tool_m: the target point in the leader's tool0.
        fused: add the leader's joints and commanded velocity (else the images alone).
        camera_period_s: the time between captures.
        joints_noise_m: the joints' noise in the filter (fused).
        lockstep_latency_s: on simulated time, wait for each result this long after its
            capture (None: real time, never wait).
        joints_period_s: the time between the leader's joints samples taken (fused).
    """

    def __init__(self, camera: Any, leader: Any, leader_robot: Any, p_tool_m: np.ndarray, *,
                 fused: bool, camera_period_s: float, joints_noise_m: float = 5e-4,
                 lockstep_latency_s: float | None = None,
                 joints_period_s: float = JOINTS_PERIOD_S) -> None:
        from stereotrack.estimation import FusedTargetEstimator, FusionSettings
        from stereotrack.rsi.pc.driven_leader import DrivenLeaderTarget
        from stereotrack.sim.image_target_run import VISION_SNAP_PSD_M2_S7

        self.camera = camera
        self.leader = leader
        self.leader_robot = leader_robot
        self.fused = fused
        self.target = "fused" if fused else "vision"
        self.camera_period_s = float(camera_period_s)
        stale = self.camera_period_s + _STALE_MARGIN_S
        self.settings = (FusionSettings(joints_noise_m=joints_noise_m, stale_s=stale,
                                        pivot_world_m=tuple(leader_robot.T_world_base[:3, 3]))
                         if fused else
                         FusionSettings(snap_psd_m2_s7=VISION_SNAP_PSD_M2_S7, stale_s=stale))
        self.estimator = FusedTargetEstimator(self.settings)
        self._leader_state = DrivenLeaderTarget(leader, leader_robot, p_tool_m)
        self.follower: Any = None
        """The follower's session (:meth:`attach`): its measured joints place the camera."""
        self.lockstep_latency_s = lockstep_latency_s
        self.joints_period_s = float(joints_period_s)
        self._t_capture_last = -math.inf
        self._t_pose_last = -math.inf
        self._t_leader_last = -math.inf
        self._t_position_last = -math.inf
        self._new: list[tuple[float, float]] = []
        self.latency_s: deque[float] = deque(maxlen=SAMPLES_KEPT)
        self.latency_after_render_s: deque[float] = deque(maxlen=SAMPLES_KEPT)
        self.render_s: deque[float] = deque(maxlen=SAMPLES_KEPT)
        self.measure_s: deque[float] = deque(maxlen=SAMPLES_KEPT)
        self.image_error: deque[tuple[float, float]] = deque(maxlen=SAMPLES_KEPT)
        """(t_capture [s], theta_image [rad]) of each measured image (NaN: refused)."""
        self.image_status: tuple[int, float] = (0, math.nan)
        """(how many images were measured, the newest one's theta_image [rad]; NaN: refused),
        for a recording (:class:`~stereotrack.recording.taps.SessionTap`)."""
        self.kinematic_error: deque[tuple[float, float]] = deque(maxlen=SAMPLES_KEPT)
        """(t_capture [s], the kinematic pointing error [rad]) at each capture."""
        self.p_tool_m = np.asarray(p_tool_m, dtype=float)
        self.captured = 0
        self.accepted = 0
        self.rejections: dict[str, int] = {}
        self.started_at_s: float | None = None
        """The first capture's time (the run's clock)."""

    def attach(self, follower: Any) -> None:
        self.follower = follower

    # -- the target source -----------------------------------------------------------------
    def poll(self, t_s: float) -> None:
        return None

    def position_at(self, t_s: float) -> TargetState | None:
        self._capture()
        self._take_results(t_s)
        if self.fused:
            self._leader_joints()
        e = self.estimator.predict(t_s)
        if self._new:
            t_now = t_s if self.lockstep_latency_s is not None else time.perf_counter()
            self.latency_s.extend(t_now - t for t, _ in self._new)
            self.latency_after_render_s.extend(t_now - t - r for t, r in self._new)
            self._new.clear()
        if e is None:
            return None
        return TargetState(e.p_world_m, e.v_world_m_s)

    def age_s(self, t_s: float) -> float:
        return max(0.0, t_s - self._t_position_last - self.settings.stale_s)

    def filenos(self) -> tuple[int, ...]:
        return ()

    def summary(self) -> dict[str, Any]:
        return {"target": self.target, "images": self.captured, "accepted": self.accepted,
                "refused": sum(self.rejections.values())}

    def close(self) -> None:
        self.camera.close()

    # -- the steps ---------------------------------------------------------------------------
    def _capture(self) -> None:
        f = self.follower
        last = None if f is None else f.last
        leader = self.leader.last
        if last is None or leader is None or not last.q_measured_rad or \
                not leader.q_measured_rad:
            return
        records = getattr(self.camera, "records_poses", False)  # a real camera's feed
        due = last.t_s - self._t_capture_last >= self.camera_period_s - 1e-9
        if not (due or records) or last.t_s == self._t_pose_last:
            return
        self._t_pose_last = last.t_s
        camera = f.robot.camera_pose(np.asarray(last.q_measured_rad))
        if records:
            self.camera.record_pose(last.t_s, camera)
        if not due:
            return
        self._t_capture_last = last.t_s
        if self.started_at_s is None:
            self.started_at_s = last.t_s
        tool0 = self.leader_robot.camera_pose(np.asarray(leader.q_measured_rad))
        if not records:
            self.camera.submit(last.t_s, camera, tool0)
            self.captured += 1
        d = tool0[0] + tool0[1] @ self.p_tool_m - camera[0]
        e3 = camera[1][:, 2]
        self.kinematic_error.append(
            (last.t_s, math.atan2(float(np.linalg.norm(np.cross(e3, d))), float(e3 @ d))))

    def _take_results(self, t_s: float) -> None:
        from stereotrack.estimation import UpdateResult

        cam = self.camera
        if (self.lockstep_latency_s is not None and cam.in_flight_t_s is not None
                and t_s >= cam.in_flight_t_s + self.lockstep_latency_s):
            cam.wait()
        for r in cam.results():
            w = r.world
            self.render_s.append(r.render_s)
            self.measure_s.append(r.measure_s)
            self.image_error.append((w.t_capture_s, w.image_error_rad))
            self.image_status = (self.image_status[0] + 1, w.image_error_rad)
            if not w.measurement.ok:
                self._refused(str(w.measurement.rejected))
                continue
            got = self.estimator.update_vision(w.t_capture_s, w.p_world_m, w.cov_world_m2)
            if got in (UpdateResult.ACCEPTED, UpdateResult.REACQUIRED):
                self.accepted += 1
                self._new.append((w.t_capture_s,  # a real camera renders nothing (NaN)
                                  r.render_s if math.isfinite(r.render_s) else 0.0))
                self._t_position_last = max(self._t_position_last, w.t_capture_s)
            else:  # the filter's gate, or older than its window
                self._refused(str(got).removeprefix("rejected_"))

    def _refused(self, reason: str) -> None:
        self.rejections[reason] = self.rejections.get(reason, 0) + 1

    def _leader_joints(self) -> None:
        from stereotrack.estimation import UpdateResult

        last = self.leader.last
        if last is None or last.t_s - self._t_leader_last < self.joints_period_s - 1e-6:
            return
        state = self._leader_state.position_at(last.t_s)
        if state is None:
            return
        self._t_leader_last = last.t_s
        got = self.estimator.update_joints(last.t_s, state.p_m)
        if got in (UpdateResult.ACCEPTED, UpdateResult.REACQUIRED):
            self._t_position_last = max(self._t_position_last, last.t_s)
        if state.p_dot_m_s is not None:
            self.estimator.update_command(last.t_s, state.p_dot_m_s)

    # -- the figures -------------------------------------------------------------------------
    def figures(self, settle_s: float = 1.0) -> dict[str, Any]:
        """The run's vision figures (module docstring); theta_image over the images captured
        ``settle_s`` after the first."""
        t0 = self.started_at_s if self.started_at_s is not None else 0.0
        cam = self.camera
        return {
            "target": self.target,
            "images": int(getattr(cam, "frames", self.captured)),
            "measured": int(getattr(cam, "measured", len(self.measure_s))),
            "accepted": self.accepted,
            "rejected": sum(self.rejections.values()),
            "rejections": dict(sorted(self.rejections.items())),
            "dropped": int(getattr(cam, "dropped", 0)),
            "camera_failed": getattr(cam, "failed", None),
            "latency_ms": percentiles_ms(self.latency_s),
            "latency_after_render_ms": (None if self.lockstep_latency_s is not None
                                        else percentiles_ms(self.latency_after_render_s)),
            "latency_clock": "simulated" if self.lockstep_latency_s is not None else "wall",
            "measure_ms": percentiles_ms(self.measure_s),
            "render_ms": percentiles_ms(self.render_s),
            "image_error_deg": _max_rms_deg(self.image_error, t0 + settle_s),
            "kinematic_error_deg": _max_rms_deg(self.kinematic_error, t0 + settle_s),
        }


def _max_rms_deg(samples: deque[tuple[float, float]], from_s: float
                 ) -> dict[str, float] | None:
    """{"max", "rms"} in degrees of the finite angles [rad] from ``from_s`` on (None: none)."""
    deg = np.degrees([e for t, e in samples if t >= from_s])
    deg = deg[np.isfinite(deg)]
    if not deg.size:
        return None
    return {"max": float(deg.max()), "rms": float(math.sqrt(float(np.mean(deg * deg))))}


def ms_text(p: dict[str, float] | None) -> str:
    """ "median / p99 ms" of :func:`~stereotrack.vision.latency_figures.percentiles_ms`."""
    return "-" if p is None else f"{p['median']:.1f} / {p['p99']:.1f} ms"


def figures_text(v: dict[str, Any]) -> str:
    """The figures of :meth:`VisionTarget.figures` in one line."""
    refused = ", ".join(f"{k} {n}" for k, n in v["rejections"].items()) or "none"
    clock = "" if v["latency_clock"] == "wall" else " (simulated time)"
    kin, image = v["kinematic_error_deg"], v["image_error_deg"]
    return (f"{v['images']} images captured, {v['measured']} measured, {v['accepted']} "
            f"accepted, {v['rejected']} refused ({refused}), {v['dropped']} dropped; capture "
            f"to estimate median / p99 {ms_text(v['latency_ms'])}{clock}; per pair: detection "
            f"+ triangulation {ms_text(v['measure_ms'])}, emulated rendering "
            f"{ms_text(v['render_ms'])}; pointing error max / RMS at the captures: "
            f"kinematic {_max_rms_text(kin)}, in the picture {_max_rms_text(image)}")


def _max_rms_text(p: dict[str, float] | None) -> str:
    return "-" if p is None else f"{p['max']:.3f} / {p['rms']:.4f} deg"
