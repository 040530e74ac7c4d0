"""`./spfp param get|list|dump|set` and `./spfp constraint set`: the nodes' parameter services, with
`ros2 param`'s arguments and output (values parsed with yaml.safe_load), but exit code 2 on a rejection,
an unknown node or an unset parameter, and an integer set to a double parameter sent as a double. Each
returns (exit code, the text to print)."""

from __future__ import annotations

import time

import yaml
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.client import Client
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from .ros_graph import FIND_TIMEOUT, absolute_name, cli_node, find_node, nodes_with_service, settled_node_names

NOT_FOUND = "Node not found"
_TYPE_NAMES = {  # ros2param's get_parameter_type_string
    ParameterType.PARAMETER_NOT_SET: "not set",
    ParameterType.PARAMETER_BOOL: "boolean",
    ParameterType.PARAMETER_INTEGER: "integer",
    ParameterType.PARAMETER_DOUBLE: "double",
    ParameterType.PARAMETER_STRING: "string",
    ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
    ParameterType.PARAMETER_BOOL_ARRAY: "boolean array",
    ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
    ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
    ParameterType.PARAMETER_STRING_ARRAY: "string array",
}
_LABELS = {  # `ros2 param get`'s label and the field of each type
    ParameterType.PARAMETER_BOOL: ("Boolean value is:", "bool_value"),
    ParameterType.PARAMETER_INTEGER: ("Integer value is:", "integer_value"),
    ParameterType.PARAMETER_DOUBLE: ("Double value is:", "double_value"),
    ParameterType.PARAMETER_STRING: ("String value is:", "string_value"),
    ParameterType.PARAMETER_BYTE_ARRAY: ("Byte values are:", "byte_array_value"),
    ParameterType.PARAMETER_BOOL_ARRAY: ("Boolean values are:", "bool_array_value"),
    ParameterType.PARAMETER_INTEGER_ARRAY: ("Integer values are:", "integer_array_value"),
    ParameterType.PARAMETER_DOUBLE_ARRAY: ("Double values are:", "double_array_value"),
    ParameterType.PARAMETER_STRING_ARRAY: ("String values are:", "string_array_value"),
}


def _parsed(text: str):  # noqa: ANN202
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError:
        return text


def parameter_value(text: str) -> ParameterValue:
    """ros2cli's conversion of a command-line string to a ParameterValue."""
    value = _parsed(text)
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


def _number(v) -> bool:  # noqa: ANN001
    return isinstance(v, int | float) and not isinstance(v, bool)


def _numbers(value) -> bool:  # noqa: ANN001
    return isinstance(value, list) and bool(value) and all(_number(v) for v in value)


def may_be_double(text: str) -> bool:
    """Whether `text` is an integer, or a list of numbers not all doubles: what value_for may convert."""
    value = _parsed(text)
    if isinstance(value, list):
        return _numbers(value) and not all(isinstance(v, float) for v in value)
    return _number(value) and not isinstance(value, float)


def value_for(text: str, declared: int) -> ParameterValue:
    """parameter_value(text), except that for a parameter declared DOUBLE an integer is sent as a double,
    and for one declared DOUBLE_ARRAY a list of integers and doubles as a double array: the value the user
    meant, so that the node's own check answers. Booleans and strings are never converted."""
    value = _parsed(text)
    try:
        if declared == ParameterType.PARAMETER_DOUBLE and _number(value):
            return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(value))
        if declared == ParameterType.PARAMETER_DOUBLE_ARRAY and _numbers(value):
            return ParameterValue(
                type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[float(v) for v in value]
            )
    except OverflowError:  # an integer beyond any double: sent as typed, for the node to refuse
        pass
    return parameter_value(text)


def python_value(pv: ParameterValue):  # noqa: ANN201
    """The value as `ros2 param dump` writes it (arrays as lists); None when not set."""
    if pv.type not in _LABELS:
        return None
    value = getattr(pv, _LABELS[pv.type][1])
    return value if isinstance(value, bool | int | float | str) else list(value)


def _ready(client: Client, timeout: float) -> bool:
    """Whether the client's service is ready within `timeout` (polled every 10 ms; rclpy's wait_for_service
    sleeps 0.25 s at a time)."""
    end = time.monotonic() + timeout
    while not client.service_is_ready():
        if time.monotonic() >= end:
            return False
        time.sleep(0.01)
    return True


def _ask(node: Node, client: Client, request, timeout: float):  # noqa: ANN001, ANN202
    """The response of the client's service, or None when it is not ready or does not answer within
    `timeout`."""
    if not _ready(client, timeout):
        return None
    executor = SingleThreadedExecutor(context=node.context)
    executor.add_node(node)
    try:
        fut = client.call_async(request)
        executor.spin_until_future_complete(fut, timeout_sec=timeout)
    finally:
        executor.shutdown(timeout_sec=0)
    return fut.result() if fut.done() else None


def _call(node: Node, srv, service: str, request, timeout: float):  # noqa: ANN001, ANN202
    """The response of `service`, or None when it does not answer within `timeout`."""
    return _ask(node, node.create_client(srv, service), request, timeout)


