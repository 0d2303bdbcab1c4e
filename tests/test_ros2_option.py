"""``--ros2`` and its options (stereotrack.cli.ros2_option): the domain from ROS_DOMAIN_ID, the
namespace's rules, and without the extra 'ros2' (cyclonedds blocked) the package, the command
line and the pure ROS 2 modules still import, and --ros2 names the install command."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from stereotrack.cli.ros2_option import add_ros2_arguments, check_ros2_arguments, ros2_options
from stereotrack.errors import InvalidInputError
from stereotrack.ros2.topics import check_namespace, dds_topic, joint_states, ros_name


def parse(*argv: str) -> argparse.Namespace:
    p = argparse.ArgumentParser()
    add_ros2_arguments(p)
    return p.parse_args(list(argv))


def test_the_domain_defaults_to_ros_domain_id(monkeypatch):
    monkeypatch.delenv("ROS_DOMAIN_ID", raising=False)
    assert ros2_options(parse("--ros2")).domain_id == 0
    monkeypatch.setenv("ROS_DOMAIN_ID", "42")
    assert ros2_options(parse("--ros2")).domain_id == 42
    assert ros2_options(parse("--ros2", "--ros-domain", "7")).domain_id == 7
    monkeypatch.setenv("ROS_DOMAIN_ID", "banana")
    with pytest.raises(InvalidInputError, match="ROS_DOMAIN_ID"):
        ros2_options(parse("--ros2"))


@pytest.mark.parametrize("argv", [("--target", "ros2"), ("--ros-domain", "3"),
                                  ("--ros-namespace", "a")])
def test_ros2_options_without_ros2_are_refused(argv):
    with pytest.raises(InvalidInputError):
        check_ros2_arguments(parse(*argv))


@pytest.mark.parametrize(("given", "expected"), [
    (None, ""), ("", ""), ("/", ""), ("cell", "/cell"), ("/lab/cell_2/", "/lab/cell_2")])
def test_namespaces(given, expected):
    assert check_namespace(given) == expected


@pytest.mark.parametrize("bad", ["9lives", "a//b", "a-b", "a b", "ü"])
def test_bad_namespaces_are_refused(bad):
    with pytest.raises(InvalidInputError):
        check_namespace(bad)


def test_dds_topic_names():
    assert dds_topic(joint_states("follower")) == "rt/follower/joint_states"
    assert dds_topic("/tf", "/lab") == "rt/lab/tf"
    assert ros_name("/stereotrack/target", "/lab") == "/lab/stereotrack/target"


_BLOCKED = """
import sys
class Block:
    def find_spec(self, name, path=None, target=None):
        if name == "cyclonedds" or name.startswith("cyclonedds."):
            raise ImportError("blocked: " + name)
        return None
sys.meta_path.insert(0, Block())
import stereotrack.ros2, stereotrack.ros2.target_filter, stereotrack.ros2.tf_tree
import stereotrack.ros2.topics, stereotrack.ros2.target_source
from stereotrack.cli.main import main
assert not any(m.startswith("cyclonedds") for m in sys.modules)
sys.exit(main(["cell", "run", "--simulated", "--ros2", "--duration-s", "1"]))
"""


def test_without_cyclonedds_everything_imports_and_ros2_names_the_install_command():
    done = subprocess.run([sys.executable, "-c", _BLOCKED], capture_output=True, text=True,
                          timeout=300)
    assert done.returncode not in (0,), done.stderr
    assert "the extra 'ros2'" in done.stderr and "pip install" in done.stderr, done.stderr
    assert "Traceback" not in done.stderr


def test_the_bridge_configuration_adds_eprosimas_compatibility_last():
    from stereotrack.ros2.cyclone_config import EPROSIMA_COMPAT, bridge_config

    assert bridge_config(None, None) == EPROSIMA_COMPAT
    assert bridge_config(None, None, eprosima_compat=False) is None
    assert bridge_config("<a/>", "file:///x.xml") == "<a/>," + EPROSIMA_COMPAT
    assert bridge_config(None, "file:///x.xml") == "file:///x.xml," + EPROSIMA_COMPAT
    assert bridge_config(None, "", eprosima_compat=False) is None
