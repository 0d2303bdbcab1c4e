"""A reader for the subset of COLLADA (.dae) that the robot mesh packages use.

Reads triangle geometry and its diffuse colour: ``<triangles>`` and triangulated ``<polylist>``
primitives (polygons split as fans), their ``VERTEX`` positions, the ``<matrix>`` of every
scene node that instances a geometry (nested nodes compose), the ``<unit meter=...>`` scale
and each material's ``<diffuse><color>``. Textures, normals (recomputed when drawing),
cameras and lights are ignored. Vertices come out in metres, in the file's root frame (for a
URDF mesh: the link frame, before the URDF visual origin).

Parts with the same material are merged, so a link is one mesh per colour.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import NamedTuple

import numpy as np

from stereotrack.view.errors import MeshFileError

__all__ = ["MeshPart", "read_collada"]

_DEFAULT_RGB = (0.6, 0.6, 0.6)


class MeshPart(NamedTuple):
    """A triangle mesh of one colour."""

    vertices_m: np.ndarray
    """(V, 3) float64 vertex positions."""
    faces: np.ndarray
    """(F, 3) int32 vertex indices, counter-clockwise seen from outside."""
    rgb: tuple[float, float, float]
    """Diffuse colour, components in [0, 1] (as in the file: usually linear, not sRGB)."""
    material: str
    """The material's name (e.g. ``RAL2003``), "" if none."""


def _strip_namespaces(root: ET.Element) -> None:
    for el in root.iter():
        if isinstance(el.tag, str) and "}" in el.tag:
            el.tag = el.tag.split("}", 1)[1]


def _floats(text: str | None) -> np.ndarray:
    return np.array((text or "").split(), dtype=float)


def _ints(text: str | None) -> np.ndarray:
    return np.array((text or "").split(), dtype=np.int64)


def _colours(root: ET.Element) -> dict[str, tuple[tuple[float, float, float], str]]:
    """Material id -> (diffuse RGB, material name)."""
    effects: dict[str, tuple[float, float, float]] = {}
    for effect in root.iter("effect"):
        colour = effect.find(".//diffuse/color")
        if colour is not None:
            rgba = _floats(colour.text)
            if rgba.size >= 3:
                effects[effect.get("id", "")] = tuple(float(c) for c in rgba[:3])
    materials: dict[str, tuple[tuple[float, float, float], str]] = {}
    for material in root.iter("material"):
        inst = material.find("instance_effect")
        url = inst.get("url", "").lstrip("#") if inst is not None else ""
        mid = material.get("id", "")
        materials[mid] = (effects.get(url, _DEFAULT_RGB), material.get("name", mid))
    return materials


def _primitive_triangles(prim: ET.Element, path: str) -> tuple[str, np.ndarray]:
    """(VERTEX source id, (F, 3) indices into it) of a <triangles> or <polylist>."""
    inputs = prim.findall("input")
    if not inputs:
        raise MeshFileError(path, f"<{prim.tag}> without <input>")
    stride = 1 + max(int(i.get("offset", "0")) for i in inputs)
    vertex = next((i for i in inputs if i.get("semantic") == "VERTEX"), None)
    if vertex is None:
        raise MeshFileError(path, f"<{prim.tag}> without a VERTEX input")
    p = _ints(prim.findtext("p"))
    if p.size % stride:
        raise MeshFileError(path, f"<p> of {p.size} indices is not a multiple of {stride}")
    idx = p.reshape(-1, stride)[:, int(vertex.get("offset", "0"))]
    if prim.tag == "triangles":
        if idx.size % 3:
            raise MeshFileError(path, "<triangles> index count not a multiple of 3")
        return vertex.get("source", "").lstrip("#"), idx.reshape(-1, 3)
    counts = _ints(prim.findtext("vcount"))
    if counts.sum() != idx.size or np.any(counts < 3):
        raise MeshFileError(path, "<polylist> vcount does not match its indices")
    if np.all(counts == 3):
        return vertex.get("source", "").lstrip("#"), idx.reshape(-1, 3)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    tris = [(idx[s], idx[s + k], idx[s + k + 1])
            for s, c in zip(starts, counts, strict=True) for k in range(1, c - 1)]
    return vertex.get("source", "").lstrip("#"), np.array(tris, dtype=np.int64)


