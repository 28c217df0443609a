"""The optimize node's parameters, rclpy's way: declared with descriptors (description, range,
read-only), checked by one on-set callback (at declaration and at every `ros2 param set`),
applied live by a post-set callback.

Live parameters (the caps, retries and waits) take effect for the running campaign at the
next trial; every other parameter shapes the campaign as it starts (method, seed, domain,
options, bag, result file, recorded topics) and is read-only: `ros2 param set` refuses it.

The table is softbo_common.parameters Specs, declared by softbo_common.node_parameters: an
integer for a double (`max_time_s:=5`) is taken as 5.0, anything else of the wrong type or out
of range is one clear line, no traceback. Unknown `options.*` and `domain.*` names are refused with the allowed ones: the
node reads every override through rclpy's own `automatically_declare_parameters_from_overrides`
and re-declares its own with descriptors, so whatever rcl's merge of `--params-file` and `-p`
gave is exactly what the node uses (docs/campaigns.md, "Parameters").
"""

from __future__ import annotations

import os
from typing import Callable, Dict, List

from softbo_common.interfaces import IMAGE_TOPIC
from softbo_common.node_parameters import NodeParameters as SpecParameters
from softbo_common.parameters import LIVE, ParameterError, Spec

from ..campaign.loop import LIMITS
from ..core.domain import Domain
from ..core.methods import METHODS
from ..extended.space import SPACES, make_campaign_optimizer, space_options

BIG_INT = 2**31 - 1
# Parameters every rclpy node declares itself.
RCLPY_OWN = frozenset({'use_sim_time', 'start_type_description_service'})


class ConfigError(Exception):
    """A parameter that cannot be used; the message says what and what is allowed."""


def _positive_s(default: float, text: str) -> Spec:
    return Spec(default, text, lo=0.0, lo_open=True, when=LIVE, unit='s')


def _grid(default: float, text: str) -> Spec:
    # Any finite number here; Domain checks the grid as a whole and says what is wrong.
    return Spec(default, text)


SPECS: Dict[str, Spec] = {
    'space': Spec(
        'grid',
        "motion space: grid = the paper's (v, a) grid searched by method; extended = probe, "
        'screen, search and replicate over (v, a) x input shapers (docs/motion.md), method '
        'searching its (v, a) stage and options.* its probe_trials, screen_trials, budget, '
        'min_repeats',
        choices=SPACES,
    ),
    'method': Spec(
        'proposed', "optimisation method (proposed = the paper's)", choices=tuple(METHODS)
    ),
    'seed': Spec(
        0,
        "seed of the optimiser's numpy Generator; the same seed and results give "
        'the same decisions',
        lo=0,
        hi=BIG_INT,
    ),
    'domain_file': Spec(
        '',
        'YAML file with velocity_mm_s: {min, max, step} and '
        'acceleration_mm_s2: {min, max, step} (and optional scaling); empty = '
        'the domain.* parameters',
    ),
    'domain.velocity_min_mm_s': _grid(100.0, 'smallest TCP velocity tried, mm/s'),
    'domain.velocity_max_mm_s': _grid(900.0, 'largest TCP velocity tried, mm/s'),
    'domain.velocity_step_mm_s': _grid(100.0, 'velocity grid step, mm/s'),
    'domain.acceleration_min_mm_s2': _grid(1500.0, 'smallest acceleration, mm/s^2'),
    'domain.acceleration_max_mm_s2': _grid(3700.0, 'largest acceleration, mm/s^2'),
    'domain.acceleration_step_mm_s2': _grid(200.0, 'acceleration grid step, mm/s^2'),
    'domain.scaling': Spec('unit', 'GP coordinates', choices=('unit', 'index', 'none')),
    'bag_path': Spec(
        '', 'bag directory to create (must not exist); empty = runs/<UTC time>/campaign'
    ),
    'resume_bag': Spec(
        '',
        'bag of an earlier campaign to continue (same method and domain); '
        'the campaign goes on in the next file of that bag directory',
    ),
    'result_file': Spec('', 'where to save the result JSON; empty = <bag directory>_result.json'),
    **LIMITS,
    'service_wait_s': _positive_s(
        30.0, "how long to wait for the driver's softbo/run_trial service, s; live"
    ),
    'trial_timeout_s': _positive_s(300.0, 'longest wait for one RunTrial answer, s; live'),
    'driver_lost_s': _positive_s(
        3.0,
        'a trial whose driver has had no RunTrial server for this long, '
        'or whose driver node restarted, is failed and retried, s; live',
    ),
    'recording_wait_s': _positive_s(
        5.0,
        'before each trial, wait at most this long for the recorded '
        'topics (motion events, energy, Settled) to match their '
        'publishers, so the bag gets the whole trial; s; live',
    ),
    'record_images': Spec(False, 'also record the camera images (large)'),
    'image_topic': Spec(IMAGE_TOPIC, 'image topic recorded if record_images', nonempty=True),
    'image_qos': Spec('sensor_data', 'QoS of image_topic', choices=('sensor_data', 'reliable')),
}
LIVE_NAMES = tuple(name for name, spec in SPECS.items() if spec.when == LIVE)


