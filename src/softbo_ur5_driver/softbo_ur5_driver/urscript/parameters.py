"""The urscript backend's parameters ("urscript.<name>"): one Spec each, and their relations.

PARAMETERS is the table (softbo_common.parameters.Spec); `relations(values)` the rules between
them; `URScriptBackend.validate_params` applies both before anything connects.
"""

from __future__ import annotations

import ipaddress
from typing import List, Mapping

from softbo_common.parameters import Spec

_PORT = dict(lo=1, hi=65535)
_POSITIVE = dict(lo=0.0, lo_open=True)


def _ipv4(host: str) -> str:
    try:
        ipaddress.IPv4Address(host)
    except ValueError:
        return (
            f'urscript.pc_host must be an IPv4 address (the script connects to it and the '
            f'callback server listens on it), got {host!r}'
        )
    return ''


PARAMETERS = {
    'robot_host': Spec(
        '127.0.0.1',
        "IP address or host name of the UR controller (set it to your robot's; the "
        'default is the fake controller on this machine); the callback port accepts '
        'connections only from this address',
        nonempty=True,
    ),
    'primary_port': Spec(
        30001,
        "TCP port of the controller's primary client interface: robot state, "
        "the controller's messages, and the programs sent",
        **_PORT,
    ),
    'dashboard_port': Spec(
        29999,
        "TCP port of the controller's dashboard server (e-Series: asked "
        'whether the robot is in Remote control)',
        **_PORT,
    ),
    'pc_host': Spec(
        '127.0.0.1',
        'IPv4 address of this PC as the robot sees it (set it for a real robot); the '
        'callback server listens on it and each program connects back to it to report start '
        'and arrival',
        nonempty=True,
        check=_ipv4,
    ),
    'callback_port': Spec(
        30010, 'TCP port the callback server listens on (the program connects to it)', **_PORT
    ),
    'connect_timeout_s': Spec(
        2.0, 'timeout of one connection attempt to the controller, s', **_POSITIVE
    ),
    'state_timeout_s': Spec(
        1.0,
        'robot state older than this makes the backend not ready, s '
        '(the controller sends it at 10 Hz)',
        **_POSITIVE,
    ),
    'start_timeout_s': Spec(
        5.0, "a sent program must report 'started' within this, s", **_POSITIVE
    ),
    'reconnect_backoff_initial_s': Spec(
        0.5, 'first wait before reconnecting after a drop, s; doubles', **_POSITIVE
    ),
    'reconnect_backoff_max_s': Spec(
        5.0, 'longest wait between reconnection attempts, s (>= the initial wait)', **_POSITIVE
    ),
    'stop_ack_timeout_s': Spec(
        3.0,
        'after `stop program`, wait at most this for the robot state to '
        'show no program running or paused and the TCP still, s',
        **_POSITIVE,
    ),
    'unsupported_retry_s': Spec(
        60.0,
        'after finding firmware softbo does not support, look again only after this, s',
        **_POSITIVE,
    ),
    'tcp_offset_mm': Spec(
        [0.0, 0.0, 0.0],
        "the installation's TCP offset from the flange the "
        'driver expects, mm (Installation > General > TCP on the pendant); a '
        'trial is refused while the controller reports another',
        size=3,
        max_abs=2000.0,
    ),
    'tcp_rotvec_rad': Spec(
        [0.0, 0.0, 0.0],
        "the installation's TCP rotation the driver expects (rotation vector, rad)",
        size=3,
        max_abs=6.3,
    ),
    'payload_kg': Spec(
        0.0,
        'mass of the soft hand and what it holds, kg; every program sets it with '
        'set_payload (0 = no payload: set it for a real hand)',
        lo=0.0,
        hi=50.0,
    ),
    'payload_cog_mm': Spec(
        [0.0, 0.0, 0.0],
        "the payload's centre of gravity from the flange, mm",
        size=3,
        max_abs=2000.0,
    ),
    'reduced_velocity_mm_s': Spec(
        0.0,
        "the safety configuration's reduced-mode TCP speed limit, mm/s "
        '(0 = not given: no trial runs in REDUCED mode)',
        lo=0.0,
        hi=5000.0,
    ),
    'reduced_acceleration_mm_s2': Spec(
        0.0,
        'the reduced-mode TCP acceleration the driver may use, '
        'mm/s^2 (0 = not given: no trial runs in REDUCED mode)',
        lo=0.0,
        hi=50000.0,
    ),
}


def relations(values: Mapping[str, object]) -> List[str]:
    """The rules between urscript.* values (names without the prefix), one line each."""
    lo, hi = values.get('reconnect_backoff_initial_s'), values.get('reconnect_backoff_max_s')
    if lo is not None and hi is not None and hi < lo:
        return [
            f'urscript.reconnect_backoff_max_s ({hi!r}) must be >= '
            f'urscript.reconnect_backoff_initial_s ({lo!r})'
        ]
    return []
