"""`./spfp param set NODE NAME VALUE` and `./spfp constraint set NAME`: the same parameter service and
the same output as `ros2 param set` (values parsed with yaml.safe_load), but exit code 2 on a rejection."""

from __future__ import annotations

import rclpy
import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node


def parameter_value(text: str) -> ParameterValue:
    """ros2cli's conversion of a command-line string to a ParameterValue."""
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        value = text
    pv = ParameterValue()
    if isinstance(value, bool):
        pv.type, pv.bool_value = ParameterType.PARAMETER_BOOL, value
    elif isinstance(value, int):
        pv.type, pv.integer_value = ParameterType.PARAMETER_INTEGER, value
    elif isinstance(value, float):
        pv.type, pv.double_value = ParameterType.PARAMETER_DOUBLE, value
    elif isinstance(value, list) and value and all(isinstance(v, bool) for v in value):
        pv.type, pv.bool_array_value = ParameterType.PARAMETER_BOOL_ARRAY, value
    elif isinstance(value, list) and value and all(isinstance(v, int) and not isinstance(v, bool) for v in value):
        pv.type, pv.integer_array_value = ParameterType.PARAMETER_INTEGER_ARRAY, value
    elif isinstance(value, list) and value and all(isinstance(v, float) for v in value):
        pv.type, pv.double_array_value = ParameterType.PARAMETER_DOUBLE_ARRAY, value
    elif isinstance(value, list) and value and all(isinstance(v, str) for v in value):
        pv.type, pv.string_array_value = ParameterType.PARAMETER_STRING_ARRAY, value
    else:
        pv.type, pv.string_value = ParameterType.PARAMETER_STRING, text if value is None else str(value)
    return pv


def set_parameter(node_name: str, name: str, text: str, timeout: float = 5.0) -> tuple[int, str]:
    """(exit code, message): 0 "Set parameter successful", 2 "Setting parameter failed: ..." or
    "Node not found"."""
    node_name = node_name if node_name.startswith("/") else "/" + node_name
    owns = not rclpy.ok()
    if owns:
        rclpy.init()
    node = Node("spfp_param_client")
    try:
        client = node.create_client(SetParameters, f"{node_name}/set_parameters")
        if not client.wait_for_service(timeout_sec=timeout):
            return 2, "Node not found"
        req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=parameter_value(text))])
        fut = client.call_async(req)
        rclpy.spin_until_future_complete(node, fut, timeout_sec=timeout)
        if not fut.done() or fut.result() is None:
            return 2, "Setting parameter failed: no answer from the node"
        res = fut.result().results[0]
        if res.successful:
            return 0, "Set parameter successful"
        return 2, f"Setting parameter failed: {res.reason}"
    finally:
        node.destroy_node()
        if owns:
            rclpy.try_shutdown()
