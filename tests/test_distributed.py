"""System tests of the distributed nodes (issue 3): real processes over DDS on this machine.

Short scenarios keep them quick: composed lockstep equals the embedded run, a scheduled switch through
the parameter service happens at the same step as in the embedded run, an arbitrary switch by parameter
brings the team onto the new constraint, rejected parameters change nothing on either node, and the
realtime mode runs."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from clock_wait import clock_now, wait_for_clock
from conftest import paper_scenario_path
from lockstep_check import assert_lockstep_equals_embedded
from spfp_bags.bag_read import read_trace

from spfp_core.runs.scenario import Uncertainty, load_scenario

pytestmark = pytest.mark.ros


def spfp(*args, timeout=240):
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def _scenario(tmp_path, **changes) -> Path:
    data = yaml.safe_load(paper_scenario_path().read_text())
    data.update(changes)
    path = tmp_path / "scenario.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize("discretization", ["hold", "midpoint", "extrapolate"])
def test_composed_lockstep_equals_the_embedded_run_including_a_scheduled_switch(tmp_path, discretization):
    """The paper's first 10 s with a switch to the circle at 7 s, the three nodes in one process, with the
    paper's law and with the sampled-data law (the nodes take the scenario's key). The same with three
    processes: test_bags.py's live recording."""
    sc_path = _scenario(
        tmp_path, duration=10.0, schedule=[{"time": 0.0, "constraint": "line"}, {"time": 7.0, "constraint": "circle"}],
        discretization=discretization,
    )  # fmt: skip
    res = spfp("launch", "--scenario", str(sc_path), "--nominal", "--record", str(tmp_path / "bag"), "--composed")
    assert res.returncode == 0, res.stderr
    assert "taken effect late" not in res.stderr, res.stderr[-3000:]
    assert_lockstep_equals_embedded(tmp_path / "bag", sc_path, (7000, "circle"), res.stderr[-3000:])


class Nodes:
    """The three nodes running in the background for a test."""

    def __init__(
        self,
        tmp_path: Path,
        duration: float,
        mode: str = "lockstep",
        record: bool = True,
        scenario: Path | None = None,
        composed: bool = False,
    ):
        self.bag = tmp_path / "bag"
        args = ["launch", "--nominal", "--duration", str(duration), "--mode", mode] + ["--composed"] * composed
        if scenario is not None:
            args += ["--scenario", str(scenario)]
        if record:
            args += ["--record", str(self.bag)]
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "spfp_bringup.cli", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )

    def stop(self, sig: int = signal.SIGINT) -> int:
        """Ctrl-C (or `sig`), as a user would: the launcher stops the nodes and the recorder closes the bag."""
        self.proc.send_signal(sig)
        return self.wait(60)

    def wait(self, timeout: float = 240) -> int:
        try:
            self.proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise
        return self.proc.returncode


def _left_over() -> str:
    """Our processes on this test's DDS domain still running (pgrep's output)."""
    pattern = "lib/spfp_(sim|unicycle|manipulator)/|spfp_bags.bag_record|spfp_bringup.composed"
    pids = subprocess.run(["pgrep", "-f", pattern], capture_output=True, text=True).stdout.split()
    ours = f"ROS_DOMAIN_ID={os.environ['ROS_DOMAIN_ID']}".encode()
    return "".join(f"{p}\n" for p in pids if ours in _environ(p))


def _environ(pid: str) -> list[bytes]:
    try:
        return Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
    except OSError:  # ended meanwhile
        return []


def test_ctrl_c_stops_a_composed_lockstep_launch_cleanly(tmp_path):
    """The one process of --composed is busy in callbacks nearly all the time in lockstep, so the launcher's
    SIGTERM usually lands in one: still exit 0, no traceback, nothing left running, the bag closed. Two
    stops at different moments of the run (the bag into a new nested folder), the second a SIGTERM to the
    launcher (a service manager's stop), handled as Ctrl-C is."""
    stops = ((0.5, 0.0, signal.SIGINT), (2.0, 0.37, signal.SIGTERM))
    for i, (t, after, sig) in enumerate(stops):
        nodes = Nodes(tmp_path / str(i), duration=120.0, composed=True)
        try:
            wait_for_clock(t)
            time.sleep(after)
            code = nodes.stop(sig)
            err = nodes.proc.stderr.read()
        finally:
            if nodes.proc.poll() is None:
                nodes.proc.kill()
        assert code == 0, err
        assert not any(w in err for w in ("Traceback", "RCLError", "FATAL", "context is invalid")), err
        assert _left_over() == "", f"processes left after Ctrl-C: {_left_over()}"
        assert (nodes.bag / "metadata.yaml").exists()
        tr = read_trace(nodes.bag)
        assert tr.odom_t[-1] >= t and np.all(np.diff(tr.odom_t) > 0), (t, tr.odom_t[-1])


