"""Fuzzing (hypothesis) of every message handler of the three nodes (in-process, fed serialized messages
as DDS would deliver them) and of the controllers' parameter callbacks through the real parameter services
of a running controller process: no exception escapes, nothing non-finite is ever published, and a
rejected parameter leaves every parameter as it was."""

from __future__ import annotations

import math
import subprocess
import time
from functools import partial

import numpy as np
import pytest
import rclpy
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from nav_msgs.msg import Odometry
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, ListParameters, SetParameters
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from spfp_sim.plant_sim_node import PlantSimNode
from spfp_unicycle.controller_node import UnicycleControllerNode

from spfp_bringup.launch import executable
from spfp_core.runs.scenario import default_scenario_path, load_scenario
from spfp_manipulator.controller_node import ManipulatorControllerNode
from spfp_msgs.msg import PathState, UnicycleCommand

pytestmark = pytest.mark.ros

FUZZ = settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
LA, LB = (c.length for c in load_scenario(default_scenario_path()).curves())
NAMES = ["base_yaw", "shoulder_pitch", "elbow_pitch", "wrist_pitch"]

# floats as an attacker would send them: specials, huge, tiny, and plausible ones
wild = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0.0, -0.0, 1e308, -1e308, 5e-324, math.nan, math.inf]),
    st.floats(-2.0, 2.0),
)
stamps = st.tuples(st.integers(-(2**31), 2**31 - 1), st.integers(0, 2**32 - 1))


def _stamp(msg, st_):  # noqa: ANN001
    msg.header.stamp.sec, msg.header.stamp.nanosec = st_[0], min(st_[1], 999_999_999)


def _all_floats(msg) -> list[float]:  # noqa: ANN001
    out = []
    for name in msg.get_fields_and_field_types():
        v = getattr(msg, name)
        if isinstance(v, float):
            out.append(v)
        elif hasattr(v, "get_fields_and_field_types"):
            out += _all_floats(v)
        elif isinstance(v, (list, tuple, np.ndarray)) or type(v).__name__ == "array":
            out += [x for x in v if isinstance(x, float)]
    return out


@pytest.fixture(scope="module")
def nodes():
    rclpy.init()
    rt = [Parameter("mode", value="realtime")]
    uni, arm, plant = (
        UnicycleControllerNode(parameter_overrides=rt),
        ManipulatorControllerNode(parameter_overrides=rt),
        PlantSimNode(parameter_overrides=rt),
    )
    sent: list[tuple[type, bytes]] = []
    for pub in (uni.path_pub, uni.cmd_pub, arm.path_pub, arm.cmd_pub, arm.status_pub, *plant.state_pubs):
        pub.publish = lambda m, t=pub.msg_type: sent.append((t, m))
    plant.plant.start(0.0)
    yield uni, arm, plant, sent
    for n in (uni, arm, plant):
        n.destroy_node()
    rclpy.try_shutdown()


def dropped(uni, arm, plant) -> int:  # noqa: ANN001
    """Messages the three nodes dropped so far."""
    return uni.session.dropped + arm.session.dropped + plant.plant.dropped


def _check_published(sent: list) -> None:
    for msg_type, buf in sent:
        assert isinstance(buf, bytes)
        values = _all_floats(deserialize_message(buf, msg_type))
        assert all(math.isfinite(v) for v in values), (msg_type, values)
    sent.clear()


@FUZZ
@given(data=st.binary(max_size=900))
def test_random_bytes_to_every_handler(nodes, data):
    uni, arm, plant, sent = nodes
    for handler in (
        uni.on_state_message,
        partial(uni.on_peer_message, 1),
        arm.on_state_message,
        partial(arm.on_peer_message, 0),
        partial(plant.on_unicycle_command, 0),
        partial(plant.on_arm_command, 1),
    ):
        handler(data)
    _check_published(sent)


