"""The best placement written as a cell file: a copy of the user's with the follower's base moved.

The copy is the original text, line for line (comments kept), with ``base_xyz_m`` and
``base_rpy_deg`` of the ``[follower]`` table replaced (added after the table's header where
the original leaves them out) and a comment at the top saying where it comes from. A file
reference that is relative to the original's folder (``collision``, a robot ``model`` URDF,
``remote.keys``) is made absolute, since the copy lives elsewhere. The copy is parsed back
(:func:`stereotrack.cell.cell_file.parse_cell_file`) before it is written: it is a valid cell
file with the new base. The user's file is never written.
"""

from __future__ import annotations

import re
from pathlib import Path

from stereotrack.study.placements import Placement

__all__ = ["proposed_cell_text", "write_proposed_cell"]

_FILE_KEYS = re.compile(r'^(\s*(?:collision|model|keys)\s*=\s*)"([^"]+)"(.*)$')


def _absolute(line: str, base_dir: Path | None) -> str:
    from stereotrack.robot import KNOWN_ROBOTS

    m = _FILE_KEYS.match(line)
    if m is None or base_dir is None:
        return line
    value = m.group(2)
    if value in KNOWN_ROBOTS or value == "paper_lab" or Path(value).is_absolute():
        return line
    return f'{m.group(1)}"{(base_dir / value).resolve()}"{m.group(3)}'


def proposed_cell_text(text: str, placement: Placement, floor_z_m: float, note: str,
                       base_dir: Path | None = None) -> str:
    """The module docstring's copy of ``text``."""
    xyz = (f"base_xyz_m = [{placement.x_m:.4f}, {placement.y_m:.4f}, "
           f"{floor_z_m + placement.height_m:.4f}]")
    rpy = f"base_rpy_deg = [0.0, 0.0, {placement.yaw_deg:.3f}]"
    out, table, seen = [], "", set()
    for line in text.splitlines():
        header = re.match(r"^\s*\[+\s*([^\]]+?)\s*\]+", line)
        if header:
            if table == "follower":
                out.extend(k for name, k in (("xyz", xyz), ("rpy", rpy)) if name not in seen)
            table = header.group(1)
            out.append(line)
            continue
        if table == "follower" and re.match(r"^\s*base_xyz_m\s*=", line):
            comment = line.split("#", 1)[1] if "#" in line else ""
            line, _ = xyz + (f"  # {comment.strip()}" if comment else ""), seen.add("xyz")
        elif table == "follower" and re.match(r"^\s*base_rpy_deg\s*=", line):
            comment = line.split("#", 1)[1] if "#" in line else ""
            line, _ = rpy + (f"  # {comment.strip()}" if comment else ""), seen.add("rpy")
        out.append(_absolute(line, base_dir))
    if table == "follower":
        out.extend(k for name, k in (("xyz", xyz), ("rpy", rpy)) if name not in seen)
    return f"# {note}\n" + "\n".join(out) + "\n"


def write_proposed_cell(cell_file, text: str, placement: Placement, path: Path,  # noqa: ANN001
                        note: str) -> Path:
    """Write the copy to ``path`` (never the original), after parsing it back."""
    from stereotrack.cell.cell_file import parse_cell_file

    floor = cell_file.collision.floor_z_m or 0.0
    copy = proposed_cell_text(text, placement, floor, note, cell_file.base_dir)
    parse_cell_file(copy, str(path), path.parent)
    if Path(cell_file.source).resolve() == path.resolve():
        from stereotrack.errors import InvalidInputError

        raise InvalidInputError("--out", "a directory other than the cell file's own",
                                f"{path} is the cell file")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(copy, encoding="utf-8")
    return path
