"""rclpy's parameter idiom for the specs of params.py: descriptors with ranges and descriptions,
read-only where a live change is unsafe, validation in the on-set callback, application in the
post-set callback (so `ros2 param set` either changes what the node does or is refused)."""

from typing import Any, Callable, Dict, Optional

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)

from .params import READ_ONLY, SPECS, Spec, validate


def descriptor(spec: Spec, with_range: bool = True) -> ParameterDescriptor:
    allowed = spec.allowed()
    text = spec.description + f' [{allowed + "; " if allowed else ""}{spec.when}]'
    d = ParameterDescriptor(
        description=text,
        read_only=spec.when == READ_ONLY,
        # seconds and E_th accept integers too; device an index or a path
        dynamic_typing=spec.kind is float or spec.name == 'device',
    )
    if with_range and spec.lo is not None:
        if spec.kind is float:
            d.floating_point_range = [
                FloatingPointRange(from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)
            ]
        else:
            d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi), step=1)]
    return d


class NodeParameters:
    """Declares every camera parameter on `node` and keeps `values` (coerced) up to date.

    guard(changes) -> reason or None: a veto on a set that is valid but not allowed now;
    apply(changes): called after a successful set with the coerced changes.
    """

    def __init__(
        self,
        node,
        guard: Optional[Callable[[Dict[str, Any]], Optional[str]]] = None,
        apply: Optional[Callable[[Dict[str, Any]], None]] = None,
    ):
        self._node = node
        self.guard = guard
        self.apply = apply
        self.values = self._declare()
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def _declare(self) -> Dict[str, Any]:
        # First without ranges and not read-only, so that every bad value is reported in one line
        # by validate() rather than as rclpy's exception for the first one; then for real.
        node = self._node
        raw = {}
        for spec in SPECS:
            loose = descriptor(spec, with_range=False)
            loose.read_only, loose.dynamic_typing = False, True  # any type: validate() names it
            node.declare_parameter(spec.name, spec.default, loose)
            raw[spec.name] = node.get_parameter(spec.name).value
        values, errors = validate(raw)
        if errors:
            raise ValueError('invalid camera parameters: ' + '; '.join(errors))
        for spec in SPECS:
            node.undeclare_parameter(spec.name)
            node.declare_parameter(spec.name, spec.default, descriptor(spec))
        return values

    def _on_set(self, params) -> SetParametersResult:
        changes, errors = validate({p.name: p.value for p in params}, self.values)
        if not errors and self.guard is not None:
            veto = self.guard(changes)
            if veto:
                errors.append(veto)
        return SetParametersResult(successful=not errors, reason='; '.join(errors))

    def _post_set(self, params):
        changes, _ = validate({p.name: p.value for p in params}, self.values)
        self.values.update(changes)
        if self.apply is not None and changes:
            self.apply(changes)
