"""The urscript backend's parameters: defaults, descriptions and allowed values, in one place.

PARAMETERS: name -> (default, description) or a parameters.Spec (the 3-vectors), declared by
the node as "urscript.<name>".
PARAMETER_RANGES: name -> backend.ParamRange (plain data: bounds, integer, non-empty).
validate(params) adds the rules that tie parameters together.
"""

from __future__ import annotations

import ipaddress
from typing import List, Mapping

from ..backend import ParamRange
from ..parameters import Spec

PARAMETERS = {
    'robot_host': (
        '127.0.0.1',
        "IP address or host name of the UR controller (set it to your robot's; the "
        'default is the fake controller on this machine); the callback port accepts '
        'connections only from this address',
    ),
    'primary_port': (
        30001,
        "TCP port of the controller's primary client interface: robot state, "
        "the controller's messages, and the programs sent",
    ),
    'dashboard_port': (
        29999,
        "TCP port of the controller's dashboard server (e-Series: asked "
        'whether the robot is in Remote control)',
    ),
    'pc_host': (
        '127.0.0.1',
        'IPv4 address of this PC as the robot sees it (set it for a real robot); the '
        'callback server listens on it and each program connects back to it to report start '
        'and arrival',
    ),
    'callback_port': (
        30010,
        'TCP port the callback server listens on (the program connects to it)',
    ),
    'connect_timeout_s': (2.0, 'timeout of one connection attempt to the controller, s'),
    'state_timeout_s': (
        1.0,
        'robot state older than this makes the backend not ready, s '
        '(the controller sends it at 10 Hz)',
    ),
    'start_timeout_s': (5.0, "a sent program must report 'started' within this, s"),
    'reconnect_backoff_initial_s': (0.5, 'first wait before reconnecting after a drop, s; doubles'),
    'reconnect_backoff_max_s': (
        5.0,
        'longest wait between reconnection attempts, s (>= the initial wait)',
    ),
    'stop_ack_timeout_s': (
        3.0,
        'after `stop program`, wait at most this for the robot state to '
        'show no program running or paused and the TCP still, s',
    ),
    'unsupported_retry_s': (
        60.0,
        'after finding firmware softbo does not support, look again only after this, s',
    ),
    'tcp_offset_mm': Spec(
        [0.0, 0.0, 0.0],
        "the installation's TCP offset from the flange the "
        'driver expects, mm (Installation > General > TCP on the pendant); a '
        'trial is refused while the controller reports another',
        'double3',
        max_abs=2000.0,
    ),
    'tcp_rotvec_rad': Spec(
        [0.0, 0.0, 0.0],
        "the installation's TCP rotation the driver expects (rotation vector, rad)",
        'double3',
        max_abs=6.3,
    ),
    'payload_kg': (
        0.0,
        'mass of the soft hand and what it holds, kg; every program sets it with '
        'set_payload (0 = no payload: set it for a real hand)',
    ),
    'payload_cog_mm': Spec(
        [0.0, 0.0, 0.0],
        "the payload's centre of gravity from the flange, mm",
        'double3',
        max_abs=2000.0,
    ),
    'reduced_velocity_mm_s': (
        0.0,
        "the safety configuration's reduced-mode TCP speed limit, mm/s "
        '(0 = not given: no trial runs in REDUCED mode)',
    ),
    'reduced_acceleration_mm_s2': (
        0.0,
        'the reduced-mode TCP acceleration the driver may use, '
        'mm/s^2 (0 = not given: no trial runs in REDUCED mode)',
    ),
}

_PORT = ParamRange(1, 65535, integer=True)
_POSITIVE = ParamRange(0.0, None, low_inclusive=False)
PARAMETER_RANGES = {
    'robot_host': ParamRange(nonempty=True),
    'pc_host': ParamRange(nonempty=True),
    'primary_port': _PORT,
    'dashboard_port': _PORT,
    'callback_port': _PORT,
    'connect_timeout_s': _POSITIVE,
    'state_timeout_s': _POSITIVE,
    'start_timeout_s': _POSITIVE,
    'reconnect_backoff_initial_s': _POSITIVE,
    'reconnect_backoff_max_s': _POSITIVE,
    'stop_ack_timeout_s': _POSITIVE,
    'unsupported_retry_s': _POSITIVE,
    'payload_kg': ParamRange(0.0, 50.0),
    'reduced_velocity_mm_s': ParamRange(0.0, 5000.0),
    'reduced_acceleration_mm_s2': ParamRange(0.0, 50000.0),
}


def validate(params: Mapping[str, object]) -> List[str]:
    """Every problem with these urscript.* values (names without the prefix), one line each."""
    errors = []
    for name, rule in PARAMETER_RANGES.items():
        if name in params:
            problem = rule.check(f'urscript.{name}', params[name])
            if problem:
                errors.append(problem)
    host = params.get('pc_host')
    if isinstance(host, str) and host.strip():
        try:
            ipaddress.IPv4Address(host)
        except ValueError:
            errors.append(
                f'urscript.pc_host must be an IPv4 address (the script connects to it and the '
                f'callback server listens on it), got {host!r}'
            )
    lo, hi = params.get('reconnect_backoff_initial_s'), params.get('reconnect_backoff_max_s')
    if (
        not any(
            e.startswith(
                ('urscript.reconnect_backoff_initial_s', 'urscript.reconnect_backoff_max_s')
            )
            for e in errors
        )
        and lo is not None
        and hi is not None
        and hi < lo
    ):
        errors.append(
            f'urscript.reconnect_backoff_max_s ({hi!r}) must be >= '
            f'urscript.reconnect_backoff_initial_s ({lo!r})'
        )
    return errors
