"""The motion file's JSON (docs/motion.md, schema softbo.motion) for the nodes that only send or
show motions: the optimiser writes it into RunTrial.motion and TrialRecord.motion, replay and
report print it. The driver's softbo_ur5_driver.motion.spec is the reader that validates it;
this writer gives the same object as its MotionSpec.to_dict() (a test holds them together), so
the optimiser needs no dependency on the driver. Plain Python.
"""

from __future__ import annotations

import json
import math
from typing import Iterable, Sequence, Tuple

SCHEMA = 'softbo.motion'
SCHEMA_VERSION = 1

Shaper = Tuple[str, float, float]  # (type, frequency_hz, damping_ratio)


def motion_dict(
    velocity_mm_s: float, acceleration_mm_s2: float, shapers: Iterable[Sequence] = ()
) -> dict:
    """A motion file's object: `trapezoid` without shapers, else `shaped`."""
    modes = [(str(t), float(f), float(z)) for t, f, z in shapers]
    d = {
        'schema': SCHEMA,
        'version': SCHEMA_VERSION,
        'family': 'shaped' if modes else 'trapezoid',
        'velocity_mm_s': float(velocity_mm_s),
        'acceleration_mm_s2': float(acceleration_mm_s2),
    }
    if modes:
        d['shapers'] = [{'type': t, 'frequency_hz': f, 'damping_ratio': z} for t, f, z in modes]
    return d


def motion_json(
    velocity_mm_s: float, acceleration_mm_s2: float, shapers: Iterable[Sequence] = ()
) -> str:
    """RunTrial.motion for a request: '' for the plain trapezoid (what '' means to every
    driver), else the shaped motion file as one line of JSON."""
    modes = list(shapers)
    if not modes:
        return ''
    return json.dumps(motion_dict(velocity_mm_s, acceleration_mm_s2, modes), separators=(',', ':'))


def motion_label(text: str) -> str:
    """'trapezoid' for '' (or a trapezoid file), 'shaped zvd@2.85Hz/0.011 + zvd@15Hz/0.07' for
    a shaped one; a text that is not a motion file says so instead of failing."""
    if not text:
        return 'trapezoid'
    try:
        d = json.loads(text)
        family = d['family']
        modes = d.get('shapers') or []
        parts = [
            f'{m["type"]}@{float(m["frequency_hz"]):.3g}Hz/{float(m["damping_ratio"]):.3g}'
            for m in modes
        ]
    except (ValueError, TypeError, KeyError, AttributeError):
        return f'unreadable motion ({len(text)} characters)'
    return f'{family} ' + ' + '.join(parts) if parts else str(family)


def ringing_label(frequency_hz: float, damping_ratio: float) -> str:
    """'2.851 Hz, zeta 0.0112' or '' when the camera gave no estimate (NaN)."""
    try:
        f, z = float(frequency_hz), float(damping_ratio)
    except (TypeError, ValueError):
        return ''
    if not (math.isfinite(f) and math.isfinite(z)):
        return ''
    return f'{f:.3f} Hz, zeta {z:.4f}'
