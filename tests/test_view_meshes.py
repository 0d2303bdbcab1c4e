"""Robot meshes: the COLLADA reader, the rtb-data KR 16-2 set, link poses, primitives."""

from __future__ import annotations

import numpy as np
import pytest

from stereotrack.sim import paper_cell
from stereotrack.view.collada import read_collada
from stereotrack.view.errors import MeshFileError
from stereotrack.view.link_poses import LinkPoser, wxyz_from_matrix
from stereotrack.view.primitives import box, floor_tiles, icosphere

_DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="millimetre" meter="0.001"/><up_axis>Z_UP</up_axis></asset>
  <library_effects>
    <effect id="red-effect"><profile_COMMON><technique sid="common"><phong>
      <diffuse><color sid="diffuse">0.8 0.1 0.1 1</color></diffuse>
    </phong></technique></profile_COMMON></effect>
  </library_effects>
  <library_materials>
    <material id="red-material" name="RED"><instance_effect url="#red-effect"/></material>
  </library_materials>
  <library_geometries>
    <geometry id="quad-mesh">
      <mesh>
        <source id="quad-positions">
          <float_array id="quad-positions-array" count="15">
            0 0 0  1000 0 0  1000 1000 0  0 1000 0  9 9 9</float_array>
          <technique_common><accessor source="#quad-positions-array" count="5" stride="3"/>
          </technique_common>
        </source>
        <vertices id="quad-vertices">
          <input semantic="POSITION" source="#quad-positions"/></vertices>
        <polylist material="red-material" count="1">
          <input semantic="VERTEX" source="#quad-vertices" offset="0"/>
          <input semantic="NORMAL" source="#quad-vertices" offset="1"/>
          <vcount>4</vcount>
          <p>0 0 1 0 2 0 3 0</p>
        </polylist>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="Scene">
      <node id="outer"><matrix>1 0 0 0 0 1 0 0 0 0 1 500 0 0 0 1</matrix>
        <node id="quad"><matrix>2 0 0 0 0 2 0 0 0 0 2 0 0 0 0 1</matrix>
          <instance_geometry url="#quad-mesh">
            <bind_material><technique_common>
              <instance_material symbol="red-material" target="#red-material"/>
            </technique_common></bind_material>
          </instance_geometry>
        </node>
      </node>
    </visual_scene>
  </library_visual_scenes>
</COLLADA>
"""


def test_collada_reader_triangulates_scales_and_places(tmp_path):
    path = tmp_path / "quad.dae"
    path.write_text(_DAE)
    (part,) = read_collada(path)
    assert part.material == "RED" and part.rgb == pytest.approx((0.8, 0.1, 0.1))
    assert part.faces.shape == (2, 3)  # the quad as a fan
    corners = part.vertices_m[part.faces].reshape(-1, 3)
    # mm -> m, nested node matrices: scale 2 then lift 500 mm
    assert corners.min(axis=0) == pytest.approx([0.0, 0.0, 0.5])
    assert corners.max(axis=0) == pytest.approx([2.0, 2.0, 0.5])
    assert part.vertices_m.shape == (4, 3)  # the unused vertex is dropped


@pytest.mark.parametrize("broken", [
    ("<p>0 0 1 0 2 0 3 0</p>", "<p>0 0 1 0 2 0 3</p>"),
    ("<vcount>4</vcount>", "<vcount>5</vcount>"),
    ("<p>0 0 1 0 2 0 3 0</p>", "<p>0 0 1 0 2 0 7 0</p>"),
    ('semantic="VERTEX"', 'semantic="TEXCOORD"'),
    ("<COLLADA", "<<COLLADA"),
])
def test_collada_reader_refuses_broken_files(tmp_path, broken):
    path = tmp_path / "bad.dae"
    path.write_text(_DAE.replace(*broken))
    with pytest.raises(MeshFileError):
        read_collada(path)


def test_missing_mesh_file(tmp_path):
    with pytest.raises(MeshFileError, match="cannot read"):
        read_collada(tmp_path / "none.dae")


def test_kr16_meshes_fit_the_kinematics():
    """rtb-data's KR 16-2 meshes are in stereotrack's link frames (same URDF origins)."""
    pytest.importorskip("rtbdata")
    from stereotrack.view.robot_meshes import robot_meshes

    meshes = robot_meshes("kr16_2")
    assert set(meshes) == {"base_link", *(f"link_{i}" for i in range(1, 7))}
    # the flange face of link 6 is 0.158 m along its x axis (URDF joint a6-flange)
    link6 = np.concatenate([p.vertices_m for p in meshes["link_6"]])
    assert link6[:, 0].max() == pytest.approx(0.158, abs=1e-3)
    # the base stands on z = 0 and reaches up to A2's height-ish, under 0.675 m (A1 origin)
    base = np.concatenate([p.vertices_m for p in meshes["base_link"]])
    assert base[:, 2].min() == pytest.approx(0.0, abs=1e-3) and base[:, 2].max() < 0.675
    # link 2 spans the 0.68 m from A2 to A3 along its x axis
    link2 = np.concatenate([p.vertices_m for p in meshes["link_2"]])
    assert link2[:, 0].min() < 0.0 < 0.68 < link2[:, 0].max()
    assert sum(p.faces.shape[0] for parts in meshes.values() for p in parts) > 10000


def test_link_poses_place_the_leader_upside_down():
    cell = paper_cell()
    poser = LinkPoser(cell.leader)
    q = np.zeros(6)
    poses = poser.poses(q)
    base = poses["base_link"]
    assert base.p_world_m == pytest.approx(cell.leader.T_world_base[:3, 3])
    assert base.R_world_link[:, 2] == pytest.approx([0.0, 0.0, -1.0])
    x, R = cell.leader.camera_pose(q)
    assert poses["tool0"].p_world_m == pytest.approx(x)
    assert poses["tool0"].R_world_link == pytest.approx(R)


@pytest.mark.parametrize("seed", range(5))
def test_quaternions_round_trip(seed):
    rng = np.random.default_rng(seed)
    A = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    R = A * np.sign(np.linalg.det(A))
    w, x, y, z = wxyz_from_matrix(R)
    R2 = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ])
    assert R2 == pytest.approx(R, abs=1e-12) and w >= 0


def test_primitives():
    b = box((1.0, 2.0, 3.0), (0.0, 0.0, 1.5), (1.0, 1.0, 1.0))
    assert b.vertices_m.min(axis=0) == pytest.approx([-0.5, -1.0, 0.0])
    corners = b.vertices_m[b.faces]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    outward = np.einsum("ij,ij->i", normals, corners.mean(axis=1) - [0.0, 0.0, 1.5])
    assert np.all(outward > 0)  # counter-clockwise seen from outside
    s = icosphere(0.5, (1.0, 0.0, 0.0), subdivisions=2)
    assert s.faces.shape == (320, 3)
    assert np.linalg.norm(s.vertices_m, axis=1) == pytest.approx(np.full(162, 0.5))
    light, dark = floor_tiles((0.0, 0.0), 2.0, 1.0, (1, 1, 1), (0, 0, 0))
    assert light.faces.shape == dark.faces.shape == (16, 3)  # 16 tiles, 8 each, 2 triangles