@FUZZ
@given(
    stamp=stamps,
    pose=st.lists(wild, min_size=4, max_size=4),
    peer=st.tuples(wild, wild, st.sampled_from([LA, LB, 0.0, -1.0, 1e308])),
    joints=st.lists(wild, min_size=8, max_size=8),
    cmd=st.lists(wild, min_size=6, max_size=6),
    names=st.sampled_from([NAMES, NAMES[:3], [*NAMES[1:], "x"], []]),
    config=st.tuples(
        st.sampled_from(["line", "circle", "periodic", "velocity", "foo"]),
        st.sampled_from(["line", "circle", "periodic", "velocity", "square"]),
        st.sampled_from([0, 1, 7, 2**32 - 2, 2**32 - 1]),
        st.integers(0, 1),
        st.integers(-(2**63), 2**63 - 1),
    ),
)
def test_structured_messages_with_wild_values(nodes, stamp, pose, peer, joints, cmd, names, config):
    uni, arm, plant, sent = nodes
    for n in (uni, arm):  # each example starts a new timeline (otherwise most stamps would be "old")
        n.session = n.make_session(n.session.s, n.session.active)
    odom = Odometry()
    _stamp(odom, stamp)
    p = odom.pose.pose
    p.position.x, p.position.y, p.orientation.z, odom.twist.twist.linear.x = pose
    p.orientation.w = 1.0
    js = JointState(name=names, position=joints[: len(names)], velocity=joints[4 : 4 + len(names)])
    _stamp(js, stamp)
    ps = PathState(eta1=peer[0], eta2=peer[1], path_length=peer[2], xi=[0.0, 0.0], constraint=config[0])
    ps.constraint_kind, ps.constraint_params, ps.profile = config[1], [1.0, 1.0], [0.05, 0.0, 10.0]
    ps.config_version, ps.config_origin, ps.config_effective_ns = config[2], config[3], config[4]
    _stamp(ps, stamp)
    uc = UnicycleCommand(u1=cmd[0], u2=cmd[1])
    _stamp(uc, stamp)
    jc = JointState(name=names, effort=cmd[2 : 2 + len(names)])
    _stamp(jc, stamp)
    before = dropped(uni, arm, plant)
    uni.on_peer_message(1, serialize_message(ps))
    arm.on_peer_message(0, serialize_message(ps))
    uni.on_state_message(serialize_message(odom))
    arm.on_state_message(serialize_message(js))
    plant.on_unicycle_command(0, serialize_message(uc))
    plant.on_arm_command(1, serialize_message(jc))
    plant.publish_states(plant.plant.tick(0.0))  # integrate what was accepted (saturated), publish the states
    _check_published(sent)
    bad = any(not math.isfinite(v) for v in (*pose, *cmd[:2]))
    if bad:
        assert dropped(uni, arm, plant) > before
    p = plant.plant
    assert all(math.isfinite(v) for v in (*p.x, *p.arm.q, *p.arm.v))


# --- the parameter services of a running controller ---------------------------------------------------

SHARED = ["constraint", "constraints.circle.center", "constraints.circle.radius", "constraints.line.c1",
          "constraints.velocity.weights", "switch_time",
          "velocity_profile.mean", "velocity_profile.amplitude", "velocity_profile.period", "switch_delay"]  # fmt: skip


def _value(kind: int, data) -> ParameterValue:  # noqa: ANN001
    v = ParameterValue(type=kind)
    if kind == ParameterType.PARAMETER_BOOL:
        v.bool_value = bool(data)
    elif kind == ParameterType.PARAMETER_INTEGER:
        v.integer_value = int(data) if isinstance(data, int) else 3
    elif kind == ParameterType.PARAMETER_DOUBLE:
        v.double_value = float(data) if isinstance(data, float) else 0.5
    elif kind == ParameterType.PARAMETER_STRING:
        v.string_value = data if isinstance(data, str) else "circle"
    elif kind == ParameterType.PARAMETER_DOUBLE_ARRAY:
        v.double_array_value = data if isinstance(data, list) else [0.2, 0.4]
    elif kind == ParameterType.PARAMETER_STRING_ARRAY:
        v.string_array_value = ["a", "b"]
    return v


