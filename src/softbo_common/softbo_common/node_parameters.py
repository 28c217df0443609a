"""rclpy's parameter idiom for a Spec table (parameters.py): descriptors, declaration, checks.

Declaration runs in two steps so that a bad start value (`-p d1_mm:=abc`) is one line naming
every bad parameter instead of rclpy's exception for the first one: each parameter is declared
with dynamic typing and no range, all values are checked with parameters.check_values, and only
then does each get its value in its own type (200 -> 200.0) and its full descriptor (range,
read_only, what is allowed). A parameter rcl already declared from the overrides
(`automatically_declare_parameters_from_overrides`) is declared again the same way.

After that, every `ros2 param set` goes through three callbacks: pre-set turns an integer given
for a floating-point parameter into a float, on-set checks the values (and the relations and a
node's own veto) and refuses with the reason, post-set stores them and calls the node's apply.
"""

from __future__ import annotations

from typing import Any, Callable, Dict, List, Mapping, Optional

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.parameter import Parameter

from .parameters import ParameterError, Relations, Spec, check_values

BIG_FLOAT = 1e308  # the open end of a range: rcl's ranges need both ends
INT64 = 2**63 - 1
# kind -> (descriptor field, range type, cast, open end, step)
_RANGES = {
    'double': ('floating_point_range', FloatingPointRange, float, BIG_FLOAT, 0.0),
    'int': ('integer_range', IntegerRange, int, INT64, 1),
}

#: guard(changes) -> why not, or '' / None: a veto on values that are valid but not allowed now.
Guard = Callable[[Dict[str, Any]], Optional[str]]


def descriptor(spec: Spec, full: bool = True) -> ParameterDescriptor:
    d = ParameterDescriptor(description=spec.description, dynamic_typing=True)
    if not full:
        return d
    kind = spec.kind
    d.read_only = spec.read_only
    d.dynamic_typing = kind in ('double', 'double_array') or spec.index_ok
    d.additional_constraints = spec.allowed() + ('' if spec.read_only else f' ({spec.when})')
    if kind in _RANGES and (spec.lo is not None or spec.hi is not None):
        field, range_type, cast, end, step = _RANGES[kind]
        lo = spec.lo if spec.lo is not None else -end
        hi = spec.hi if spec.hi is not None else end
        setattr(d, field, [range_type(from_value=cast(lo), to_value=cast(hi), step=step)])
    return d


class NodeParameters:
    """Declares `specs` on `node` and keeps `values` (checked, in their types) current.

    relations(values) -> problems: rules between parameters, on the merged values;
    guard(changes): a veto (returns the reason) on a live change that is valid but not now;
    apply(changes): called after a successful set with the changed values.
    A node may hold several (the driver: its own table and its backend's); each looks only at
    its own names.
    """

    def __init__(
        self,
        node,
        specs: Mapping[str, Spec],
        relations: Optional[Relations] = None,
        guard: Optional[Guard] = None,
        apply: Optional[Callable[[Dict[str, Any]], None]] = None,
    ):
        self._node = node
        self.specs = dict(specs)
        self.relations = relations
        self.guard = guard
        self.apply = apply
        self.values = self._declare()
        node.add_pre_set_parameters_callback(self._pre_set)
        node.add_on_set_parameters_callback(self._on_set)
        node.add_post_set_parameters_callback(self._post_set)

    def __getitem__(self, name: str):
        return self.values[name]

    def _declare(self) -> Dict[str, Any]:
        node, raw = self._node, {}
        for name, spec in self.specs.items():
            if node.has_parameter(name):
                node.undeclare_parameter(name)
            node.declare_parameter(name, spec.default, descriptor(spec, full=False))
            raw[name] = node.get_parameter(name).value
        values, errors = check_values(self.specs, raw, self.relations)
        if errors:
            raise ParameterError('; '.join(errors))
        for name, spec in self.specs.items():
            value = values[name]
            if spec.kind in ('double', 'double_array') or value != raw[name]:
                node.set_parameters([Parameter(name, value=value)])
            full = descriptor(spec)
            if not full.dynamic_typing:  # the type is fixed to the value's, now in its own type
                full.type = node.get_parameter(name).type_.value
            node.set_descriptor(name, full)
        return values

    def _pre_set(self, params: List[Parameter]) -> List[Parameter]:
        # `ros2 param set /driver d1_mm 200` sends an integer: store it as the double it is.
        out = []
        for p in params:
            spec = self.specs.get(p.name)
            if spec is not None and spec.kind == 'double' and p.type_ == Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            elif (
                spec is not None
                and spec.kind == 'double_array'
                and p.type_ == Parameter.Type.INTEGER_ARRAY
            ):
                p = Parameter(p.name, Parameter.Type.DOUBLE_ARRAY, [float(x) for x in p.value])
            out.append(p)
        return out

    def _on_set(self, params: List[Parameter]) -> SetParametersResult:
        raw = {p.name: p.value for p in params if p.name in self.specs}
        if not raw:
            return SetParametersResult(successful=True)
        changes, errors = check_values(self.specs, raw, self.relations, self.values)
        if not errors and self.guard is not None:
            try:
                veto = self.guard(changes)
            except ValueError as exc:  # ParameterError included
                veto = str(exc)
            if veto:
                errors.append(veto)
        return SetParametersResult(successful=not errors, reason='; '.join(errors))

    def _post_set(self, params: List[Parameter]) -> None:
        raw = {p.name: p.value for p in params if p.name in self.specs}
        changes, _ = check_values(self.specs, raw)
        self.values.update(changes)
        if self.apply is not None and changes:
            self.apply(changes)
