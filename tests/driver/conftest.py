"""Fixtures of the driver tests: a fake UR controller in its own process."""

import json

import pytest
from driver_helpers import P_S_MM, Fake


@pytest.fixture
def fake(spawn, python_exe):
    proc = spawn(
        [
            python_exe,
            '-m',
            'softbo_ur5_driver.fake_controller',
            '--secondary-port',
            '0',
            '--control-port',
            '0',
            '--tcp-mm',
            ','.join(str(x) for x in P_S_MM),
        ],
        name='fake',
    )
    assert proc.wait_for_output('"control_port"', 30), proc.output()
    line = next(ln for ln in proc.output().splitlines() if ln.startswith('{'))
    return Fake(proc, json.loads(line))