param_values = st.one_of(
    wild,
    st.integers(-(2**63), 2**63 - 1),
    st.sampled_from(["line", "circle", "periodic", "velocity", "", "square", "__import__('os')"]),
    st.text(max_size=20),
    st.lists(wild, max_size=4),
    st.booleans(),
)
param_kinds = st.sampled_from([0, 1, 2, 3, 4, 8, 9, 99])


class Client:
    def __init__(self, node_name: str) -> None:
        self.node = rclpy.create_node("spfp_fuzz_client")
        self.set = self.node.create_client(SetParameters, f"{node_name}/set_parameters")
        self.get = self.node.create_client(GetParameters, f"{node_name}/get_parameters")
        self.list = self.node.create_client(ListParameters, f"{node_name}/list_parameters")
        for c in (self.set, self.get, self.list):
            assert c.wait_for_service(timeout_sec=30.0), f"no {c.srv_name}"

    def call(self, client, request):  # noqa: ANN001, ANN201
        # a new client's first response can be lost while its reader is still being matched (Fast DDS):
        # the calls here are idempotent, so a lost answer is asked for again (3 tries of 3 s)
        for _ in range(3):
            fut = client.call_async(request)
            rclpy.spin_until_future_complete(self.node, fut, timeout_sec=3.0)
            if fut.done():
                return fut.result()
            client.remove_pending_request(fut)
        raise AssertionError(f"{client.srv_name} did not answer")

    def snapshot(self) -> list:
        names = self.call(self.list, ListParameters.Request()).result.names
        values = self.call(self.get, GetParameters.Request(names=names)).values
        return sorted(zip(names, [(v.type, str(v)) for v in values], strict=True))


@pytest.fixture(scope="module")
def controller_process():
    proc = subprocess.Popen([executable("spfp_unicycle", "controller"), "--ros-args", "--log-level", "error"])
    yield proc
    proc.terminate()
    proc.wait(timeout=10)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@example(changes=[("", ParameterType.PARAMETER_DOUBLE, math.inf)])  # rclpy alone declares the empty name
@example(changes=[("", ParameterType.PARAMETER_DOUBLE, 1.0), ("peer_wait", ParameterType.PARAMETER_DOUBLE, 1.0)])
@given(
    changes=st.lists(
        st.tuples(st.one_of(st.sampled_from(SHARED), st.text(max_size=30)), param_kinds, param_values),
        min_size=1,
        max_size=3,
    )
)
def test_parameter_services_reject_cleanly(controller_process, fuzz_client, changes):
    before = fuzz_client.snapshot()
    req = SetParameters.Request(parameters=[ParameterMsg(name=n, value=_value(k, v)) for n, k, v in changes])
    results = fuzz_client.call(fuzz_client.set, req).results
    assert len(results) == len(changes)
    after = fuzz_client.snapshot()
    for (name, kind, v), res in zip(changes, results, strict=True):
        if kind == ParameterType.PARAMETER_DOUBLE and isinstance(v, float) and not math.isfinite(v):
            assert not res.successful, f"{name} = {v} accepted"
    accepted = {name for (name, _, _), res in zip(changes, results, strict=True) if res.successful}
    for (name, _, _), res in zip(changes, results, strict=True):
        if not res.successful:
            assert res.reason, f"a rejection of {name!r} without a reason"
            if name not in accepted:  # (a later change of the same name in the request may succeed)
                assert dict(after).get(name) == dict(before).get(name), f"rejected {name!r} changed"
    if not any(r.successful for r in results):
        assert after == before
    assert controller_process.poll() is None, "the controller died"


@pytest.fixture(scope="module")
def fuzz_client(controller_process):
    if not rclpy.ok():
        rclpy.init()
    c = Client("/unicycle_controller")
    yield c
    c.node.destroy_node()
    time.sleep(0.1)