def option_specs(method: str, space: str = 'grid') -> Dict[str, Spec]:
    """`options.<name>` for each option of `method` (of the extended search, with `space:
    extended`) that has a default, typed by it."""
    owner = method if space == 'grid' else space
    return {
        f'options.{name}': Spec(default, f'{owner} option {name} (default {default!r})')
        for name, default in space_options(space, method).items()
        if default is not None
    }


class NodeParameters:
    """Declares the node's parameters and keeps them honest; see the module docstring."""

    def __init__(self, node):
        self.node = node
        self._listeners: List[Callable[[str, object], None]] = []
        self.error = ''  # the first declaration error, reported by config()
        overrides = {n: node.get_parameter(n).value for n in node.list_parameters([], 0).names}
        self._tables: List[SpecParameters] = []
        self._declare(SPECS, apply=self._applied)
        method = self.value('method') if not self.error else None
        space = self.value('space') if not self.error else None
        if method in METHODS and space in SPACES:
            self._declare(option_specs(method, space))
        declared = {name for table in self._tables for name in table.specs} | RCLPY_OWN
        self.unknown = sorted(n for n in overrides if n not in declared)

    def _declare(self, specs: Dict[str, Spec], apply=None) -> None:
        try:
            self._tables.append(SpecParameters(self.node, specs, apply=apply))
        except ParameterError as error:
            self.error = self.error or str(error)

    def _applied(self, changes: Dict[str, object]) -> None:
        for name, value in changes.items():
            if name in LIVE_NAMES:
                for listener in self._listeners:
                    listener(name, value)

    def on_live_change(self, listener: Callable[[str, object], None]):
        """listener(name, value) after a live parameter was changed (and checked)."""
        self._listeners.append(listener)

    # ------------------------------------------------------------------ values
    def value(self, name: str):
        for table in self._tables:
            if name in table.values:
                return table.values[name]
        return self.node.get_parameter(name).value  # not declared: a declaration failed

    def live(self) -> dict:
        return {name: self.value(name) for name in LIVE_NAMES}

    def config(self) -> dict:
        """The validated configuration; ConfigError names the parameter and what is allowed."""
        if self.error:
            raise ConfigError(self.error)
        method = self.value('method')
        bad = [n for n in self.unknown if n.startswith(('options.', 'domain.'))]
        if bad:
            names = {name for table in self._tables for name in table.specs}
            known = sorted(n for n in names if n.startswith(('options.', 'domain.')))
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
        space = self.value('space')
        for name, default in space_options(space, method).items():
            key = f'options.{name}'
            if default is not None and self.value(key) != default:
                options[name] = self.value(key)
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
