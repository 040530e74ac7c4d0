"""`./spfp param get|list|dump|set`, `topic list|echo|hz`, `node list` against a running launch (the three
nodes composed in one process, realtime at 200 Hz): ros2cli's output formats, exit 2 with one line on an
unknown node, an unset parameter, an unknown field or topic, and a dump that is a valid parameters file
holding what `param get` reads; a running node found on every look-up, an unknown one refused within the
bound, an integer for a double parameter sent as a double."""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import time

import pytest
import yaml
from conftest import paper_scenario_path
from rcl_interfaces.msg import ParameterType

from spfp_bringup.param_tool import get_parameter, parameter_value, set_parameter, value_for
from spfp_bringup.ros_graph import FIND_TIMEOUT, NOT_FOUND_AFTER
from spfp_core.runs.scenario import load_scenario

pytestmark = pytest.mark.ros

LAUNCH = ["launch", "--composed", "--mode", "realtime", "--nominal", "--duration", "300"]
LAUNCH += ["--discretization", "midpoint"]  # passed on to the controllers as their read-only parameter


def spfp(*args: str, timeout: float = 60) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "spfp_bringup.cli", *args], capture_output=True, text=True, timeout=timeout
    )


def _clean(res: subprocess.CompletedProcess) -> None:
    assert "Traceback" not in res.stderr + res.stdout, res.stderr


