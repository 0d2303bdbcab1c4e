"""A real rclpy node for tests/test_ros2_rclpy.py, run in the ROS 2 wheels' venv (not this
project's): subscribes what the cell publishes, publishes a target on /stereotrack/target_in
from a 50 Hz timer, prints ``ready`` once its endpoints exist and, after ``stop`` on its
standard input, one JSON line: the messages it got per topic and a sample of each."""

import json
import sys
import threading

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

TOPICS = {"/follower/joint_states": JointState, "/leader/joint_states": JointState,
          "/stereotrack/target": PointStamped, "/stereotrack/target_measured": PointStamped,
          "/stereotrack/pointing_error_deg": Float64, "/diagnostics": DiagnosticArray}
TARGET = (2.9, 0.3, 1.5)


def main() -> None:
    rclpy.init()
    node = Node("stereotrack_probe")
    counts = dict.fromkeys(TOPICS, 0)
    first: dict = {}

    def callback(name):
        def on(msg):
            counts[name] += 1
            first.setdefault(name, msg)
        return on

    for name, kind in TOPICS.items():
        node.create_subscription(kind, name, callback(name), 10)
    pub = node.create_publisher(PointStamped, "/stereotrack/target_in", 10)

    def publish():
        msg = PointStamped()
        msg.header.frame_id = "world"
        msg.header.stamp = node.get_clock().now().to_msg()
        msg.point.x, msg.point.y, msg.point.z = TARGET
        pub.publish(msg)

    node.create_timer(0.02, publish)
    stop = threading.Event()
    threading.Thread(target=lambda: (sys.stdin.readline(), stop.set()), daemon=True).start()
    print("ready", flush=True)
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    js = first.get("/follower/joint_states")
    pt = first.get("/stereotrack/target")
    diag = first.get("/diagnostics")
    print(json.dumps({
        "counts": counts,
        "joint_names": list(js.name) if js else None,
        "joint_positions": len(js.position) if js else None,
        "target_frame": pt.header.frame_id if pt else None,
        "diagnostic_names": [s.name for s in diag.status] if diag else None}), flush=True)
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
