"""Any robot from the command line: --robot, --camera-frame or a hand-eye link, --q-deg with the
robot's own joint count, joints locked by name, and the compiled path or a said fallback."""

from __future__ import annotations

import json

import numpy as np
import pytest
from other_arms import example_robot_data_urdf, seven_joint_arm_urdf

from stereotrack.cli.main import main
from stereotrack.robot import joint_reach_m, load_robot

FINGERS = ["--lock-joints", "finger_left", "finger_right"]


@pytest.fixture(scope="module")
def arm7(tmp_path_factory) -> str:
    return str(seven_joint_arm_urdf(tmp_path_factory.mktemp("arm7")))


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def test_fk_takes_the_robots_own_joint_count_with_fingers_locked(arm7, capsys) -> None:
    q = ["0", "30", "0", "-60", "0", "45", "0"]
    assert main(["fk", "--robot", arm7, "--camera-frame", "camera", *FINGERS, "--q-deg", *q,
                 "--json"]) == 0
    locked = _json(capsys)
    full = load_robot(arm7, camera_frame="camera")
    x, R = full.camera_pose(np.radians([float(v) for v in q] + [0.0, 0.0]))
    assert np.allclose(locked["position_m"], x, atol=1e-12)
    assert np.allclose(locked["rotation"], R, atol=1e-12)
    # without the lock the robot has 9 joints, and the message names them
    assert main(["fk", "--robot", arm7, "--camera-frame", "camera", "--q-deg", *q]) == 2
    err = capsys.readouterr().err
    assert "9 values in degrees, one per joint (j1, j2, j3, j4, j5, j6, j7, finger_left, " \
           "finger_right), got 7 values" in err


def test_a_locked_joint_at_a_value_and_bad_lock_requests(arm7, capsys) -> None:
    q = ["10"] * 7
    assert main(["fk", "--robot", arm7, "--camera-frame", "camera", "--lock-joints",
                 "finger_left=20", "finger_right", "--q-deg", *q, "--json"]) == 0
    _json(capsys)
    for lock, words in ((["nope"], "unknown joint to lock"), (["finger_left=90"], "finger_left"),
                        (["finger_left=x"], "NAME=VALUE")):
        assert main(["fk", "--robot", arm7, "--lock-joints", *lock, "--q-deg", *q]) == 2
        err = capsys.readouterr().err
        assert words in err and len(err.strip().splitlines()) == 1


def test_hand_eye_link_and_transform_equal_the_urdf_camera_frame(arm7, capsys) -> None:
    q = ["5", "20", "-10", "-50", "15", "30", "-20"]
    main(["fk", "--robot", arm7, *FINGERS, "--camera-frame", "camera", "--q-deg", *q, "--json"])
    frame = _json(capsys)
    main(["fk", "--robot", arm7, *FINGERS, "--camera-link", "l7", "--camera-xyz-rpy", "0", "0",
          "0.15", "0", "0", "0", "--q-deg", *q, "--json"])
    hand_eye = _json(capsys)
    assert np.allclose(frame["position_m"], hand_eye["position_m"], atol=1e-12)
    assert np.allclose(frame["rotation"], hand_eye["rotation"], atol=1e-12)
    assert main(["fk", "--robot", arm7, "--camera-link", "l7", "--q-deg", *q]) == 2
    assert "both options or neither" in capsys.readouterr().err


def test_without_tool0_the_camera_is_the_last_link_and_that_is_said_once(arm7, capsys) -> None:
    assert main(["fk", "--robot", arm7, *FINGERS, "--q-deg", *["0"] * 7]) == 0
    err = capsys.readouterr().err
    assert err.count("has no frame 'tool0'") == 1


def test_a_missing_urdf_file_is_no_such_file(capsys) -> None:
    assert main(["fk", "--robot", "nope.urdf", "--q-deg", "0", "0", "0", "0", "0", "0"]) == 2
    err = capsys.readouterr().err
    assert "no such file" in err and "unknown robot" not in err
    assert main(["fk", "--robot", "nope", "--q-deg", "0"]) == 2
    assert "unknown robot" in capsys.readouterr().err


def test_singularity_takes_the_robot_options_and_its_joint_count(arm7, capsys) -> None:
    assert main(["singularity", "--camera-frame", "tool0", "--q-deg", "0", "-90", "90", "0",
                 "45", "0", "--json"]) == 0
    assert _json(capsys)["rank_J"] == 6
    assert main(["singularity", "--robot", arm7, "--camera-frame", "camera", *FINGERS,
                 "--q-deg", *["0"] * 7, "--json"]) == 0
    assert _json(capsys)["rank_J"] < 6  # stretched straight up: singular
    assert main(["singularity", "--q-deg", "0", "0", "0"]) == 2
    assert "6 values in degrees" in capsys.readouterr().err


