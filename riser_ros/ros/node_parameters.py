"""The node's parameters: declared from the core's Config, validated on set, applied after.

:class:`ParameterBridge` declares every Config key with the descriptors of
:mod:`riser_ros.ros.parameters`, builds the Config from the values (so the core validates them), and
keeps it in step with runtime changes: the on-set callback refuses a change the core would
refuse (the reason is the core's error text, naming the key), the post-set callback hands the
new Config to the node, which applies it to the running simulator.
"""

from __future__ import annotations

from typing import Any

from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from ..model.config import Config, unknown_key
from ..model.loads import configured_current
from .callback_faults import CallbackFaults, describe
from .parameters import (CURRENT_KEYS, MarkerConfig, config_from_values, declarations,
                         marker_from_values, plain_value)

USE_SIM_TIME = "use_sim_time"
#: Parameters rclpy declares or reads itself (not riser_ros keys, but never typos).
ROS_PARAMETERS = frozenset({USE_SIM_TIME, "start_type_description_service"})
ROS_PREFIXES = ("qos_overrides.",)


class ParameterBridge:
    """Parameters of ``node`` <-> the core's :class:`Config`. The node provides
    ``simulator`` and ``on_config_changed(old, new, changed)``."""

    def __init__(self, node: Node) -> None:
        self._node = node
        self._values: dict[str, Any] = {}
        self._cfg: Config | None = None
        self._marker: MarkerConfig | None = None

    # -- declaration ----------------------------------------------------------------------------
    def declare(self) -> Config:
        """Declare every parameter (overrides from --params-file / -p apply) and return the
        validated Config; the core's ConfigError if a value is out of range or an override
        names no parameter (a typo would otherwise leave the default silently)."""
        node = self._node
        self._refuse_unknown_overrides()
        for d in declarations():
            if d.descriptor.dynamic_typing:
                p = node.declare_parameter(d.name, None, d.descriptor)
                if p.type_ == Parameter.Type.NOT_SET:
                    # ROS has no typed empty list in a params file: start from the default
                    # (a read-only parameter cannot be set after its declaration: it keeps
                    # the default and stays unset in ROS)
                    if d.descriptor.read_only:
                        self._values[d.name] = [float(v) for v in d.default]
                        continue
                    node.set_parameters([Parameter(d.name, Parameter.Type.DOUBLE_ARRAY,
                                                   [float(v) for v in d.default])])
                    p = node.get_parameter(d.name)
            else:
                p = node.declare_parameter(d.name, d.default, d.descriptor)
            self._values[d.name] = plain_value(p.type_.value, p.value)
        self._cfg = config_from_values(self._values)
        self._marker = marker_from_values(self._values)
        return self._cfg

    def _refuse_unknown_overrides(self) -> None:
        """ConfigError naming the first override (params file, -p) that is neither a riser_ros
        key nor one of the parameters rclpy itself declares, with the nearest known key."""
        node = self._node
        with node.handle:
            overrides = node.handle.get_parameters(Parameter)
        declared = [d.name for d in declarations()]
        known = set(declared) | ROS_PARAMETERS
        for name in sorted(overrides):
            if name not in known and not name.startswith(ROS_PREFIXES):
                raise unknown_key(name, declared)

    def watch(self, faults: CallbackFaults | None = None) -> None:
        """Register the validate (on-set) and apply (post-set) callbacks; with ``faults``
        an exception in either is counted there (a set it interrupts is refused)."""
        validate, apply = self._validate, self._apply
        if faults is not None:
            validate = faults.guard("parameter", validate, "on-set", refuse=lambda exc, _: (
                SetParametersResult(successful=False, reason=describe(exc))))
            apply = faults.guard("parameter", apply, "post-set")
        self._node.add_on_set_parameters_callback(validate)
        self._node.add_post_set_parameters_callback(apply)

    @property
    def frame_id(self) -> str:
        """Frame of the marker [-]."""
        assert self._marker is not None
        return self._marker.frame_id

    @property
    def displacement_scale(self) -> float:
        """Exaggeration of the displacements in the marker [-]."""
        assert self._marker is not None
        return float(self._marker.displacement_scale)

    # -- callbacks ------------------------------------------------------------------------------
    def _check_inputs(self, cfg: Config, changed: set[str]) -> None:
        """Refuse what the running simulator would refuse: a bad current field, a top tension
        leaving T_e <= 0, a flow at or beyond divergence (with the present live inputs), by the
        simulator's own checks."""
        sim = self._node.simulator
        field = configured_current(cfg, sim.riser.z) if CURRENT_KEYS & changed else None
        top = sim.top_tension
        if "riser.top_tension" in changed:
            top = sim.check_top_tension(cfg.riser.top_tension)
        if {"riser.tension_amplitude", "riser.tension_period"} & changed:
            sim.check_tension_variation(cfg.riser.tension_amplitude, top)
        if "flow.rate" in changed:
            sim.check_flow_rate(cfg.flow.rate, cfg.flow.ramp_time, top_tension=top)
        drag = "hydro.drag_coefficient" in changed
        if field is not None or drag:   # the static state under the new current and C_D
            sim.check_static(current=field, top_tension=top,
                             flow_rate=cfg.flow.rate if "flow.rate" in changed else None,
                             drag_coefficient=cfg.hydro.drag_coefficient if drag else None,
                             what=", ".join(sorted((CURRENT_KEYS | {"hydro.drag_coefficient"})
                                                   & changed)))

    def _merged(self, params: list[Parameter]) -> tuple[dict[str, Any], set[str]]:
        values = dict(self._values)
        changed = set()
        for p in params:
            if p.name in values:
                try:
                    values[p.name] = plain_value(p.type_.value, p.value)
                except ValueError as exc:
                    raise ValueError(f"{p.name}: {exc}") from None
                changed.add(p.name)
            elif p.name == USE_SIM_TIME:
                changed.add(USE_SIM_TIME)
        return values, changed

    def _validate(self, params: list[Parameter]) -> SetParametersResult:
        assert self._cfg is not None
        if not self._cfg.control.parameters_writable:
            return SetParametersResult(successful=False, reason=(
                "control.parameters_writable is false: no parameter may be set at run time "
                "(restart the node with other values)"))
        try:
            values, changed = self._merged(params)
            if not changed - {USE_SIM_TIME}:
                return SetParametersResult(successful=True)
            cfg = config_from_values(values)
            marker_from_values(values)
            self._check_inputs(cfg, changed)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def _apply(self, params: list[Parameter]) -> None:
        values, changed = self._merged(params)
        if not changed:
            return
        old = self._cfg
        self._values = values
        self._cfg = config_from_values(values)
        self._marker = marker_from_values(values)
        try:
            self._node.on_config_changed(old, self._cfg, changed)
        except ValueError as exc:  # validated before: only a race with a topic input
            self._node.get_logger().error(f"could not apply {sorted(changed)}: {exc}")
