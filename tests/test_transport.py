"""`--transport` (spfp_bringup.transport): the UDP-only profile removes Fast DDS's shared memory from a
process and still lets it talk to the default ones on this machine."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from spfp_bringup.cli import build_parser
from spfp_bringup.transport import profile_path, transport_env

pytestmark = pytest.mark.ros

# a node that publishes a string and counts those of the other nodes, then prints its Fast DDS thread names
NODE = """
import os, sys, time, rclpy
from std_msgs.msg import String
rclpy.init(); node = rclpy.create_node("transport_probe_" + sys.argv[1]); heard = set()
pub = node.create_publisher(String, "/transport_probe", 10)
node.create_subscription(String, "/transport_probe", lambda m: heard.add(m.data), 10)
end = time.monotonic() + 20.0
while time.monotonic() < end and len(heard) < 2:
    rclpy.spin_once(node, timeout_sec=0.05)
    pub.publish(String(data=sys.argv[1]))
end = time.monotonic() + 3.0  # the other one may still wait for ours (its match may come later)
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05); pub.publish(String(data=sys.argv[1]))
task = f"/proc/{os.getpid()}/task"
threads = {open(f"{task}/{t}/comm").read().strip() for t in os.listdir(task)}
print(",".join(sorted(heard)), any(t.startswith("dds.shm") for t in threads))
"""


def test_udp_drops_shared_memory_and_still_talks_to_a_shared_memory_process():
    env = dict(os.environ)
    procs = {
        "udp": subprocess.Popen([sys.executable, "-c", NODE, "udp"], env=transport_env("udp", env),
                                stdout=subprocess.PIPE, text=True),
        "shm": subprocess.Popen([sys.executable, "-c", NODE, "shm"], env=transport_env("shm", env),
                                stdout=subprocess.PIPE, text=True),
    }  # fmt: skip
    out = {}
    try:
        for name, p in procs.items():
            out[name] = p.communicate(timeout=60)[0].split()
            assert p.returncode == 0, name
    finally:
        for p in procs.values():
            if p.poll() is None:
                p.kill()
    assert out["udp"] == ["shm,udp", "False"], out  # heard both, no shared-memory threads
    assert out["shm"] == ["shm,udp", "True"], out  # (with ./spfp's localhost range: shared memory)


def test_transport_env_sets_the_profile_and_rejects_what_it_cannot_do():
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": "7"}
    assert transport_env("shm", env) == env
    udp = transport_env("udp", env)
    assert udp["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET" and udp["ROS_DOMAIN_ID"] == "7"
    assert udp["FASTRTPS_DEFAULT_PROFILES_FILE"] == str(profile_path()) and profile_path().is_file()
    assert "127.0.0.1" in profile_path().read_text()
    with pytest.raises(ValueError, match="'tcp': not one of udp, shm"):
        transport_env("tcp", env)
    with pytest.raises(ValueError, match="RMW_IMPLEMENTATION is rmw_cyclonedds_cpp"):
        transport_env("udp", {**env, "RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"})
    with pytest.raises(ValueError, match="sets FASTRTPS_DEFAULT_PROFILES_FILE, which is already /my.xml"):
        transport_env("udp", {**env, "FASTRTPS_DEFAULT_PROFILES_FILE": "/my.xml"})
    # the deprecated ROS_LOCALHOST_ONLY=1 would bring back the localhost range (and shared memory)
    assert "ROS_LOCALHOST_ONLY" not in transport_env("udp", {**env, "ROS_LOCALHOST_ONLY": "1"})


def test_launch_and_demo_take_the_option_and_refuse_it_before_making_anything(tmp_path):
    p = build_parser()
    assert p.parse_args(["launch", "--transport", "udp"]).transport == "udp"
    assert p.parse_args(["launch", "--transport", "shm"]).transport == "shm"
    assert p.parse_args(["demo"]).transport is None  # udp, and refused with --embedded only if given
    with pytest.raises(SystemExit):
        p.parse_args(["launch", "--transport", "default"])
    out = tmp_path / "demo"
    # (not another RMW: rcl ends any rclpy process whose RMW_IMPLEMENTATION is not installed, with 102)
    env = {**os.environ, "FASTRTPS_DEFAULT_PROFILES_FILE": "/my.xml"}
    cmd = [sys.executable, "-m", "spfp_bringup.cli", "demo", "--transport", "udp", "--out", str(out)]
    res = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "FASTRTPS_DEFAULT_PROFILES_FILE, which is already /my.xml" in res.stderr, res.stderr
    assert not out.exists()
    res = subprocess.run([*cmd[:-2], "--embedded", "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert res.returncode == 2 and "--embedded run uses no DDS" in res.stderr, res.stderr
    assert not out.exists()