def test_simulate_another_arm_on_the_compiled_path(arm7, capsys) -> None:
    assert main(["simulate", "--robot", arm7, "--camera-frame", "camera", *FINGERS,
                 "--scenario", "static", "--target-m", "1.0", "0.6", "0.8", "--json"]) == 0
    s = _json(capsys)
    assert s["robot"] == "arm7" and s["compiled_path"] is True
    assert s["initial_error_deg"] > 10 and s["final_error_deg"] < 1e-3
    assert s["warnings"] == []


def test_simulate_an_arm_the_compiled_path_cannot_take_says_so_once(arm7, capsys,
                                                                    caplog) -> None:
    """The fingers unlocked are prismatic joints: the reference path runs, said in one line."""
    assert main(["simulate", "--robot", arm7, "--camera-frame", "camera", "--scenario",
                 "static", "--target-m", "1.0", "0.6", "0.8", "--duration-s", "3",
                 "--json"]) == 0
    captured = capsys.readouterr()
    s = json.loads(captured.out)
    assert s["compiled_path"] is False and s["final_error_deg"] < 0.01
    said = [r.getMessage() for r in caplog.records if "compiled path cannot" in r.getMessage()]
    assert len(said) == 1 and "revolute" in said[0] and "finger_left" in said[0]


def test_the_q_deg_of_simulate_has_the_robots_count(arm7, capsys) -> None:
    assert main(["simulate", "--robot", arm7, "--camera-frame", "camera", *FINGERS,
                 "--scenario", "static", "--q-deg", "0", "0", "0"]) == 2
    assert "7 values in degrees" in capsys.readouterr().err


UR5 = example_robot_data_urdf("ur_description/urdf/ur5_robot.urdf")


@pytest.mark.skipif(UR5 is None, reason="example-robot-data is not installed (test extra)")
def test_a_ur5_from_example_robot_data_converges_on_the_compiled_path(capsys) -> None:
    assert main(["simulate", "--robot", str(UR5), "--scenario", "static", "--json"]) == 0
    s = _json(capsys)
    assert s["robot"] == "ur5_robot" and s["compiled_path"] is True
    assert s["final_error_deg"] < 1e-4 and s["time_to_0_1deg_s"] is not None


PANDA = example_robot_data_urdf("panda_description/urdf/panda.urdf")


@pytest.mark.skipif(PANDA is None, reason="example-robot-data is not installed (test extra)")
def test_a_panda_with_its_fingers_locked(capsys) -> None:
    q = ["0", "-30", "0", "-120", "0", "90", "45"]
    assert main(["fk", "--robot", str(PANDA), "--camera-frame", "panda_hand", "--lock-joints",
                 "panda_finger_joint1", "panda_finger_joint2", "--q-deg", *q, "--json"]) == 0
    assert len(_json(capsys)["position_m"]) == 3


def test_reach_bounds_the_camera_distance_over_random_configurations(arm7) -> None:
    for robot in (load_robot("kr16_2"), load_robot(arm7, camera_frame="camera")):
        reach = joint_reach_m(robot)
        rng = np.random.default_rng(0)
        base = robot.T_world_base[:3, 3]
        worst = max(float(np.linalg.norm(robot.camera_pose(
            rng.uniform(robot.lower_rad, robot.upper_rad))[0] - base)) for _ in range(300))
        assert worst <= reach
        assert worst >= 0.6 * reach  # a bound, not a wild over-estimate


def test_a_robot_without_meshes_is_drawn_as_boxes_along_its_links(arm7) -> None:
    """The viewer's stand-in meshes: each link's box reaches its child joint's origin."""
    import pinocchio as pin

    from stereotrack.view.robot_meshes import link_meshes, stick_meshes

    robot = load_robot(arm7, camera_frame="camera")
    meshes = stick_meshes(robot)
    model = robot.model
    assert {"l0", "l2", "l4", "l6"} <= set(meshes)
    for name, parts in meshes.items():
        frame = model.frames[model.getFrameId(name)]
        children = [c for c in range(1, model.njoints) if model.parents[c] == frame.parentJoint]
        for c in children:
            end = frame.placement.inverse().act(model.jointPlacements[c].translation)
            inside = [np.all(p.vertices_m.min(axis=0) - 1e-12 <= end)
                      and np.all(end <= p.vertices_m.max(axis=0) + 1e-12) for p in parts]
            assert any(inside) or np.linalg.norm(end) < 1e-6, (name, c)
        assert frame.type == pin.FrameType.BODY
    again = link_meshes(robot)
    assert set(again) == set(meshes)
    for name, parts in meshes.items():
        assert all(np.array_equal(a.vertices_m, b.vertices_m) for a, b in
                   zip(parts, again[name], strict=True))
