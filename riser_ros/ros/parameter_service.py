"""The node's parameter services: rclpy's, with every request answered and none fatal.

rclpy's :class:`~rclpy.parameter_service.ParameterService` turns each requested
``rcl_interfaces/msg/Parameter`` into a :class:`~rclpy.parameter.Parameter`; a value whose
``type`` is no ParameterType (``ParameterValue(type=42)``) raises ValueError there, outside any
callback of the node, and the exception ends the spin. Here each parameter of a set request is
converted and set on its own: a malformed one gets a result with ``successful`` false and the
reason, the others of a ``set_parameters`` request are still set (a
``set_parameters_atomically`` request is refused whole), and the fault is counted under
``parameter`` (:mod:`.callback_faults`). The read services (get, describe, list, types) are
guarded the same way (an empty answer on a fault).
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.exceptions import ParameterNotDeclaredException
from rclpy.parameter import Parameter
from rclpy.parameter_service import ParameterService

from .callback_faults import CallbackFaults, describe

__all__ = ["GuardedParameterService"]


def _refused(reason: str) -> SetParametersResult:
    return SetParametersResult(successful=False, reason=reason)


class GuardedParameterService(ParameterService):
    """rclpy's parameter services on ``node`` (create the node with
    ``start_parameter_services=False``), faults counted in ``faults``."""

    def __init__(self, node: Any, faults: CallbackFaults) -> None:
        self._faults = faults
        for name in ("_describe_parameters_callback", "_get_parameters_callback",
                     "_get_parameter_types_callback", "_list_parameters_callback"):
            base = getattr(self, name)
            setattr(self, name, faults.guard("parameter", base, name.strip("_")[:-9],
                                             refuse=lambda exc, request, response: response))
        super().__init__(node)

    def _parameters_of(self, messages) -> list[Parameter]:
        """The rclpy Parameters of request messages; ValueError naming the first bad one."""
        out = []
        for p in messages:
            try:
                out.append(Parameter.from_parameter_msg(p))
            except (ValueError, TypeError) as exc:
                raise ValueError(f"{p.name}: invalid parameter value of type "
                                 f"{p.value.type} ({exc})") from None
        return out

    def _set(self, messages) -> SetParametersResult:
        """Set ``messages`` atomically; a refusal (with the reason) instead of any exception."""
        node = self._get_node()
        try:
            params = self._parameters_of(messages)
        except ValueError as exc:      # a value rclpy cannot even represent (type 42)
            self._faults.record("parameter", exc, "set_parameters")
            return _refused(str(exc))
        try:
            return node.set_parameters_atomically(params)
        except ParameterNotDeclaredException as exc:
            return _refused(str(exc))
        except Exception as exc:  # noqa: BLE001 - a request must never end the node
            self._faults.record("parameter", exc, "set_parameters")
            return _refused(describe(exc))

    def _set_parameters_callback(self, request, response):
        for p in request.parameters:
            response.results.append(self._set([p]))
        return response

    def _set_parameters_atomically_callback(self, request, response):
        response.result = self._set(request.parameters)
        return response
