"""The one parameter idiom (softbo_common.parameters): each value checked by one rule, one line
per problem; and no package keeps a framework of its own."""

import math
import pathlib
import re

import pytest

from softbo_common.parameters import (
    LIVE,
    ParameterError,
    Spec,
    check_values,
    coerce,
    require,
)

SRC = pathlib.Path(__file__).resolve().parents[2] / 'src'


def _error(name, value, spec):
    with pytest.raises(ParameterError) as err:
        coerce(name, value, spec)
    assert '\n' not in str(err.value)
    return str(err.value)


def test_numbers_integers_for_doubles_and_ranges():
    d1 = Spec(200.0, 'lift', lo=0.0, hi=2000.0, lo_open=True, unit='mm')
    assert coerce('d1_mm', 200, d1) == 200.0 and isinstance(coerce('d1_mm', 200, d1), float)
    assert _error('d1_mm', 0.0, d1) == 'd1_mm must be a number > 0 and <= 2000 mm, got 0.0'
    assert _error('d1_mm', math.nan, d1).endswith('got nan')
    assert _error('d1_mm', True, d1) == 'd1_mm must be a number > 0 and <= 2000 mm, got True'
    assert _error('d1_mm', 'abc', d1).endswith("got 'abc'")
    port = Spec(30001, 'port', lo=1, hi=65535)
    assert _error('port', 30001.0, port) == 'port must be an integer >= 1 and <= 65535, got 30001.0'
    assert coerce('port', 65535, port) == 65535


def test_strings_choices_and_lists():
    qos = Spec('reliable', 'qos', choices=('reliable', 'sensor_data'))
    assert _error('qos', 'best', qos) == "qos must be one of 'reliable', 'sensor_data', got 'best'"
    host = Spec('127.0.0.1', 'host', nonempty=True)
    assert _error('host', ' ', host) == "host must be a non-empty string, got ' '"
    assert _error('host', 5, host) == 'host must be a string, got 5'
    device = Spec('0', 'device', index_ok=True)
    assert coerce('device', 2, device) == '2'
    p = Spec([250.0, -400.0, 150.0], 'start', size=3, max_abs=5000.0)
    assert coerce('p', [1, 2, 3], p) == [1.0, 2.0, 3.0]
    assert _error('p', [1, 2], p) == 'p must be a list of 3 finite numbers, got [1, 2]'
    assert _error('p', [1, 2, 9e9], p).startswith('p components must be within +-5000')
    roi = Spec([0, 0, 0, 0], 'roi', size=4, lo=0)
    assert (
        _error('roi', [0, 0, -1, 0], roi)
        == 'roi must be a list of 4 integers >= 0, got [0, 0, -1, 0]'
    )
    flag = Spec(False, 'flag')
    assert _error('flag', 'yes', flag) == "flag must be true or false, got 'yes'"


def test_extra_rule_and_relations_run_on_checked_values_only():
    odd = Spec(0, 'blur', lo=0, hi=99, check=lambda v: '' if v % 2 or not v else f'odd, got {v}')
    assert _error('blur', 4, odd) == 'odd, got 4'
    specs = {
        'initial_s': Spec(0.5, 'first wait', lo=0.0, lo_open=True, when=LIVE),
        'max_s': Spec(5.0, 'longest wait', lo=0.0, lo_open=True, when=LIVE),
    }

    def relations(v):
        return [] if v['max_s'] >= v['initial_s'] else ['max_s must be >= initial_s']

    assert check_values(specs, {'max_s': 0.1}, relations)[1] == ['max_s must be >= initial_s']
    # A bad value is said once, not again as a broken relation.
    assert check_values(specs, {'max_s': -1.0}, relations)[1] == [
        'max_s must be a number > 0, got -1.0'
    ]
    assert check_values(specs, {'max_s': 0.4}, relations, current={'initial_s': 0.2}) == (
        {'max_s': 0.4},
        [],
    )
    with pytest.raises(ParameterError, match='initial_s must be a number > 0, got 0.0; max_s'):
        require(specs, {'initial_s': 0, 'max_s': 'x'})


def test_no_package_keeps_a_parameter_framework_of_its_own():
    """Only softbo_common builds descriptors or defines a Spec; the packages keep tables."""
    own = []
    for path in SRC.rglob('*.py'):
        if 'softbo_common' in path.parts:
            continue
        text = path.read_text()
        if re.search(r'^class (Spec|ParamRange)\b', text, re.M) or re.search(
            r'\b(FloatingPointRange|IntegerRange|add_on_set_parameters_callback)\b', text
        ):
            own.append(str(path.relative_to(SRC)))
    assert own == []
