"""The driver's parameters as data: type, range, whether they may change while it runs.

Plain Python: driver_node.py turns each Spec into an rclpy ParameterDescriptor (ranges,
description, read_only) and uses `coerce` in its on-set callback and at start, so a bad
value is one line ("d1_mm must be a number > 0, got 'abc'") and never a traceback. A double
also accepts an integer (`d1_mm:=200` is 200.0), as optimize does.

Live (read_only False): the request limits and the timeouts; a change applies from the next
RunTrial on (validated first, refused with the reason otherwise). Everything else (backend,
geometry, hosts, ports, the return profile, frame settings) is read_only: changing it while a
robot may be moving is unsafe or meaningless, and `ros2 param set` refuses it.

Backend parameters (Backend.PARAMETERS, "<backend>.<name>") are typed from their default and
ranged by the unit in their name: `*_port` an integer 1..65535, `*_s`, `*_mm_s2`, `*_hz` a
finite number > 0 unless the backend's description says 0 is allowed ("0 = ..."), `*_host` a
non-empty string; and `<x>_max_s` >= `<x>_initial_s` for a pair with the same stem.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Optional, Sequence, Tuple


class ParameterError(ValueError):
    """One bad parameter value; the message names it, says what was given and what is allowed."""


@dataclass(frozen=True)
class Spec:
    default: object
    description: str
    kind: str = 'double'  # double | int | string | bool | double3
    lo: Optional[float] = None  # inclusive unless lo_open
    hi: Optional[float] = None
    lo_open: bool = False
    read_only: bool = True
    choices: Tuple[str, ...] = ()
    max_abs: Optional[float] = None  # double3: every component's |x| <= max_abs


PI = math.pi
LIVE = dict(read_only=False)

SPECS = {
    'backend': Spec(
        'urscript',
        "what moves: 'urscript' (a UR controller over TCP) or 'mujoco' (simulation)",
        'string',
        choices=('urscript', 'mujoco'),
    ),
    'p_s_mm': Spec(
        [250.0, -400.0, 150.0],
        'start point P_S of the U-path in the robot base frame, mm',
        'double3',
        max_abs=5000.0,
    ),
    'd1_mm': Spec(
        200.0,
        'lift height P_S -> P_M1 (and drop P_M2 -> P_E) along +z, mm',
        lo=0.0,
        hi=2000.0,
        lo_open=True,
    ),
    'd2_mm': Spec(
        500.0, 'traverse length P_M1 -> P_M2 along -x, mm', lo=0.0, hi=2000.0, lo_open=True
    ),
    'tool_rotvec_rad': Spec(
        [0.0, PI, 0.0],
        'tool orientation as a UR rotation vector, rad (same at every '
        'point; each component within +-2 pi)',
        'double3',
        max_abs=2 * PI,
    ),
    'max_velocity_mm_s': Spec(
        1000.0,
        'largest velocity a request may ask for, mm/s (live)',
        lo=0.0,
        hi=3000.0,
        lo_open=True,
        **LIVE,
    ),
    'max_acceleration_mm_s2': Spec(
        4000.0,
        'largest acceleration a request may ask for, mm/s^2 (live)',
        lo=0.0,
        hi=40000.0,
        lo_open=True,
        **LIVE,
    ),
    'min_velocity_mm_s': Spec(
        1.0,
        'smallest velocity a request may ask for, mm/s (live; a tiny one would '
        'take for ever and is written into URScript as 0)',
        lo=0.0,
        hi=3000.0,
        lo_open=True,
        **LIVE,
    ),
    'min_acceleration_mm_s2': Spec(
        1.0,
        'smallest acceleration a request may ask for, mm/s^2 (live)',
        lo=0.0,
        hi=40000.0,
        lo_open=True,
        **LIVE,
    ),
    'workspace_min_mm': Spec(
        [-800.0, -800.0, 20.0],
        'lower corner of the box every U-path point must be in, mm (live)',
        'double3',
        max_abs=5000.0,
        **LIVE,
    ),
    'workspace_max_mm': Spec(
        [800.0, 800.0, 900.0],
        'upper corner of the box every U-path point must be in, mm (live)',
        'double3',
        max_abs=5000.0,
        **LIVE,
    ),
    'max_reach_mm': Spec(
        850.0,
        'largest distance of a U-path point from the base origin, mm (live)',
        lo=0.0,
        hi=5000.0,
        lo_open=True,
        **LIVE,
    ),
    'home_velocity_mm_s': Spec(
        100.0, 'velocity of the return to P_S after a trial, mm/s', lo=0.0, hi=3000.0, lo_open=True
    ),
    'home_acceleration_mm_s2': Spec(
        500.0, 'acceleration of the return to P_S, mm/s^2', lo=0.0, hi=40000.0, lo_open=True
    ),
    'home_settle_s': Spec(
        3.0,
        'wait at P_S after the return before the next trial, s (backend time)',
        lo=0.0,
        hi=600.0,
    ),
    'settle_wait_timeout_s': Spec(
        30.0,
        'settle timeout given to the camera for each trial (frame stamps), s; '
        'the driver waits this plus settle_grace_s of wall-clock time (live)',
        lo=0.0,
        hi=3600.0,
        lo_open=True,
        **LIVE,
    ),
    'settle_grace_s': Spec(
        2.0,
        "extra wall-clock wait for the camera's Settled after its timeout, s (live)",
        lo=0.0,
        hi=600.0,
        **LIVE,
    ),
    'motion_timeout_margin_s': Spec(
        10.0,
        'a motion may take t_op plus this (wall clock) before it is aborted, s (live)',
        lo=0.0,
        hi=600.0,
        lo_open=True,
        **LIVE,
    ),
    'start_tolerance_mm': Spec(
        5.0,
        'the TCP must be this close to P_S for a trial to start, mm (live)',
        lo=0.0,
        hi=100.0,
        lo_open=True,
        **LIVE,
    ),
    'ready_wait_s': Spec(
        3.0,
        'how long a request waits for a backend that is reconnecting, s (live)',
        lo=0.0,
        hi=600.0,
        **LIVE,
    ),
    't_op_abs_tolerance_s': Spec(
        0.15,
        'measured t_op may differ from the computed one by max(this, '
        't_op_rel_tolerance x t_op), s; else the trial is an invalid measurement (live)',
        lo=0.0,
        hi=60.0,
        lo_open=True,
        **LIVE,
    ),
    't_op_rel_tolerance': Spec(
        0.05, 'relative part of the t_op tolerance (live)', lo=0.0, hi=1.0, **LIVE
    ),
    'require_camera_arm': Spec(
        True,
        "arm the camera (softbo/arm_camera) before every trial's motion and "
        'refuse the trial when it does not accept; false only for a camera without '
        'the handshake',
        'bool',
    ),
    'arm_timeout_s': Spec(
        3.0,
        "how long to wait for the camera's ArmCamera answer, s (live)",
        lo=0.0,
        hi=60.0,
        lo_open=True,
        **LIVE,
    ),
    'arm_retry_s': Spec(
        2.0,
        'a refused ArmCamera (no frames yet, events not matched yet) is asked again '
        'for this long before the trial is refused as not ready, s (live)',
        lo=0.0,
        hi=60.0,
        **LIVE,
    ),
    'max_clock_offset_s': Spec(
        1.0,
        "the camera's newest frame stamp must be this close to the backend's clock, s (live)",
        lo=0.0,
        hi=3600.0,
        lo_open=True,
        **LIVE,
    ),
    'trusted_camera_node': Spec(
        'camera',
        'name of the node whose Settled the driver accepts (in the '
        "driver's namespace); Settled from any other publisher is refused",
        'string',
    ),
    'camera_frame_id': Spec(
        'camera', 'frame_id of the images the mujoco backend renders', 'string'
    ),
    'image_qos': Spec(
        'reliable',
        "QoS of camera/image_raw: 'reliable' (the mujoco lab's frames are never "
        "dropped) or 'sensor_data'",
        'string',
        choices=('reliable', 'sensor_data'),
    ),
    'frame_ack_window': Spec(
        8,
        'mujoco lab: at most this many frames after the arrival may be published '
        'before the camera acknowledged them (softbo/energy); 0 = no backpressure',
        'int',
        lo=0,
        hi=90,
    ),
    'frame_ack_timeout_s': Spec(
        10.0,
        "mujoco lab: the longest wall-clock wait for the camera's "
        'acknowledgement of a frame before going on (and saying so), s',
        lo=0.0,
        hi=600.0,
        lo_open=True,
    ),
}


def _is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _range_text(spec: Spec) -> str:
    lo = '' if spec.lo is None else (f'> {spec.lo:g}' if spec.lo_open else f'>= {spec.lo:g}')
    hi = '' if spec.hi is None else f'<= {spec.hi:g}'
    return ' and '.join(x for x in (lo, hi) if x)


def coerce(name: str, value, spec: Spec):
    """The value in its canonical Python type if allowed, else ParameterError (one line)."""
    kind = spec.kind
    if kind == 'bool':
        if isinstance(value, bool):
            return value
        raise ParameterError(f'{name} must be true or false, got {value!r}')
    if kind == 'string':
        if not isinstance(value, str):
            raise ParameterError(f'{name} must be a string, got {value!r}')
        if spec.choices and value not in spec.choices:
            raise ParameterError(f'{name} must be one of {list(spec.choices)}, got {value!r}')
        if not value:
            raise ParameterError(f'{name} must not be empty')
        return value
    if kind == 'double3':
        if (
            isinstance(value, (str, bytes))
            or not isinstance(value, Sequence)
            and not hasattr(value, 'tolist')
        ):
            raise ParameterError(f'{name} must be a list of 3 numbers, got {value!r}')
        items = list(value.tolist() if hasattr(value, 'tolist') else value)
        if len(items) != 3 or not all(_is_number(x) and math.isfinite(float(x)) for x in items):
            raise ParameterError(f'{name} must be a list of 3 finite numbers, got {items!r}')
        items = [float(x) for x in items]
        if spec.max_abs is not None and any(abs(x) > spec.max_abs for x in items):
            raise ParameterError(
                f'{name} components must be within +-{spec.max_abs:g}, got {items!r}'
            )
        return items
    allowed = ('an integer' if kind == 'int' else 'a number') + (
        f' {_range_text(spec)}' if _range_text(spec) else ''
    )
    if not _is_number(value) or (kind == 'int' and not isinstance(value, int)):
        raise ParameterError(f'{name} must be {allowed}, got {value!r}')
    x = int(value) if kind == 'int' else float(value)
    if not math.isfinite(x):
        raise ParameterError(f'{name} must be {allowed}, got {x!r}')
    if spec.lo is not None and (x <= spec.lo if spec.lo_open else x < spec.lo):
        raise ParameterError(f'{name} must be {allowed}, got {x!r}')
    if spec.hi is not None and x > spec.hi:
        raise ParameterError(f'{name} must be {allowed}, got {x!r}')
    return x


def backend_spec(name: str, default, description: str, rule=None) -> Spec:
    """A Spec for a backend parameter: typed by its default; ranged by the backend's own
    ParamRange when it has one (backend.PARAMETER_RANGES), else by the unit in its name."""
    if rule is not None:
        kind = (
            'bool'
            if isinstance(default, bool)
            else 'string'
            if isinstance(default, str)
            else 'int'
            if rule.integer or isinstance(default, int)
            else 'double'
        )
        return Spec(
            default, description, kind, lo=rule.low, hi=rule.high, lo_open=not rule.low_inclusive
        )
    zero_ok = '0 =' in description or '0 means' in description
    if isinstance(default, bool):
        return Spec(default, description, 'bool')
    if isinstance(default, str):
        return Spec(default, description, 'string')
    if isinstance(default, int) and name.endswith('_port'):
        return Spec(default, description, 'int', lo=1, hi=65535)
    if isinstance(default, int):
        return Spec(default, description, 'int', lo=0)
    if isinstance(default, float) and name.endswith(('_s', '_s2', '_hz', '_mm', '_px', '_factor')):
        return Spec(default, description, lo=0.0, lo_open=not zero_ok)
    return Spec(default, description)


def backend_relations(prefix: str, values: dict) -> None:
    """`<stem>_max_s` >= `<stem>_initial_s` for every such pair (e.g. reconnect backoff)."""
    for key, initial in values.items():
        if key.endswith('_initial_s'):
            stem = key[: -len('_initial_s')]
            top = values.get(stem + '_max_s')
            if top is not None and top < initial:
                raise ParameterError(
                    f'{prefix}{stem}_max_s ({top:g}) must be >= {prefix}{key} ({initial:g})'
                )
