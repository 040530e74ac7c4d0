"""The standard parameter services (rcl_interfaces/srv/*Parameters*, what `ros2 param` calls), hardened:
rclpy's own ParameterService lets a malformed request raise inside the service callback (a ParameterValue
whose type is not a ParameterType: ValueError), which ends the node's executor. Here every such request is
answered with successful = false and a reason naming the parameter; nothing is changed. A name the node has
not declared is refused here too (rclpy's own check lets the empty name through and declares it)."""

from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterException, ParameterNotDeclaredException
from rclpy.parameter import Parameter
from rclpy.parameter_service import ParameterService


def _reason(p, err: Exception) -> str:  # noqa: ANN001
    return f"parameter {p.name!r}: {err}"


def _declared(node, p) -> None:  # noqa: ANN001
    if not node.has_parameter(p.name):
        raise ParameterNotDeclaredException([p.name])


class RobustParameterService(ParameterService):
    def _set_parameters_callback(self, request, response):  # noqa: ANN001, ANN202
        node = self._get_node()
        for p in request.parameters:
            try:
                _declared(node, p)
                result = node.set_parameters_atomically([Parameter.from_parameter_msg(p)])
            except (ParameterException, ValueError, TypeError, OverflowError) as err:
                result = SetParametersResult(successful=False, reason=_reason(p, err))
            response.results.append(result)
        return response

    def _set_parameters_atomically_callback(self, request, response):  # noqa: ANN001, ANN202
        node = self._get_node()
        params = []
        for p in request.parameters:
            try:
                _declared(node, p)
                params.append(Parameter.from_parameter_msg(p))
            except (ParameterException, ValueError, TypeError) as err:
                response.result = SetParametersResult(successful=False, reason=_reason(p, err))
                return response
        try:
            response.result = node.set_parameters_atomically(params)
        except (ParameterException, ValueError, TypeError, OverflowError) as err:
            response.result = SetParametersResult(successful=False, reason=str(err))
        return response


def start(node) -> None:  # noqa: ANN001
    """For a node created with start_parameter_services=False."""
    node._parameter_service = RobustParameterService(node)