def _get(node: str, names: list[str]) -> list:
    return _get_each([node], names)[0]


def _get_each(nodes: list[str], names: list[str]) -> list[list]:
    """The parameters `names` of each node, through one client process."""
    return _client(nodes, names)["before"]


_CLIENT = """
import json, sys
import rclpy
from rclpy.node import Node
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from spfp_bringup.param_tool import set_parameter
nodes, names, sets = json.loads(sys.argv[1])
rclpy.init()
n = Node("spfp_test_client")
def get_all():
    out = []
    for node in nodes:
        c = n.create_client(GetParameters, node + "/get_parameters")
        assert c.wait_for_service(timeout_sec=30), node
        f = c.call_async(GetParameters.Request(names=names))
        rclpy.spin_until_future_complete(n, f, timeout_sec=10)
        out.append([list(x) if not isinstance(x, (str, int, float, bool)) else x
                    for x in (parameter_value_to_python(v) for v in f.result().values)])
    return out
res = {"before": get_all()}
if sets:
    res["sets"] = [set_parameter(node, name, value, timeout=10) for node, name, value in sets]
    res["after"] = get_all()
print(json.dumps(res))
"""


def _client(nodes: list[str], names: list[str], sets: list[tuple[str, str, str]] = ()) -> dict:
    """One client process: the parameters `names` of each node ("before"); with `sets`, each (node, name,
    value) set through the CLI's set_parameter ("sets": its exit code and message) and the parameters again
    ("after"). It waits up to 30 s for each node's services."""
    args = json.dumps([nodes, names, list(sets)])
    res = subprocess.run([sys.executable, "-c", _CLIENT, args], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    return json.loads(res.stdout.strip().splitlines()[-1])


def test_rejected_parameters_change_nothing_on_either_node_and_an_arbitrary_switch_takes_both(tmp_path):
    # a long run, stopped by Ctrl-C some seconds after the switch: nothing depends on how fast it runs, so
    # the paper's schedule without its switch at 25 s (a fast host reaches it, and the launcher sends it 1 s
    # ahead: the last path states would announce it)
    text = paper_scenario_path().read_text()
    scheduled = "  - {time: 25.0, constraint: circle}\n"
    assert scheduled in text
    unscheduled = tmp_path / "no_switch.yaml"
    unscheduled.write_text(text.replace(scheduled, ""))
    assert load_scenario(unscheduled).schedule == ((0.0, "line"),)
    nodes = Nodes(tmp_path, duration=120.0, scenario=unscheduled)
    try:
        names = ["constraint", "constraints.circle.center", "constraints.circle.radius", "velocity_profile.mean"]
        bad = [
            ("/manipulator_controller", "constraint", "square", "unknown constraint"),
            ("/unicycle_controller", "constraints.circle.center", "[0.35, 0.4]", "L_a"),
            ("/manipulator_controller", "constraints.circle.radius", "0.0", "radius"),
            ("/unicycle_controller", "velocity_profile.mean", "fast", ""),
            ("/manipulator_controller", "velocity_profile.period", ".nan", "period"),
            ("/unicycle_controller", "no_such_parameter", "1.0", ""),
        ]
        # the first through the command line (its exit code and output), all of them through one client
        # process with the command's set_parameter, the parameters read before and after
        res = _client(["/manipulator_controller", "/unicycle_controller"], names, [b[:3] for b in bad])
        cli = spfp("param", "set", *bad[0][:3], timeout=30)
        assert cli.returncode == 2 and cli.stdout.startswith("Setting parameter failed"), (cli.stdout, cli.stderr)
        assert bad[0][3] in cli.stdout, cli.stdout
        for (_node, name, value, why), (code, message) in zip(bad, res["sets"], strict=True):
            assert code == 2 and message.startswith("Setting parameter failed"), (name, value, message)
            assert why in message, message
        assert res["after"] == res["before"]
        # an arbitrary moment (not a scheduled one) after the unicycle's approach to its path (within 1 mm
        # from about 3.5 s; the distances below are checked from the switch on): switch to the periodic (16)
        wait_for_clock(5.0, timeout=120)
        res = spfp("constraint", "set", "periodic", "--node", "/unicycle_controller", timeout=30)
        assert res.returncode == 0 and res.stdout.strip() == "Set parameter successful", res.stdout
        # the other node mirrors it (bounded wait), then at least 3 s of simulated time after the switch
        end = time.monotonic() + 30.0
        while _get("/manipulator_controller", ["constraint"]) != ["periodic"]:
            assert time.monotonic() < end, "the manipulator controller never took the switch"
            time.sleep(0.5)
        wait_for_clock(clock_now() + 3.5, timeout=120)  # 3.5 s of simulated time after the switch, at least
        assert nodes.stop() == 0
        err = nodes.proc.stderr.read()
        assert "Traceback" not in err, err  # a Ctrl-C in the middle of a callback is a normal stop too
        warnings = [line for line in err.splitlines() if "WARN" in line or "ERROR" in line]
        left = _left_over()
        assert left == "", f"processes left after Ctrl-C: {left}"
    finally:
        if nodes.proc.poll() is None:
            nodes.proc.kill()
    tr = read_trace(nodes.bag)
    names = np.array(tr.status_constraint)
    assert "periodic" in names and names[0] == "line"
    k = int(np.argmax(names == "periodic"))
    t_switch = tr.status_t[k]
    assert np.all(names[k:] == "periodic")
    assert t_switch > 1.0
    # the other node switched too (it mirrors the parameter) and the team converged onto G1 = 0
    assert _last_constraints(nodes.bag) == {"/unicycle/path_state": "periodic", "/manipulator/path_state": "periodic"}
    g_after = np.abs(tr.status_g[k : k + 200]).max()
    g_end = np.abs(tr.status_g[-100:]).max()
    assert tr.status_t[-1] - t_switch > 3.0, t_switch
    assert g_end < 0.1 * g_after and g_end < 3e-3, (t_switch, g_after, g_end)
    sc = load_scenario(paper_scenario_path()).with_options(uncertainty=Uncertainty())
    from spfp_core.runs.metrics import distances

    da, db = distances(tr, sc)
    after = tr.odom_t > t_switch
    assert np.max(da[after]) < 1e-3 and np.max(db[tr.joint_t > t_switch]) < 1e-3, (
        t_switch, np.max(da[after]), np.max(db[tr.joint_t > t_switch]), warnings
    )  # fmt: skip


def _last_constraints(bag: Path) -> dict[str, str]:
    """The constraint each controller's last recorded path state carries."""
    from rosbags.highlevel import AnyReader

    last = {}
    with AnyReader([bag]) as r:
        conns = [c for c in r.connections if c.topic.endswith("path_state")]
        for conn, _, raw in r.messages(connections=conns):
            last[conn.topic] = r.deserialize(raw, conn.msgtype).constraint
    return last


def test_nodes_take_a_standard_params_file(tmp_path):
    """The installed params YAML works with --params-file, as with `ros2 run`."""
    from ament_index_python.packages import get_package_prefix, get_package_share_directory

    params = Path(get_package_share_directory("spfp_bringup")) / "config" / "spfp.params.yaml"
    exe = Path(get_package_prefix("spfp_manipulator")) / "lib" / "spfp_manipulator" / "controller"
    data = yaml.safe_load(params.read_text())
    data["/manipulator_controller"]["ros__parameters"]["constraints.circle.radius"] = 0.08
    mine = tmp_path / "p.yaml"
    mine.write_text(yaml.safe_dump(data))
    proc = subprocess.Popen(
        [str(exe), "--ros-args", "--params-file", str(mine)], stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    try:
        assert _get("/manipulator_controller", ["constraints.circle.radius", "use_sim_time", "mode"]) == [
            0.08,
            True,
            "lockstep",
        ]
    finally:
        proc.terminate()
        proc.wait(timeout=20)