@pytest.fixture(scope="module")
def team(tmp_path_factory):
    # the paper's scenario without its switch at 25 s: the line throughout, unless a test switches
    scenario = tmp_path_factory.mktemp("graph") / "line.yaml"
    scenario.write_text(paper_scenario_path().read_text().replace("  - {time: 25.0, constraint: circle}\n", ""))
    assert load_scenario(scenario).schedule == ((0.0, "line"),)
    proc = subprocess.Popen(
        [sys.executable, "-m", "spfp_bringup.cli", *LAUNCH, "--scenario", str(scenario)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
    )  # fmt: skip
    try:
        end = time.monotonic() + 60
        while "plant_sim" not in (nodes := spfp("node", "list").stdout):  # bounded: 60 s of discovery
            assert proc.poll() is None and time.monotonic() < end, nodes
        yield proc
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise


def test_node_list_names_the_three_nodes_and_hides_the_commands_own(team):
    res = spfp("node", "list")
    names = res.stdout.split()
    assert res.returncode == 0 and names == sorted(names), res.stdout
    assert {"/manipulator_controller", "/plant_sim", "/unicycle_controller"} <= set(names), names
    assert not [n for n in names if "/_" in n], names  # hidden: the command's own node and others'
    count = spfp("node", "list", "--count-nodes")
    assert count.returncode == 0 and int(count.stdout) == len(names), count.stdout


def test_topic_list_with_types_as_ros2_topic_list_t(team):
    res = spfp("topic", "list", "-t")
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    assert "/unicycle/path_state [spfp_msgs/msg/PathState]" in lines, lines
    assert "/parameter_events [rcl_interfaces/msg/ParameterEvent]" in lines, lines
    assert lines == sorted(lines)
    bare = spfp("topic", "list").stdout.splitlines()
    assert bare == [line.split(" [")[0] for line in lines]


def test_param_get_list_and_dump_agree(team):
    get = spfp("param", "get", "/unicycle_controller", "constraint")
    assert get.returncode == 0 and get.stdout.strip() == "String value is: line", get.stdout
    how = spfp("param", "get", "/manipulator_controller", "discretization")  # the launch's --discretization
    assert how.stdout.strip() == "String value is: midpoint", how.stdout
    center = spfp("param", "get", "unicycle_controller", "constraints.circle.center", "--hide-type")
    assert center.returncode == 0, center.stdout
    listed = spfp("param", "list", "/unicycle_controller", "--param-type")
    assert listed.returncode == 0, listed.stderr
    assert "  constraint (type: string)" in listed.stdout.splitlines(), listed.stdout
    assert "  constraints.circle.center (type: double array)" in listed.stdout.splitlines(), listed.stdout
    dump = spfp("param", "dump", "/unicycle_controller")
    assert dump.returncode == 0, dump.stderr
    params = yaml.safe_load(dump.stdout)["/unicycle_controller"]["ros__parameters"]
    assert params["constraint"] == "line"
    assert params["constraints"]["circle"]["center"] == yaml.safe_load(center.stdout)
    names = [line.split()[0] for line in listed.stdout.splitlines()]

    def leaves(tree: dict, prefix: str = "") -> list[str]:
        out = []
        for k, v in tree.items():
            out += leaves(v, f"{prefix}{k}.") if isinstance(v, dict) else [prefix + k]
        return out

    assert sorted(leaves(params)) == names
    every = spfp("param", "list")
    assert every.returncode == 0, every.stderr
    assert {"/unicycle_controller:", "/manipulator_controller:"} <= set(every.stdout.splitlines()), every.stdout


def test_a_set_through_param_set_is_read_back_and_bad_requests_exit_2_with_one_line(team):
    ok = spfp("param", "set", "/manipulator_controller", "velocity_profile.mean", "0.04")
    assert ok.returncode == 0 and ok.stdout.strip() == "Set parameter successful", ok.stdout
    get = spfp("param", "get", "/manipulator_controller", "velocity_profile.mean")
    assert get.stdout.strip() == "Double value is: 0.04", get.stdout
    latency = spfp("param", "set", "/manipulator_controller", "command_latency", "0.002")  # settable while running
    assert latency.returncode == 0 and latency.stdout.strip() == "Set parameter successful", latency.stdout
    for args, message in [
        (
            ("param", "set", "/manipulator_controller", "command_latency", "0.5"),
            "Setting parameter failed: command_latency: must be in [0, 0.05] s",
        ),  # 10 periods at 200 Hz; the accepted value stays
        (("param", "get", "/manipulator_controller", "no_such_parameter"), "Parameter not set."),
        (("param", "get", "/no_such_node", "constraint"), "Node not found"),
        (("param", "dump", "/no_such_node"), "Node not found"),
        (("param", "set", "/no_such_node", "constraint", "line"), "Node not found"),
        (("constraint", "set", "square"), "Setting parameter failed: "),
    ]:
        res = spfp(*args)
        _clean(res)
        assert res.returncode == 2 and res.stdout.strip().startswith(message), (args, res.stdout, res.stderr)
        assert len(res.stdout.strip().splitlines()) == 1, res.stdout
    kept = spfp("param", "get", "/manipulator_controller", "command_latency")
    assert kept.stdout.strip() == "Double value is: 0.002", kept.stdout


def test_a_running_node_is_found_on_every_look_up_and_an_unknown_one_refused_within_the_bound(team):
    # each call is a command's look-up from scratch: a node of its own, in a context of its own
    for _ in range(20):
        assert get_parameter("/manipulator_controller", "discretization") == (0, "String value is: midpoint")
    t0 = time.monotonic()
    assert get_parameter("/no_such_node", "constraint") == (2, "Node not found")
    took = time.monotonic() - t0
    # at least as long as ros2cli's own look-up, at most --timeout (a margin for this host's stalls)
    assert NOT_FOUND_AFTER <= took < FIND_TIMEOUT + 0.5, took


def test_only_numbers_are_converted_and_only_for_a_declared_double():
    t = ParameterType
    assert value_for("-1", t.PARAMETER_DOUBLE) == parameter_value("-1.0")
    assert value_for("[1, 0.5]", t.PARAMETER_DOUBLE_ARRAY) == parameter_value("[1.0, 0.5]")
    assert value_for("[1, 2]", t.PARAMETER_DOUBLE_ARRAY).double_array_value.tolist() == [1.0, 2.0]
    for text, declared in [
        ("-1", t.PARAMETER_INTEGER),
        ("[1, 2]", t.PARAMETER_INTEGER_ARRAY),
        ("[1, 2]", t.PARAMETER_DOUBLE),
        ("true", t.PARAMETER_DOUBLE),
        ("[true, false]", t.PARAMETER_DOUBLE_ARRAY),
        ("'3'", t.PARAMETER_DOUBLE),
        ("line", t.PARAMETER_DOUBLE),
        ("1" + "0" * 400, t.PARAMETER_DOUBLE),  # beyond any double: as typed
    ]:
        assert value_for(text, declared) == parameter_value(text), (text, declared)
    assert parameter_value("-1").type == t.PARAMETER_INTEGER  # ros2cli's parse, unchanged


def test_an_integer_for_a_double_parameter_is_sent_as_a_double(team):
    # the node's own reason, not a type error for the way the number was written; nothing changes
    assert set_parameter("/unicycle_controller", "constraints.circle.radius", "-1") == (
        2, "Setting parameter failed: constraints.circle.radius: must be > 0, got -1.0",
    )  # fmt: skip
    assert get_parameter("/unicycle_controller", "constraints.circle.radius") == (0, "Double value is: 0.1")
    res = spfp("param", "set", "/unicycle_controller", "velocity_profile.period", "12")
    assert res.returncode == 0 and res.stdout.strip() == "Set parameter successful", res.stdout
    assert get_parameter("/unicycle_controller", "velocity_profile.period") == (0, "Double value is: 12.0")
    # a list of integers and doubles for a double array; still the node's check that answers
    assert set_parameter("/unicycle_controller", "constraints.circle.center", "[1, 0.4]")[1].startswith(
        "Setting parameter failed: constraints.circle.center: circle eta1_a"
    )
    # booleans and strings are sent as typed
    assert set_parameter("/unicycle_controller", "velocity_profile.period", "true") == (
        2, "Setting parameter failed: Wrong parameter type, expected 'Type.DOUBLE' got 'Type.BOOL'",
    )  # fmt: skip
    assert set_parameter("/unicycle_controller", "velocity_profile.period", "10") == (0, "Set parameter successful")


def test_topic_echo_once_prints_one_message_as_yaml(team):
    res = spfp("topic", "echo", "/unicycle/path_state", "--once")
    assert res.returncode == 0, res.stderr
    assert res.stdout.rstrip().endswith("\n---") and res.stdout.count("---") == 1, res.stdout
    msg = yaml.safe_load(res.stdout.rstrip().removesuffix("---"))
    assert set(msg["header"]["stamp"]) == {"sec", "nanosec"}
    assert msg["header"]["stamp"]["sec"] * 1_000_000_000 + msg["header"]["stamp"]["nanosec"] > 0
    field = spfp("topic", "echo", "/unicycle/path_state", "spfp_msgs/msg/PathState", "--once", "--field", "header")
    assert field.returncode == 0 and set(yaml.safe_load(field.stdout.removesuffix("---\n"))) == {"stamp", "frame_id"}
    csv = spfp("topic", "echo", "/unicycle/path_state", "--once", "--csv")
    assert csv.returncode == 0 and len(csv.stdout.strip().splitlines()) == 1 and "," in csv.stdout, csv.stdout
    for args, message in [
        (("--field", "no_such_field"), "no field 'no_such_field'"),
        (("--timeout", "1", "--once"), "the type of /no/such/topic cannot be determined"),
    ]:
        topic = "/no/such/topic" if "--timeout" in args else "/unicycle/path_state"
        bad = spfp("topic", "echo", topic, *args)
        _clean(bad)
        assert bad.returncode == 2 and message in bad.stderr, (args, bad.stderr)


def test_topic_hz_reports_the_realtime_rate_and_ends_quietly_on_ctrl_c(team):
    proc = subprocess.Popen(
        [sys.executable, "-m", "spfp_bringup.cli", "topic", "hz", "/unicycle/path_state"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    lines: list[str] = []
    end = time.monotonic() + 30
    assert proc.stdout is not None
    while sum(line.startswith("average rate:") for line in lines) < 3 and time.monotonic() < end:
        lines.append(proc.stdout.readline())
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0 and "Traceback" not in err, err
    rates = [float(m.group(1)) for line in lines if (m := re.match(r"average rate: ([\d.]+)$", line.strip()))]
    assert len(rates) == 3, lines
    # the plant's 200 Hz states, as received here (a stall of this host delays some, not their number)
    assert 100.0 < rates[-1] < 300.0, rates
    stats = [line.rstrip("\n") for line in lines if line.startswith("\tmin")]
    assert stats and all(re.match(r"\tmin: [\d.]+s max: [\d.]+s std dev: [\d.]+s window: \d+$", s) for s in stats), (
        lines
    )


def test_the_launch_prints_who_asked_for_a_switch_then_ends_quietly_on_ctrl_c(team):
    res = spfp("constraint", "set", "periodic", "--node", "/unicycle_controller")
    assert res.returncode == 0 and res.stdout.strip() == "Set parameter successful", res.stdout
    end = time.monotonic() + 30
    while spfp("param", "get", "/manipulator_controller", "constraint", "--hide-type").stdout.strip() != "periodic":
        assert time.monotonic() < end, "the teammate never adopted the switch"
    team.send_signal(signal.SIGINT)
    out, _ = team.communicate(timeout=60)
    assert team.returncode == 0 and "Traceback" not in out, out[-3000:]
    asked = [line for line in out.splitlines() if "switch line -> periodic asked of /unicycle_controller" in line]
    assert len(asked) == 1 and re.search(r"at t = \d+\.\d{3} s \(a parameter set\)$", asked[0]), out[-3000:]
