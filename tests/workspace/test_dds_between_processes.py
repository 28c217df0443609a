"""Two separate processes talk over DDS: a topic and a service."""

import json
import os

import pytest

pytestmark = pytest.mark.slow

PEER = os.path.join(os.path.dirname(__file__), 'dds_peer.py')


def _last_json(text):
    for line in reversed(text.strip().splitlines()):
        if line.startswith('{'):
            return json.loads(line)
    raise AssertionError(f'no JSON line in output:\n{text}')


def test_vibration_energy_crosses_processes(spawn, python_exe):
    listener = spawn([python_exe, PEER, 'listen'], name='listen')
    publisher = spawn([python_exe, PEER, 'publish'], name='publish')
    assert publisher.wait_for_output('publishing', 30)
    listener.wait(timeout_s=60)
    got = _last_json(listener.output())
    assert got == {'trial_id': 7, 'energy': 123.5, 'frame_id': 'camera', 'stamp_sec': 10}
    assert listener.pid != publisher.pid


def test_run_trial_service_crosses_processes(spawn, python_exe):
    server = spawn([python_exe, PEER, 'serve'], name='serve')
    assert server.wait_for_output('serving', 30)
    caller = spawn([python_exe, PEER, 'call'], name='call')
    assert caller.wait(timeout_s=60) == 0, caller.output()
    got = _last_json(caller.output())
    assert got['success'] is True
    assert abs(got['t_cy_s'] - (0.9 + 2.3)) < 1e-12
    assert got['message'] == 'trial 3'
