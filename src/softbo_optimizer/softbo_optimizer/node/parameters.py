"""The optimize node's parameters, rclpy's way: declared with descriptors (description, range,
read-only), checked by one on-set callback (at declaration and at every `ros2 param set`),
applied live by a post-set callback.

Live parameters (the caps, retries and waits) take effect for the running campaign at the
next trial; every other parameter shapes the campaign as it starts (method, seed, domain,
options, bag, result file, recorded topics) and is read-only: `ros2 param set` refuses it.

Doubles are declared with dynamic typing so that `max_time_s:=5` (an integer on the command
line) is accepted as 5.0; the on-set callback still refuses anything that is not a number.
Everything else is statically typed; a value of the wrong type is one clear line, no
traceback. Unknown `options.*` and `domain.*` names are refused with the allowed ones: the
node reads every override through rclpy's own `automatically_declare_parameters_from_overrides`
and re-declares its own with descriptors, so whatever rcl's merge of `--params-file` and `-p`
gave is exactly what the node uses (docs/campaigns.md, "Parameters").
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Callable, Dict, List

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter

from softbo_common.interfaces import IMAGE_TOPIC

from ..campaign.loop import LIMITS
from ..core.domain import Domain
from ..core.methods import METHODS
from ..extended.space import SPACES, make_campaign_optimizer, space_options

BIG_S = 1e9  # an upper end for "no upper limit" ranges (rcl ranges need both ends)
BIG_INT = 2**31 - 1
# Parameters every rclpy node declares itself.
RCLPY_OWN = frozenset({'use_sim_time', 'start_type_description_service'})


class ConfigError(Exception):
    """A parameter that cannot be used; the message says what and what is allowed."""


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


@dataclass(frozen=True)
class Spec:
    default: object
    description: str
    allowed: str = ''
    check: Callable[[object], bool] = lambda v: True
    low: float = None  # the descriptor's range (documentation for `ros2 param describe`)
    high: float = None
    live: bool = False


def _positive(text, live=False, default=None):
    return Spec(default, text, 'a number > 0 s', lambda v: _number(v) and v > 0, 0.0, BIG_S, live)


def _limit(name, text, default):
    ok, allowed = LIMITS[name]
    integer = isinstance(default, int)
    return Spec(
        default,
        text,
        allowed,
        ok,
        0 if integer else 0.0,
        100 if name == 'retries' else (BIG_INT if integer else BIG_S),
        live=True,
    )


SPECS: Dict[str, Spec] = {
    'space': Spec(
        'grid',
        "motion space: grid = the paper's (v, a) grid searched by method; extended = probe, "
        'screen, search and replicate over (v, a) x input shapers (docs/motion.md), method '
        'searching its (v, a) stage and options.* its probe_trials, screen_trials, budget, '
        'min_repeats',
        f'one of {", ".join(SPACES)}',
        lambda v: v in SPACES,
    ),
    'method': Spec(
        'proposed',
        "optimisation method (proposed = the paper's)",
        f'one of {", ".join(METHODS)}',
        lambda v: v in METHODS,
    ),
    'seed': Spec(
        0,
        "seed of the optimiser's numpy Generator; the same seed and results give "
        'the same decisions',
        'an integer >= 0',
        lambda v: v >= 0,
        0,
        BIG_INT,
    ),
    'domain_file': Spec(
        '',
        'YAML file with velocity_mm_s: {min, max, step} and '
        'acceleration_mm_s2: {min, max, step} (and optional scaling); empty = '
        'the domain.* parameters',
    ),
    'domain.velocity_min_mm_s': Spec(
        100.0, 'smallest TCP velocity tried, mm/s', 'a number', _number
    ),
    'domain.velocity_max_mm_s': Spec(
        900.0, 'largest TCP velocity tried, mm/s', 'a number', _number
    ),
    'domain.velocity_step_mm_s': Spec(100.0, 'velocity grid step, mm/s', 'a number', _number),
    'domain.acceleration_min_mm_s2': Spec(
        1500.0, 'smallest acceleration, mm/s^2', 'a number', _number
    ),
    'domain.acceleration_max_mm_s2': Spec(
        3700.0, 'largest acceleration, mm/s^2', 'a number', _number
    ),
    'domain.acceleration_step_mm_s2': Spec(
        200.0, 'acceleration grid step, mm/s^2', 'a number', _number
    ),
    'domain.scaling': Spec(
        'unit', 'GP coordinates', 'unit, index or none', lambda v: v in ('unit', 'index', 'none')
    ),
    'bag_path': Spec(
        '', 'bag directory to create (must not exist); empty = runs/<UTC time>/campaign'
    ),
    'resume_bag': Spec(
        '',
        'bag of an earlier campaign to continue (same method and domain); '
        'the campaign goes on in the next file of that bag directory',
    ),
    'result_file': Spec('', 'where to save the result JSON; empty = <bag directory>_result.json'),
    'max_trials': _limit(
        'max_trials',
        'stop after this many trials, failed ones included, '
        'counted over the whole campaign (0 = no cap); live',
        0,
    ),
    'max_time_s': _limit(
        'max_time_s', 'stop starting trials after this long, s (0 = no cap); live', 0.0
    ),
    'retries': _limit(
        'retries',
        'extra RunTrial calls for a failed trial, each with a fresh '
        'trial id, before it is told as failed; live',
        2,
    ),
    'retry_delay_s': _limit('retry_delay_s', 'wait before retrying a failed attempt, s; live', 2.0),
    'pause_poll_s': _limit(
        'pause_poll_s',
        'while the driver is busy or the robot not ready, '
        'ask again this often, s; such refusals use up no retry; live',
        2.0,
    ),
    'max_pause_s': _limit(
        'max_pause_s',
        'after this long paused, refusals count as failed '
        'attempts again, s (0 = wait as long as it takes); live',
        0.0,
    ),
    'service_wait_s': _positive(
        "how long to wait for the driver's softbo/run_trial service, s; live", True, 30.0
    ),
    'trial_timeout_s': _positive('longest wait for one RunTrial answer, s; live', True, 300.0),
    'driver_lost_s': _positive(
        'a trial whose driver has had no RunTrial server for this long, '
        'or whose driver node restarted, is failed and retried, s; live',
        True,
        3.0,
    ),
    'recording_wait_s': _positive(
        'before each trial, wait at most this long for the recorded '
        'topics (motion events, energy, Settled) to match their '
        'publishers, so the bag gets the whole trial; s; live',
        True,
        5.0,
    ),
    'record_images': Spec(False, 'also record the camera images (large)'),
    'image_topic': Spec(IMAGE_TOPIC, 'image topic recorded if record_images'),
    'image_qos': Spec(
        'sensor_data',
        'QoS of image_topic',
        'sensor_data or reliable',
        lambda v: v in ('sensor_data', 'reliable'),
    ),
}
LIVE = tuple(name for name, spec in SPECS.items() if spec.live)

_KIND = {bool: 'true or false', int: 'an integer', float: 'a number', str: 'a string'}


def _type_ok(value, default) -> bool:
    if isinstance(default, bool):
        return isinstance(value, bool)
    if isinstance(default, float):
        return _number(value) or (isinstance(value, float) and not isinstance(value, bool))
    if isinstance(default, int):
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, type(default))


def check_value(name: str, value, default, spec: Spec = None) -> str:
    """'' if value is allowed for the parameter, else the one line saying what is allowed."""
    kind = _KIND[type(default)]
    if not _type_ok(value, default):
        return f'{name} must be {kind} (like its default {default!r}), got {value!r}'
    if spec is not None and spec.allowed and not spec.check(value):
        return f'{name} must be {spec.allowed}, got {value!r}'
    return ''


def _descriptor(name: str, spec: Spec) -> ParameterDescriptor:
    d = ParameterDescriptor(description=spec.description, read_only=not spec.live)
    if spec.allowed:
        d.additional_constraints = spec.allowed
    if isinstance(spec.default, float):
        d.dynamic_typing = True  # `max_time_s:=5` arrives as an integer
        if spec.low is not None:
            d.floating_point_range = [
                FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high))
            ]
    elif (
        isinstance(spec.default, int)
        and not isinstance(spec.default, bool)
        and (spec.low is not None)
    ):
        d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high))]
    return d


class NodeParameters:
    """Declares the node's parameters and keeps them honest; see the module docstring."""

    def __init__(self, node):
        self.node = node
        self._defaults: Dict[str, object] = {}
        self._specs: Dict[str, Spec] = {}
        self._listeners: List[Callable[[str, object], None]] = []
        self.error = ''  # the first declaration error, reported by config()
        overrides = {n: node.get_parameter(n).value for n in node.list_parameters([], 0).names}
        node.add_on_set_parameters_callback(self._validate)
        node.add_pre_set_parameters_callback(self._coerce)
        node.add_post_set_parameters_callback(self._applied)
        for name, spec in SPECS.items():
            self._declare(name, spec, overrides)
        method = node.get_parameter('method').value
        space = node.get_parameter('space').value
        if method in METHODS and space in SPACES:
            for name, default in space_options(space, method).items():
                if default is not None:
                    self._declare(
                        f'options.{name}',
                        Spec(
                            default,
                            f'{method if space == "grid" else space} option {name} '
                            f'(default {default!r})',
                        ),
                        overrides,
                    )
        declared = set(self._specs) | RCLPY_OWN
        self.unknown = sorted(n for n in overrides if n not in declared)

    def _declare(self, name, spec, overrides):
        node = self.node
        self._defaults[name], self._specs[name] = spec.default, spec
        if node.has_parameter(name):
            node.undeclare_parameter(name)  # declared from the overrides; now with a descriptor
        try:
            node.declare_parameter(name, spec.default, _descriptor(name, spec))
        except (InvalidParameterTypeException, InvalidParameterValueException) as error:
            text = check_value(name, overrides.get(name), spec.default, spec) or str(error)
            self.error = self.error or text
            node.declare_parameter(
                name, spec.default, _descriptor(name, spec), ignore_override=True
            )

    # ------------------------------------------------------------------ callbacks
    def _coerce(self, parameters: List[Parameter]) -> List[Parameter]:
        # `ros2 param set /optimize max_time_s 5` sends an integer: store it as the double.
        out = []
        for p in parameters:
            default = self._defaults.get(p.name)
            if isinstance(default, float) and p.type_ == Parameter.Type.INTEGER:
                p = Parameter(p.name, Parameter.Type.DOUBLE, float(p.value))
            out.append(p)
        return out

    def _validate(self, parameters: List[Parameter]) -> SetParametersResult:
        for p in parameters:
            if p.name not in self._defaults:
                continue
            reason = check_value(p.name, p.value, self._defaults[p.name], self._specs[p.name])
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _applied(self, parameters: List[Parameter]):
        for p in parameters:
            if p.name in LIVE:
                for listener in self._listeners:
                    listener(p.name, self.value(p.name))

    def on_live_change(self, listener: Callable[[str, object], None]):
        """listener(name, value) after a live parameter was changed (and checked)."""
        self._listeners.append(listener)

    # ------------------------------------------------------------------ values
    def value(self, name: str):
        value = self.node.get_parameter(name).value
        default = self._defaults[name]
        if isinstance(default, float) and _number(value):
            return float(value)
        return value

    def live(self) -> dict:
        return {name: self.value(name) for name in LIVE}

    def config(self) -> dict:
        """The validated configuration; ConfigError names the parameter and what is allowed."""
        if self.error:
            raise ConfigError(self.error)
        method = self.value('method')
        bad = [n for n in self.unknown if n.startswith(('options.', 'domain.'))]
        if bad:
            known = sorted(n for n in self._defaults if n.startswith(('options.', 'domain.')))
            raise ConfigError(
                f'unknown parameter(s) {bad} for method {method}; allowed: {", ".join(known)}'
            )
        for name in self.unknown:
            self.node.get_logger().warning(
                f'parameter {name!r} is not an optimize parameter; ignored'
            )
        if self.value('domain_file'):
            try:
                domain = Domain.from_config(self.value('domain_file'))
            except ValueError as error:
                raise ConfigError(f'domain_file: {error}') from None
        else:
            v = 'domain.velocity_%s_mm_s'
            a = 'domain.acceleration_%s_mm_s2'
            try:
                domain = Domain.from_mapping(
                    {
                        'velocity_mm_s': {k: self.value(v % k) for k in ('min', 'max', 'step')},
                        'acceleration_mm_s2': {
                            k: self.value(a % k) for k in ('min', 'max', 'step')
                        },
                        'scaling': self.value('domain.scaling'),
                    },
                    source='domain.* parameters',
                )
            except ValueError as error:
                raise ConfigError(str(error)) from None
        options = {}
        for name, default in space_options(self.value('space'), method).items():
            key = f'options.{name}'
            if default is not None and key in self._defaults and self.value(key) != default:
                options[name] = self.value(key)
        space = self.value('space')
        try:
            make_campaign_optimizer(space, method, domain, self.value('seed'), options)
        except (ValueError, TypeError) as error:
            owner = method if space == 'grid' else f'the {space} space'
            raise ConfigError(f'options for {owner}: {error}') from None
        resume, bag_path = self.value('resume_bag'), self.value('bag_path')
        if resume and os.path.isfile(resume):
            raise ConfigError(
                f'resume_bag must be the bag directory (the one with '
                f'metadata.yaml), not the file {resume}'
            )
        if resume and bag_path:
            raise ConfigError(
                'give bag_path or resume_bag, not both: a resumed campaign goes on '
                'in the next file of its own bag directory'
            )
        cfg = {name: self.value(name) for name in SPECS if not name.startswith('domain.')}
        cfg.update(domain=domain, options=options)
        return cfg
