"""Writing a calibration back into the cell file: the same text with the leader's base
(``[leader] base_xyz_m``, ``base_rpy_deg``) and the camera (``[follower.camera]`` as ``link``,
``xyz_m``, ``rpy_deg``) replaced, every other line kept, and the unified diff against the
original for the user to read. The new text is parsed back and must give the calibrated values
(to the digits written: 0.01 mm, 1e-5 deg).
"""

from __future__ import annotations

import difflib
import re
from typing import NamedTuple

import numpy as np

from stereotrack.calibration.errors import CalibrationError
from stereotrack.calibration.procedure import Calibration

__all__ = ["CellFileUpdate", "updated_cell_text"]

_HEADER = re.compile(r"^\s*\[\s*([A-Za-z0-9_.]+)\s*\]")


class CellFileUpdate(NamedTuple):
    text: str
    diff: str


def _vec(values: tuple[float, ...], digits: int) -> str:
    return "[" + ", ".join(f"{v:.{digits}f}" for v in values) + "]"


def _table_span(lines: list[str], table: str) -> tuple[int, int] | None:
    """[start, end) of a table's lines (its header first), None if absent."""
    start = None
    for i, line in enumerate(lines):
        m = _HEADER.match(line)
        if m is None:
            continue
        if start is not None:
            return start, i
        if m.group(1) == table:
            start = i
    return None if start is None else (start, len(lines))


def _set_keys(lines: list[str], table: str, values: dict[str, str], drop: tuple[str, ...] = (),
              note: str = "") -> list[str]:
    span = _table_span(lines, table)
    if span is None:
        parent = table.rpartition(".")[0]
        pspan = _table_span(lines, parent) if parent else None
        at = pspan[1] if pspan else len(lines)
        block = [f"[{table}]"] + ([note] if note else []) + [f"{k} = {v}" for k, v in
                                                               values.items()] + [""]
        return lines[:at] + block + lines[at:]
    start, end = span
    body = lines[start + 1:end]
    out: list[str] = []
    done: set[str] = set()
    for line in body:
        m = re.match(r"^(\s*)([A-Za-z0-9_]+)\s*=(.*)$", line)
        key = m.group(2) if m else None
        if key in drop:
            continue
        if key in values:
            comment = ""
            tail = m.group(3)  # type: ignore[union-attr]
            if "#" in tail and "]" in tail.split("#")[0] or ("#" in tail and "[" not in tail):
                comment = "  #" + tail.split("#", 1)[1]
            out.append(f"{key} = {values[key]}{comment}")
            done.add(key)
            continue
        out.append(line)
    missing = [f"{k} = {v}" for k, v in values.items() if k not in done]
    head = [lines[start]] + ([note] if note else [])
    return lines[:start] + head + missing + out + lines[end:]


def updated_cell_text(original: str, calibration: Calibration, source: str = "cell file"
                      ) -> CellFileUpdate:
    """The cell file with the calibration written in (module docstring)."""
    from stereotrack.cell.cell_file import CellFileError, parse_cell_file

    b, c = calibration.leader_base, calibration.camera
    lines = original.splitlines()
    lines = _set_keys(lines, "leader", {"base_xyz_m": _vec(b.xyz_m, 5),
                                        "base_rpy_deg": _vec(b.rpy_deg, 5)},
                      note=f"# leader base calibrated by stereotrack cell calibrate: +- "
                           f"{_vec(b.xyz_std_mm, 2)} mm, +- {_vec(b.rpy_std_deg, 4)} deg (1 sigma)")
    lines = _set_keys(lines, "follower.camera", {"link": f'"{calibration.flange}"',
                                                 "xyz_m": _vec(c.xyz_m, 5),
                                                 "rpy_deg": _vec(c.rpy_deg, 5)},
                      drop=("frame",),
                      note=f"# camera calibrated by stereotrack cell calibrate: +- "
                           f"{_vec(c.xyz_std_mm, 2)} mm, +- {_vec(c.rpy_std_deg, 4)} deg (1 sigma)")
    text = "\n".join(lines) + "\n"
    try:
        back = parse_cell_file(text, source)
    except CellFileError as exc:
        raise CalibrationError(f"the calibrated cell file does not load: {exc}") from None
    T = back.leader.T_world_base()
    if not (np.allclose(T[:3, 3], calibration.T_world_lbase[:3, 3], atol=2e-5)
            and np.allclose(T[:3, :3], calibration.T_world_lbase[:3, :3], atol=1e-6)):
        raise CalibrationError("the calibrated cell file reads back another leader base")
    T = back.camera.T_link_camera()
    if T is None or not np.allclose(T, calibration.T_flange_camera, atol=2e-5):
        raise CalibrationError("the calibrated cell file reads back another camera")
    diff = "".join(difflib.unified_diff(original.splitlines(keepends=True),
                                        text.splitlines(keepends=True), fromfile=source,
                                        tofile=f"{source} (calibrated)"))
    return CellFileUpdate(text, diff)
