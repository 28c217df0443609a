"""The graph's codes as IntEnums, built from the generated softbo_msgs classes (never retyped).

    RunTrialStatus   RunTrial.Response STATUS_*   (OK, REJECTED, BUSY, NOT_READY, ...)
    MotionPhase      MotionEvent PHASE_*          (STARTED, ARRIVED, HOME, ABORTED)
    SettledResult    Settled RESULT_*             (SETTLED, TIMED_OUT, INVALID)
    RecordStatus     TrialRecord STATUS_*         (OK, FAILED, REJECTED)

The driver and the optimiser both switch on these; a code added to a .msg/.srv appears here
after a rebuild and nowhere else needs editing. Importing this module imports the generated
Python classes (softbo_msgs), not rclpy.
"""

from __future__ import annotations

import enum

from softbo_msgs.msg import MotionEvent, Settled, TrialRecord
from softbo_msgs.srv import RunTrial


def _enum(name: str, cls, prefix: str) -> type:
    """An IntEnum of cls's integer constants that start with prefix, the prefix cut off."""
    members = sorted(
        (
            (key[len(prefix) :], getattr(cls, key))
            for key in dir(cls)
            if key.startswith(prefix) and key.isupper() and isinstance(getattr(cls, key), int)
        ),
        key=lambda kv: kv[1],
    )
    if not members:
        raise RuntimeError(f'{cls.__name__} has no {prefix}* constants (softbo_msgs out of date?)')
    return enum.IntEnum(name, members, module=__name__)


RunTrialStatus = _enum('RunTrialStatus', RunTrial.Response, 'STATUS_')
MotionPhase = _enum('MotionPhase', MotionEvent, 'PHASE_')
SettledResult = _enum('SettledResult', Settled, 'RESULT_')
RecordStatus = _enum('RecordStatus', TrialRecord, 'STATUS_')


def code_name(enum_cls, code: int) -> str:
    """'NOT_READY' style name of a code, or 'UNKNOWN(<code>)' for a code the enum lacks (a peer
    built from newer interfaces)."""
    try:
        return enum_cls(code).name
    except ValueError:
        return f'UNKNOWN({code})'
