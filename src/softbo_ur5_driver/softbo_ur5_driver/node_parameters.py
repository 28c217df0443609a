"""rclpy's parameter idiom for the driver: descriptors from parameters.SPECS, validate, apply.

Declaration runs in two steps because a double must also accept an integer (`d1_mm:=200`)
and a bad start value must be one line, not an rclpy traceback: each parameter is declared
with dynamic typing, its value checked with parameters.coerce (and normalised: 200 -> 200.0),
then its full descriptor (range, read_only) is set with Node.set_descriptor. Live changes go
through add_on_set_parameters_callback (validate, refuse with the reason) and
add_post_set_parameters_callback (apply: the next RunTrial uses them).
"""

from __future__ import annotations

from typing import Callable, Dict, List

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.parameter import Parameter

from .parameters import ParameterError, Spec, coerce


def descriptor(spec: Spec, full: bool) -> ParameterDescriptor:
    d = ParameterDescriptor(description=spec.description, dynamic_typing=True)
    if not full:
        return d
    d.read_only = spec.read_only
    if spec.kind == 'double' and (spec.lo is not None or spec.hi is not None):
        d.floating_point_range = [
            FloatingPointRange(
                from_value=float(spec.lo if spec.lo is not None else -1e308),
                to_value=float(spec.hi if spec.hi is not None else 1e308),
                step=0.0,
            )
        ]
    elif spec.kind == 'int' and (spec.lo is not None or spec.hi is not None):
        d.integer_range = [
            IntegerRange(
                from_value=int(spec.lo if spec.lo is not None else -(2**63)),
                to_value=int(spec.hi if spec.hi is not None else 2**63 - 1),
                step=1,
            )
        ]
    if spec.choices:
        d.additional_constraints = 'one of: ' + ', '.join(spec.choices)
    return d


def declare(node, specs: Dict[str, Spec]) -> Dict[str, object]:
    """Declare every spec; {name: coerced value}; ParameterError (one line) for a bad one."""
    values, errors = {}, []
    for name, spec in specs.items():
        node.declare_parameter(name, spec.default, descriptor(spec, full=False))
        try:
            values[name] = coerce(name, node.get_parameter(name).value, spec)
        except ParameterError as exc:
            errors.append(str(exc))
    if errors:
        raise ParameterError(
            errors[0]
            + (f' (and {len(errors) - 1} more bad parameter(s))' if len(errors) > 1 else '')
        )
    for name, spec in specs.items():
        if values[name] != node.get_parameter(name).value or spec.kind in ('double', 'double3'):
            node.set_parameters([Parameter(name, value=values[name])])
        node.set_descriptor(name, descriptor(spec, full=True))
    return values


def watch(
    node,
    specs: Dict[str, Spec],
    validate: Callable[[Dict[str, object]], None],
    apply: Callable[[Dict[str, object]], None],
) -> None:
    """Live changes: `validate(changes)` raises ParameterError to refuse; `apply(changes)` after."""

    def on_set(params: List[Parameter]) -> SetParametersResult:
        changes = {}
        try:
            for p in params:
                spec = specs.get(p.name)
                if spec is None:
                    continue
                changes[p.name] = coerce(p.name, p.value, spec)
            if changes:
                validate(changes)
        except (ParameterError, ValueError) as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def post_set(params: List[Parameter]) -> None:
        changes = {
            p.name: coerce(p.name, p.value, specs[p.name]) for p in params if p.name in specs
        }
        if changes:
            apply(changes)

    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
