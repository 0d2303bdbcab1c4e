"""The simulated stereo camera's frame rate and CPU per frame, one process per eye against both
eyes in one thread, side by side: ``python benchmarks/video_sources.py [--seconds 10]``.

The leader moves a little every frame (every picture is new); the source runs at the cell
file's 30 fps. Per size (2 x 640x480, 2 x 1280x720) and mode it prints the frames per second
delivered, the CPU per frame of the source's process and its eyes' processes together (from
/proc), and the load average (``os.getloadavg``) before and after: on a shared machine read the
figures with it.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from stereotrack.cell import default_cell_file
from stereotrack.video.simulated_source import SimulatedSource

SIZES = ((640, 480), (1280, 720))


def cpu_s(pids: list[int]) -> float:
    """User + system CPU of these processes (seconds)."""
    tick = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for pid in pids:
        try:
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += (int(fields[11]) + int(fields[12])) / tick
        except OSError:
            pass
    return total


def measure(cell, size_px: tuple[int, int], processes: bool, seconds: float) -> dict:  # noqa: ANN001
    q_f = np.radians(cell.follower.start_deg)
    q_l0 = np.radians(cell.leader.start_deg)
    k = [0]

    def joints() -> tuple[np.ndarray, np.ndarray]:
        k[0] += 1
        return q_f, q_l0 + np.radians(5.0) * np.sin(0.05 * k[0]) * np.array([1, 1, 0, 0, 1, 0])

    with SimulatedSource(cell, joints, size_px=size_px, processes=processes) as src:
        if src.read(300.0) is None:
            raise SystemExit("no first frame from the simulated camera")
        pids = [os.getpid(), *(w[0].pid for w in src._workers)]
        c0, t0, n = cpu_s(pids), time.perf_counter(), 0
        first = last = None
        while time.perf_counter() - t0 < seconds:
            f = src.read(5.0)
            if f is not None:
                n += 1
                first = first or f
                last = f
        dt, dc = time.perf_counter() - t0, cpu_s(pids) - c0
        dropped = (last.seq - first.seq + 1 - n) if n else 0
    return {"fps": n / dt, "cpu_ms_per_frame": 1e3 * dc / max(n, 1), "frames": n,
            "dropped": dropped}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="per case (default 10)")
    args = ap.parse_args()
    cell = default_cell_file()
    print(f"load average before: {' '.join(f'{v:.2f}' for v in os.getloadavg())}, "
          f"{os.cpu_count()} CPUs")
    print(f"{'per eye':>10} {'mode':>22} {'fps':>6} {'CPU ms/frame':>13} {'frames':>7}")
    for size in SIZES:
        for processes in (True, False):
            r = measure(cell, size, processes, args.seconds)
            mode = "one process per eye" if processes else "both eyes, one thread"
            print(f"{size[0]:>5}x{size[1]:<4} {mode:>22} {r['fps']:6.1f} "
                  f"{r['cpu_ms_per_frame']:13.1f} {r['frames']:7d}", flush=True)
    print(f"load average after: {' '.join(f'{v:.2f}' for v in os.getloadavg())}")


if __name__ == "__main__":
    main()