def _geometries(root: ET.Element, path: str) -> dict[str, list[tuple[str, np.ndarray]]]:
    """Geometry id -> list of (material symbol, (F, 3, 3) triangle corners)."""
    out: dict[str, list[tuple[str, np.ndarray]]] = {}
    for geometry in root.iter("geometry"):
        mesh = geometry.find("mesh")
        if mesh is None:
            continue
        sources: dict[str, np.ndarray] = {}
        for source in mesh.findall("source"):
            accessor = source.find(".//accessor")
            stride = int(accessor.get("stride", "3")) if accessor is not None else 3
            values = _floats(source.findtext("float_array"))
            if stride >= 3 and values.size % stride == 0:
                sources[source.get("id", "")] = values.reshape(-1, stride)[:, :3]
        for vertices in mesh.findall("vertices"):
            position = next((i for i in vertices.findall("input")
                             if i.get("semantic") == "POSITION"), None)
            if position is not None:
                src = position.get("source", "").lstrip("#")
                if src in sources:
                    sources[vertices.get("id", "")] = sources[src]
        parts = []
        for prim in list(mesh.findall("triangles")) + list(mesh.findall("polylist")):
            source_id, tri = _primitive_triangles(prim, path)
            if source_id not in sources:
                raise MeshFileError(path, f"unknown vertex source {source_id!r}")
            positions = sources[source_id]
            if tri.size and (tri.min() < 0 or tri.max() >= positions.shape[0]):
                raise MeshFileError(path, "a vertex index out of range")
            parts.append((prim.get("material", ""), positions[tri]))
        out[geometry.get("id", "")] = parts
    return out


def _walk(node: ET.Element, T_parent: np.ndarray, found: list[tuple[np.ndarray, ET.Element]]):
    T = T_parent
    for matrix in node.findall("matrix"):
        m = _floats(matrix.text)
        if m.size == 16:
            T = T @ m.reshape(4, 4)
    for inst in node.findall("instance_geometry"):
        found.append((T, inst))
    for child in node.findall("node"):
        _walk(child, T, found)


def read_collada(path: str | Path) -> tuple[MeshPart, ...]:
    """The coloured triangle meshes of a .dae file, in metres (see module docstring)."""
    path = Path(path)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError) as exc:
        raise MeshFileError(str(path), f"cannot read: {exc}") from None
    _strip_namespaces(root)
    unit = root.find("asset/unit")
    scale = float(unit.get("meter", "1")) if unit is not None else 1.0
    colours = _colours(root)
    geometries = _geometries(root, str(path))
    placed: list[tuple[np.ndarray, ET.Element]] = []
    for scene in root.iter("visual_scene"):
        for node in scene.findall("node"):
            _walk(node, np.eye(4), placed)
    by_colour: dict[tuple[tuple[float, float, float], str], list[np.ndarray]] = {}
    for T, inst in placed:
        binding = {m.get("symbol", ""): m.get("target", "").lstrip("#")
                   for m in inst.iter("instance_material")}
        for symbol, corners in geometries.get(inst.get("url", "").lstrip("#"), []):
            colour = colours.get(binding.get(symbol, symbol), (_DEFAULT_RGB, ""))
            if np.linalg.det(T[:3, :3]) < 0:  # a mirroring node: keep the winding
                corners = corners[:, ::-1]
            world = corners.reshape(-1, 3) @ T[:3, :3].T + T[:3, 3]
            by_colour.setdefault(colour, []).append(world * scale)
    if not by_colour:
        raise MeshFileError(str(path), "no triangle geometry in the visual scene")
    parts = []
    for (rgb, material), chunks in by_colour.items():
        corners = np.concatenate(chunks)
        vertices, inverse = np.unique(np.round(corners, 9), axis=0, return_inverse=True)
        faces = inverse.reshape(-1, 3).astype(np.int32)
        parts.append(MeshPart(vertices, faces, rgb, material))
    return tuple(parts)
