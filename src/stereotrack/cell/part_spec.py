"""The part the cell's follower paints or polishes: ``[part]`` of the cell file, read by
``stereotrack surface run CELL`` (paper, eq 25).

    [part]
    mesh              "panel" or "elbow" (a shipped sample, :mod:`stereotrack.mesh_samples`) or a
                      mesh file (STL, OBJ, PLY; a relative path is the cell file's directory's)
    units             the mesh file's length unit: "m" (the default) or "mm"
    xyz_m, rpy_deg    the part frame in the cell's world (m, deg; R = Rz(yaw) Ry(pitch) Rx(roll));
                      default a sample's own pose, a file's the world origin

The table is optional (a cell that paints nothing has none). ``surface run`` paints it unless
``--mesh`` or ``--sample`` names another part; ``--pose`` places it elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["PartSpec", "read_part"]

_KEYS = {"mesh", "units", "xyz_m", "rpy_deg"}


@dataclass(frozen=True)
class PartSpec:
    mesh: str
    """As written: a sample's name or the file's path."""
    path: Path | None
    """The mesh file, resolved (None: a shipped sample)."""
    units: str
    xyz_m: tuple[float, float, float]
    rpy_deg: tuple[float, float, float]

    @property
    def sample(self) -> str | None:
        """The shipped sample's name (None: a file)."""
        return self.mesh if self.path is None else None

    @property
    def pose(self) -> tuple[float, ...]:
        """X Y Z R P Y, as ``--pose`` takes it."""
        return (*self.xyz_m, *self.rpy_deg)


def read_part(r: Any, data: dict, base_dir: Path | None) -> PartSpec | None:
    """``[part]`` (module docstring) through the cell file's reader ``r`` (its problems, with
    their keys and lines); None: no such table."""
    from stereotrack.mesh_samples import SAMPLES
    from stereotrack.mesh_surface import MESH_SUFFIXES

    if "part" not in data:
        return None
    t = r.table(data, "part", _KEYS)
    mesh = r.text(t, "part.mesh", None)
    if mesh is None:
        r.problem("part.mesh", f"expected a shipped sample ({', '.join(SAMPLES)}) or a mesh "
                               f"file ({', '.join(MESH_SUFFIXES)}), got none")
        return None
    units = r.choice(t, "part.units", "m", ("m", "mm"))
    path = None
    origin = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    if mesh in SAMPLES:
        s = SAMPLES[mesh]
        origin = (s.pose_xyz_m, s.pose_rpy_deg)
        if "units" in t:
            r.problem("part.units", f"expected none for the shipped sample {mesh!r} (in "
                                    f"metres), got {units!r}")
    else:
        path = Path(mesh) if base_dir is None else (base_dir / mesh).resolve()
        if path.suffix.lower() not in MESH_SUFFIXES:
            r.problem("part.mesh", f"expected a shipped sample ({', '.join(SAMPLES)}) or a "
                                   f"mesh file ({', '.join(MESH_SUFFIXES)}), got {mesh!r}")
        elif not path.is_file():
            r.problem("part.mesh", f"expected a mesh file, got {mesh!r}: no such file "
                                   f"({path})")
    xyz = r.vector(t, "part.xyz_m", origin[0])
    rpy = r.vector(t, "part.rpy_deg", origin[1])
    return PartSpec(mesh, path, units, xyz, rpy)  # type: ignore[arg-type]
