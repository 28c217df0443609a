"""softbo_msgs builds, imports, and survives CDR serialisation with every field intact."""

import math

import pytest
from rclpy.serialization import deserialize_message, serialize_message

from softbo_msgs.msg import MotionEvent, Settled, TrialRecord, VibrationEnergy
from softbo_msgs.srv import RunTrial


def _fill(msg):
    """Give every field of msg a distinctive non-default value; return what was set."""
    values = {}
    for i, (name, typ) in enumerate(msg.get_fields_and_field_types().items()):
        if typ in ('double', 'float'):
            v = 1.25 + i
        elif typ == 'boolean':
            v = True
        elif typ.startswith(('uint', 'int', 'octet')):
            v = (i % 3) + 1
        elif typ == 'string':
            v = f'value-{name}-é'
        elif typ == 'builtin_interfaces/Time':
            v = type(getattr(msg, name))(sec=1700000000 + i, nanosec=123456789)
        elif typ == 'std_msgs/Header':
            v = type(getattr(msg, name))()
            v.frame_id = 'camera'
            v.stamp.sec, v.stamp.nanosec = 42, 999
        else:
            raise AssertionError(f'unhandled field type {typ} of {name}')
        setattr(msg, name, v)
        values[name] = v
    return values


@pytest.mark.parametrize(
    'cls', [MotionEvent, VibrationEnergy, Settled, TrialRecord, RunTrial.Request, RunTrial.Response]
)
def test_round_trip_keeps_every_field(cls):
    msg = cls()
    values = _fill(msg)
    assert values, 'message has no fields'
    back = deserialize_message(serialize_message(msg), cls)
    for name, v in values.items():
        assert getattr(back, name) == v, name


def test_units_are_in_field_names():
    fields = set(TrialRecord.get_fields_and_field_types())
    for name in (
        'velocity_mm_s',
        'acceleration_mm_s2',
        't_op_s',
        't_op_measured_s',
        't_vib_s',
        't_cy_s',
    ):
        assert name in fields
    assert {'velocity_mm_s', 'acceleration_mm_s2'} <= set(
        RunTrial.Request.get_fields_and_field_types()
    )
    assert {'t_op_s', 't_op_measured_s', 't_vib_s', 't_cy_s'} <= set(
        RunTrial.Response.get_fields_and_field_types()
    )


def test_the_ringing_estimate_and_the_motion_are_appended_at_the_end():
    """New fields go last: a reader of the older layout still finds every field it knew in
    its place."""
    ringing = ('ringing_frequency_hz', 'ringing_damping_ratio')
    assert tuple(Settled.get_fields_and_field_types())[-2:] == ringing
    assert tuple(RunTrial.Response.get_fields_and_field_types())[-2:] == ringing
    assert tuple(TrialRecord.get_fields_and_field_types())[-3:] == ('motion', *ringing)
    assert tuple(RunTrial.Request.get_fields_and_field_types())[-1] == 'motion'


def test_nan_survives_for_failed_results():
    r = RunTrial.Response(success=False, message='timed out', t_vib_s=math.nan, t_cy_s=math.nan)
    back = deserialize_message(serialize_message(r), RunTrial.Response)
    assert math.isnan(back.t_vib_s) and math.isnan(back.t_cy_s) and back.message == 'timed out'


def test_phase_constants_are_distinct():
    phases = {
        MotionEvent.PHASE_STARTED,
        MotionEvent.PHASE_ARRIVED,
        MotionEvent.PHASE_HOME,
        MotionEvent.PHASE_ABORTED,
    }
    assert len(phases) == 4


def test_every_interface_field_has_a_comment():
    import pathlib

    root = pathlib.Path(__file__).resolve().parents[2] / 'src' / 'softbo_msgs'
    files = list(root.glob('msg/*.msg')) + list(root.glob('srv/*.srv'))
    assert len(files) == 6
    for f in files:
        for line in f.read_text().splitlines():
            body = line.split('#', 1)[0].strip()
            if body and body != '---':
                assert '#' in line, f'{f.name}: field without a comment: {line!r}'