def _reach(node: Node, target: str, srv, suffix: str, timeout: float) -> Client | None:  # noqa: ANN001
    """A client of the node's service `<target>/<suffix>` once the node is found (its name seen, or that
    service ready: find_node), or None: the node is not there."""
    client = node.create_client(srv, f"{target}/{suffix}")
    return client if find_node(node, target, timeout, client.service_is_ready) else None


def _names(node: Node, client: Client, timeout: float, prefixes: list[str] = ()) -> list[str] | None:  # noqa: B006
    res = _ask(node, client, ListParameters.Request(prefixes=list(prefixes)), timeout)
    return None if res is None else sorted(res.result.names)


def _values(node: Node, client: Client, names: list[str], timeout: float) -> list[ParameterValue] | None:
    res = _ask(node, client, GetParameters.Request(names=names), timeout)
    return None if res is None else list(res.values)


def _no_answer(target: str) -> tuple[int, str]:
    return 2, f"{target}: the node's parameter services did not answer"


def get_parameter(node_name: str, name: str, hide_type: bool = False, timeout: float = FIND_TIMEOUT) -> tuple[int, str]:
    target = absolute_name(node_name)
    with cli_node() as node:
        if (client := _reach(node, target, GetParameters, "get_parameters", timeout)) is None:
            return 2, NOT_FOUND
        values = _values(node, client, [name], timeout)
    if values is None:
        return _no_answer(target)
    if not values or values[0].type not in _LABELS:
        return 2, "Parameter not set."
    label, _ = _LABELS[values[0].type]
    value = python_value(values[0])
    return 0, str(value) if hide_type else f"{label} {value}"


def list_parameters(
    node_name: str | None,
    param_type: bool = False,
    prefixes: list[str] = (),
    timeout: float = FIND_TIMEOUT,  # noqa: B006
) -> tuple[int, str]:
    """`ros2 param list [NODE]`: every node's names (each node's under its name) or one node's."""
    lines: list[str] = []
    with cli_node() as node:
        if node_name is not None:
            targets = [absolute_name(node_name)]
            if (client := _reach(node, targets[0], ListParameters, "list_parameters", timeout)) is None:
                return 2, NOT_FOUND
            clients = {targets[0]: client}
        else:
            targets = nodes_with_service(node, settled_node_names(node), "list_parameters")  # as ros2cli
            clients = {t: node.create_client(ListParameters, f"{t}/list_parameters") for t in targets}
        for target in targets:
            names = _names(node, clients[target], timeout if node_name else 1.0, prefixes)
            if names is None:
                if node_name is not None:
                    return _no_answer(target)
                continue  # a node without parameter services (or gone meanwhile), as ros2cli skips it
            if node_name is None:
                lines.append(f"{target}:")
            types = {}
            if param_type and names:
                res = _call(node, DescribeParameters, f"{target}/describe_parameters",
                            DescribeParameters.Request(names=names), timeout)  # fmt: skip
                types = {d.name: _TYPE_NAMES.get(d.type, "unknown") for d in res.descriptors} if res else {}
            lines += [f"  {n} (type: {types.get(n, 'unknown')})" if param_type else f"  {n}" for n in names]
    return 0, "\n".join(lines)


def _nest(tree: dict, dotted: str, value) -> None:  # noqa: ANN001
    head, _, rest = dotted.partition(".")
    if rest:
        _nest(tree.setdefault(head, {}), rest, value)
    else:
        tree[head] = value


def dump_parameters(node_name: str, timeout: float = FIND_TIMEOUT) -> tuple[int, str]:
    """`ros2 param dump NODE`: the node's parameters as a parameters file (`--params-file`), dotted names
    nested."""
    target = absolute_name(node_name)
    with cli_node() as node:
        if (client := _reach(node, target, ListParameters, "list_parameters", timeout)) is None:
            return 2, NOT_FOUND
        names = _names(node, client, timeout)
        getter = node.create_client(GetParameters, f"{target}/get_parameters")
        values = None if names is None else _values(node, getter, names, timeout)
    if values is None:
        return _no_answer(target)
    params: dict = {}
    for name, pv in zip(names, values, strict=True):
        _nest(params, name, python_value(pv))
    return 0, yaml.dump({target: {"ros__parameters": params}}, default_flow_style=False)


def set_parameter(node_name: str, name: str, text: str, timeout: float = FIND_TIMEOUT) -> tuple[int, str]:
    """(exit code, message): 0 "Set parameter successful", 2 "Setting parameter failed: ..." or
    "Node not found". An integer (a list of numbers) for a parameter the node declares a double (a double
    array) is sent as one (value_for): the node's type is asked first, only for such a value."""
    target = absolute_name(node_name)
    with cli_node() as node:
        if (client := _reach(node, target, SetParameters, "set_parameters", timeout)) is None:
            return 2, NOT_FOUND
        value = parameter_value(text)
        if may_be_double(text):
            req = DescribeParameters.Request(names=[name])
            described = _call(node, DescribeParameters, f"{target}/describe_parameters", req, timeout)
            if described is not None and len(described.descriptors) == 1:
                value = value_for(text, described.descriptors[0].type)
        req = SetParameters.Request(parameters=[ParameterMsg(name=name, value=value)])
        res = _ask(node, client, req, timeout)
    if res is None:
        return 2, "Setting parameter failed: no answer from the node"
    result = res.results[0]
    if result.successful:
        return 0, "Set parameter successful"
    return 2, f"Setting parameter failed: {result.reason}"
