"""What a finished study hands the user: the best placement and the cell's own, the floor map
(DIR/floor_map.png) and the proposed cell file (DIR/proposed_cell.toml)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from stereotrack.study.figures import PlacementFigures
from stereotrack.study.floor_map import plot_floor_map
from stereotrack.study.placements import Placement
from stereotrack.study.proposed_cell import write_proposed_cell

__all__ = ["placement_entry", "write_outputs"]


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def placement_entry(table: dict[str, np.ndarray], row: int) -> dict[str, Any]:
    """One placement's pose and figures, as JSON values (nan as null)."""
    names = ("placement", *Placement._fields[1:], "blocked", *PlacementFigures._fields, "rank")
    out = {name: _plain(table[name][row]) for name in names}
    out["start_deg"] = [_plain(v) for v in np.asarray(table["start_deg"][row]).tolist()]
    return out


def write_outputs(cell_file, cell_text: str, table: dict[str, np.ndarray],  # noqa: ANN001
                  out_dir: Path) -> dict[str, Any]:
    """The figures and files of the module docstring; returns the summary's entries."""
    best_row = int(np.argmin(table["rank"]))
    lab_row = int(np.flatnonzero(table["placement"] == 0)[0])
    best = placement_entry(table, best_row)
    lab = placement_entry(table, lab_row)
    floor_map = plot_floor_map(cell_file, table, out_dir / "floor_map.png")
    placement = Placement(best["placement"], best["x_m"], best["y_m"], best["yaw_deg"],
                          best["height_m"])
    note = (f"proposed by stereotrack study layout from {cell_file.source}: the best placement "
            f"(rank 1 of {len(table['rank'])}, score {best['score']:.3f}); the cell file's own "
            f"ranks {lab['rank']} (score {lab['score']:.3f})")
    proposed = write_proposed_cell(cell_file, cell_text, placement,
                                   out_dir / "proposed_cell.toml", note)
    return {"best": best, "lab_rank": lab["rank"], "lab": lab, "floor_map": str(floor_map),
            "proposed_cell": str(proposed)}
